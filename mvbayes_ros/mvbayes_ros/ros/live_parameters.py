# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The tracker node's parameters that may change while it runs (``ros2 param set``).

Only display, logging and reporting parameters are dynamic (ParameterSpec.dynamic); everything
that shapes the tracker, its inputs or its topics is read-only, so a running filter never sees
its configuration change under it. rclpy checks every change against the descriptors (type,
range, which also refuses NaN, and the read-only flag) before it is set; this applies the
accepted values to the node's helpers.
"""
from typing import Dict

from .markers import _duration


class LiveParameters:
    """Apply the accepted changes of a TrackerNode's dynamic parameters."""

    def __init__(self, node, dynamic_names):
        """Register on node, after its parameters are declared (declaring calls it too)."""
        self.node = node
        self.dynamic_names = frozenset(dynamic_names)
        node.add_post_set_parameters_callback(self.apply)

    def apply(self, parameters):
        """Push the new values into the node's helpers and log what changed."""
        node = self.node
        changed: Dict[str, object] = {}
        for parameter in parameters:
            if parameter.name not in self.dynamic_names:
                continue
            value = parameter.value
            node.values[parameter.name] = value
            changed[parameter.name] = value
            if parameter.name == 'confidence_threshold':
                node.confidence_threshold = float(value)
                node.markers.confidence_threshold = float(value)
            elif parameter.name == 'marker_lifetime':
                node.markers.lifetime = _duration(max(0.0, float(value)))
            elif parameter.name == 'marker_labels':
                node.markers.labels = bool(value)
            elif parameter.name == 'warning_throttle_period':
                node.warnings.period = float(value)
            elif parameter.name == 'diagnostics_period':
                node.diagnostics_timer.timer_period_ns = int(float(value) * 1e9)
        if changed:
            node.get_logger().info('parameters changed: ' + ', '.join(
                f'{name}={value}' for name, value in changed.items()))
