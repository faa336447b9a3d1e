"""ROS-free tracking core: geometry, observation model, filter, initialisation."""
