# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The tracker node's parameters that may change while it runs (``ros2 param set``).

Only display, logging and reporting parameters are dynamic (ParameterSpec.dynamic); everything
that shapes the tracker, its inputs or its topics is read-only, so a running filter never sees
its configuration change under it. rclpy checks the type, range and read-only flag from the
descriptors; this adds what descriptors cannot say (finite numbers) and applies the new values.
"""
import math
from typing import Dict

from rcl_interfaces.msg import SetParametersResult

from .markers import _duration


def check_update(parameters, dynamic_names) -> SetParametersResult:
    """Accept the change unless a value is not finite or a parameter is not dynamic."""
    for parameter in parameters:
        if parameter.name not in dynamic_names:
            continue  # read-only ones are refused by rclpy before this callback
        value = parameter.value
        if isinstance(value, float) and not math.isfinite(value):
            return SetParametersResult(successful=False,
                                       reason=f'{parameter.name} must be finite, got {value}')
    return SetParametersResult(successful=True)


class LiveParameters:
    """Register the set-parameter callbacks of a TrackerNode and apply accepted changes."""

    def __init__(self, node, dynamic_names):
        """Register on node: validate before, apply after a successful set."""
        self.node = node
        self.dynamic_names = frozenset(dynamic_names)
        node.add_on_set_parameters_callback(
            lambda parameters: check_update(parameters, self.dynamic_names))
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
