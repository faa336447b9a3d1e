# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""ROS-free tracking core: geometry, observation model, filter, initialisation."""
