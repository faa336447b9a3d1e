# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""mvbayes_ros: multi-camera multi-person 3D pose tracking (Kwon, Tanke and Gall, ACCV 2020)."""
