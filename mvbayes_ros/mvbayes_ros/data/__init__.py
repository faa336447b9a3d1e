"""mvbayes_ros.data."""
