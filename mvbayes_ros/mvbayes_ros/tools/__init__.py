"""mvbayes_ros.tools."""
