"""mvbayes_ros.evaluation."""
