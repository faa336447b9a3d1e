# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""mvbayes_ros.evaluation."""
