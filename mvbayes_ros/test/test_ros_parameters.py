# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Tests of the tracker node's parameter table (mvbayes_ros.ros.parameters)."""
from dataclasses import fields
import typing

from mvbayes_ros.core.build import default_parameters, MODEL_PARAMETERS
from mvbayes_ros.core.tracker import TrackerConfig
from mvbayes_ros.ros import parameters as params
from mvbayes_ros.ros.startup import StartupError
import pytest
from rcl_interfaces.msg import ParameterType
import rclpy
from rclpy.exceptions import InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

# Display and reporting only: nothing that shapes the filter, its inputs or its topics.
DYNAMIC = {'confidence_threshold', 'marker_lifetime', 'marker_labels', 'diagnostics_period',
           'warning_throttle_period'}
REQUIRED = [Parameter('cameras', value=['0', '1']),
            Parameter('calibration_file', value='/tmp/calibration.json')]


@pytest.fixture
def context():
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    rclpy.shutdown(context=context)


def make_node(context, overrides):
    return Node('mvbayes_tracker_params_test', context=context, parameter_overrides=overrides)


def test_every_tracker_field_is_a_parameter_with_range():
    specs = {s.name: s for s in params.tracker_parameter_specs()}
    hints = typing.get_type_hints(TrackerConfig)
    for item in fields(TrackerConfig):
        spec = specs[params.TRACKER_PREFIX + item.name]
        assert spec.description and spec.description != f'TrackerConfig.{item.name}', item.name
        if hints[item.name] in (int, float):
            assert item.name in params.TRACKER_RANGES, f'no range for TrackerConfig.{item.name}'
            low, high = params.TRACKER_RANGES[item.name]
            assert low <= item.default <= high, item.name
        if hints[item.name] is str:
            assert item.default in params.TRACKER_CHOICES[item.name], item.name
    assert set(params.TRACKER_RANGES) <= {f.name for f in fields(TrackerConfig)}
    assert set(params.TRACKER_CHOICES) <= {f.name for f in fields(TrackerConfig)}


def test_every_model_parameter_is_a_parameter():
    names = {s.name for s in params.all_parameter_specs()}
    assert set(MODEL_PARAMETERS) <= names
    for spec in params.model_parameter_specs():
        assert spec.default == MODEL_PARAMETERS[spec.name][0]


def test_descriptors_have_types_ranges_and_descriptions():
    for spec in params.all_parameter_specs():
        descriptor = spec.descriptor()
        assert descriptor.type == spec.ros_type != ParameterType.PARAMETER_NOT_SET
        assert descriptor.description
        assert descriptor.read_only == (spec.name not in DYNAMIC), spec.name
        if spec.ros_type in (ParameterType.PARAMETER_INTEGER, ParameterType.PARAMETER_DOUBLE):
            assert spec.value_range is not None, spec.name
            assert descriptor.integer_range or descriptor.floating_point_range


def test_defaults_and_overrides(context):
    overrides = REQUIRED + [Parameter('tracker.num_samples', value=120),
                            Parameter('sync_slop', value=0.02),
                            Parameter('tracker.world_bounds', value=[-3.0, -3.0, 0.0,
                                                                     3.0, 3.0, 2.5])]
    node = make_node(context, overrides)
    try:
        values = params.declare_parameters(node)
        assert values['cameras'] == ['0', '1']
        assert values['camera_namespaces'] is None
        assert params.camera_namespaces(values) == ['cam0', 'cam1']
        assert values['sync_slop'] == 0.02 and values['sync_queue_depth'] == 10
        assert values['qos_reliability'] == 'best_effort'
        config = params.tracker_config(values)
        assert config.num_samples == 120
        assert config.world_bounds == (-3.0, -3.0, 0.0, 3.0, 3.0, 2.5)
        assert config.frames_kept == TrackerConfig().frames_kept
        built = params.build_params(values)
        assert TrackerConfig(**{f.name: built[f.name] for f in fields(TrackerConfig)}) == config
        assert built['seed'] == 0 and built['device'] == 'cpu'
        assert set(built) == set(default_parameters())
        descriptor = node.describe_parameter('tracker.num_samples')
        assert descriptor.integer_range[0].to_value == 20000
        # Read-only: run-time changes are refused, the node keeps its value.
        result = node.set_parameters([Parameter('tracker.num_samples', value=50)])[0]
        assert not result.successful
        assert node.get_parameter('tracker.num_samples').value == 120
    finally:
        node.destroy_node()


def test_unset_world_bounds_is_none(context):
    node = make_node(context, REQUIRED)
    try:
        assert params.tracker_config(params.declare_parameters(node)).world_bounds is None
    finally:
        node.destroy_node()


@pytest.mark.parametrize('override', [
    Parameter('sync_slop', value=5.0),
    Parameter('sync_queue_depth', value=0),
    Parameter('tracker.num_samples', value=0),
    Parameter('tracker.peak_threshold', value=1.5),
    Parameter('num_threads', value=-1),
    Parameter('gaussian_motion_std', value=-0.1),
])
def test_out_of_range_is_rejected(context, override):
    node = make_node(context, REQUIRED + [override])
    try:
        with pytest.raises(InvalidParameterValueException):
            params.declare_parameters(node)
    finally:
        node.destroy_node()


@pytest.mark.parametrize('overrides, message', [
    ([Parameter('calibration_file', value='/tmp/c.json')], 'cameras is required'),
    ([Parameter('cameras', value=['0'])], 'calibration_file is required'),
    (REQUIRED + [Parameter('input_mode', value='video')], 'input_mode must be one of'),
    (REQUIRED + [Parameter('qos_reliability', value='maybe')], 'qos_reliability'),
    (REQUIRED + [Parameter('camera_namespaces', value=['a'])], '1 entries for 2 cameras'),
    (REQUIRED + [Parameter('camera_namespaces', value=['a', '1b'])], 'not a valid ROS'),
    (REQUIRED + [Parameter('camera_namespaces', value=['a', 'a'])], 'distinct'),
    ([Parameter('cameras', value=['0', '0']), REQUIRED[1]], 'repeated'),
    (REQUIRED + [Parameter('device', value='tpu')], 'device'),
    (REQUIRED + [Parameter('motion_model', value='lstm')], 'motion_model must be one of'),
    (REQUIRED + [Parameter('tracker.estimate_weights', value='x')], 'estimate_weights must'),
    (REQUIRED + [Parameter('calibration_image_size', value=[640])], 'calibration_image_size'),
    (REQUIRED + [Parameter('tracker.world_bounds', value=[1.0, 2.0])], 'world_bounds'),
    (REQUIRED + [Parameter('tracker.world_bounds', value=[3.0, -3.0, 0.0, -3.0, 3.0, 2.5])],
     'each min below its max'),
    (REQUIRED + [Parameter('tracker.kill_threshold', value=3.0)],
     'tracker.kill_threshold .* is above tracker.trigger_threshold'),
    (REQUIRED + [Parameter('tracker.joint_std', value=0.5)], 'joint_std_wide'),
    (REQUIRED + [Parameter('camera_frames', value=['a'])], 'camera_frames has 1 entries'),
    (REQUIRED + [Parameter('camera_frames', value=['world', 'b'])], 'differ from world_frame'),
    (REQUIRED + [Parameter('world_pose', value=[0.0, 0.0, 0.0, 1.0])], 'world_pose must be'),
    (REQUIRED + [Parameter('world_pose', value=[0.0] * 7)], 'unit length'),
    (REQUIRED + [Parameter('world_parent_frame', value='world')], 'must differ'),
])
def test_inconsistent_values_are_rejected(context, overrides, message):
    node = make_node(context, overrides)
    try:
        with pytest.raises(ValueError, match=message):
            params.declare_parameters(node)
    finally:
        node.destroy_node()


def test_wrong_type_is_rejected(context):
    node = make_node(context, REQUIRED + [Parameter('sync_slop', value='fast')])
    try:
        with pytest.raises(Exception, match='sync_slop'):
            params.declare_parameters(node)
    finally:
        node.destroy_node()


@pytest.mark.parametrize('name, hint', [
    ('tracker.num_sample', 'tracker.num_samples'),
    ('num_samples', 'tracker.num_samples'),
    ('confidence_treshold', 'confidence_threshold'),
    ('completely_unrelated_name', None),
])
def test_unknown_override_is_an_error_naming_close_names(context, name, hint):
    node = make_node(context, REQUIRED + [Parameter(name, value=100)])
    try:
        with pytest.raises(StartupError, match=f"unknown parameter '{name}'") as caught:
            params.declare_parameters(node)
    finally:
        node.destroy_node()
    if hint:
        assert f'did you mean {hint}' in str(caught.value)
    else:
        assert 'did you mean' not in str(caught.value)


def test_ros_own_parameters_are_not_unknown(context):
    node = make_node(context, REQUIRED + [Parameter('use_sim_time', value=True),
                                          Parameter('qos_overrides./skeletons.publisher.depth',
                                                    value=5)])
    try:
        params.declare_parameters(node)
    finally:
        node.destroy_node()


def test_integer_for_a_double_is_taken_as_the_double(context):
    node = make_node(context, REQUIRED + [Parameter('sync_max_delay', value=1),
                                          Parameter('world_pose', value=[1, 2, 3, 0, 0, 0, 1])])
    try:
        values = params.declare_parameters(node)
    finally:
        node.destroy_node()
    assert values['sync_max_delay'] == 1.0 and isinstance(values['sync_max_delay'], float)
    assert values['world_pose'] == [1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0]


def test_display_parameters_change_at_run_time(context):
    node = make_node(context, REQUIRED)
    try:
        params.declare_parameters(node)
        ok = node.set_parameters([Parameter('confidence_threshold', value=0.4)])[0]
        assert ok.successful and node.get_parameter('confidence_threshold').value == 0.4
        outside = node.set_parameters([Parameter('confidence_threshold', value=2.0)])[0]
        assert not outside.successful
        assert node.get_parameter('confidence_threshold').value == 0.4
        structural = node.set_parameters([Parameter('sync_slop', value=0.05)])[0]
        assert not structural.successful
    finally:
        node.destroy_node()
