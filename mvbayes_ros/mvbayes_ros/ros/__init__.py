"""mvbayes_ros.ros."""
