"""mvbayes_ros.models."""
