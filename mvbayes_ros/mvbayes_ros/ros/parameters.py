# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The tracker node's ROS parameters: one table, declared with descriptors and validated.

The tracking hyper-parameters are generated from the fields of ``core.tracker.TrackerConfig``
(their names, types, defaults and docstrings) under the prefix ``tracker.``; only their numeric
ranges live here, in ``TRACKER_RANGES``, and a test checks that every numeric field has one, so
the node can never drift from the core.
"""
from dataclasses import fields
import re
import typing
from typing import Any, Dict, List, Sequence, Tuple

from rcl_interfaces.msg import ParameterType
from rclpy.exceptions import ParameterUninitializedException
from rclpy.parameter import Parameter

from .node_common import (camera_namespaces, ParameterSpec,  # noqa: F401 - re-exported
                          reject_unknown_overrides)
from .tf_static import TF_PARAMETERS, validate_tf_values
from ..core.build import CHOICES, MODEL_PARAMETERS
from ..core.tracker import TrackerConfig

TRACKER_PREFIX = 'tracker.'
_ROS_TOKEN = re.compile(r'^[A-Za-z][A-Za-z0-9_]*$')
_DEVICE = re.compile(r'^(cpu|cuda(:\d+)?|mps)$')


P = ParameterType
NODE_PARAMETERS: Tuple[ParameterSpec, ...] = (
    ParameterSpec('cameras', P.PARAMETER_STRING_ARRAY, None,
                  'Camera names as in the calibration file, in tracking order.', required=True),
    ParameterSpec('camera_namespaces', P.PARAMETER_STRING_ARRAY, None,
                  'Topic namespace per camera (same length as cameras); unset: derived from '
                  'the camera name by conversions.camera_namespace ("0" -> "cam0"). Inputs '
                  'are <namespace>/part_fields and <namespace>/camera_info, resolved in the '
                  "node's namespace unless the namespace starts with '/'."),
    ParameterSpec('input_mode', P.PARAMETER_STRING, 'part_fields',
                  'Per-camera input: precomputed part fields or images through a 2D network.',
                  choices=('part_fields', 'images')),
    ParameterSpec('world_frame', P.PARAMETER_STRING, 'world',
                  'frame_id of the published skeletons and markers (calibration world frame).'),
    ParameterSpec('calibration_file', P.PARAMETER_STRING, '',
                  'Calibration json (Shelf/4D-Association or VoxelPose layout) with the '
                  'extrinsics and intrinsics of every camera.', required=True),
    ParameterSpec('calibration_image_size', P.PARAMETER_INTEGER_ARRAY, None,
                  '[width, height] for calibration layouts without image size (VoxelPose).'),
    ParameterSpec('sync_slop', P.PARAMETER_DOUBLE, 0.01,
                  'Largest header stamp difference (s) between cameras of one frame.',
                  value_range=(0.0, 1.0)),
    ParameterSpec('sync_queue_depth', P.PARAMETER_INTEGER, 10,
                  'Messages queued per camera while waiting for the others (oldest dropped).',
                  value_range=(1, 1000)),
    ParameterSpec('sync_max_delay', P.PARAMETER_DOUBLE, 0.1,
                  'Longest wait (s) for missing cameras before tracking with those present.',
                  value_range=(0.0, 10.0)),
    ParameterSpec('sync_camera_timeout', P.PARAMETER_DOUBLE, 1.0,
                  'A camera silent this long (s) is considered dead and not waited for.',
                  value_range=(0.01, 3600.0)),
    ParameterSpec('sync_jump_threshold', P.PARAMETER_DOUBLE, 1.0,
                  "A camera whose stamps are this far (s) from the other cameras' is "
                  'quarantined; when most cameras jump back together (bag loop) the '
                  'synchroniser and the tracks are reset.',
                  value_range=(0.01, 3600.0)),
    ParameterSpec('sync_assume_ordered', P.PARAMETER_BOOL, True,
                  'Each camera delivers in stamp order: do not wait for a camera that already '
                  'sent a later frame. Set false when producers deliver out of order.'),
    ParameterSpec('clock_offset_tolerance', P.PARAMETER_DOUBLE, 0.1,
                  "Warn when a camera's stamps run more than this (s) off the other cameras' "
                  '(median arrival time minus stamp): unsynchronised machine clocks or a '
                  'much slower producer. 0: no check.', value_range=(0.0, 3600.0)),
    ParameterSpec('qos_reliability', P.PARAMETER_STRING, 'best_effort',
                  'Reliability of the camera input subscriptions (best_effort = sensor-data '
                  'QoS, which also matches reliable publishers).',
                  choices=('best_effort', 'reliable')),
    ParameterSpec('qos_depth', P.PARAMETER_INTEGER, 5,
                  'History depth of the camera input subscriptions.', value_range=(1, 1000)),
    ParameterSpec('confidence_threshold', P.PARAMETER_DOUBLE, 0.1,
                  'A joint is published as valid (and drawn) when its confidence exceeds this.',
                  value_range=(0.0, 1.0), dynamic=True),
    ParameterSpec('part_network_model_path', P.PARAMETER_STRING, '',
                  '2D part-field network (input_mode images); empty with part_network '
                  'movenet: the model scripts/setup.sh fetches.'),
    ParameterSpec('part_network', P.PARAMETER_STRING, 'openpose',
                  '2D front end of input_mode images: openpose (part-field network) or '
                  'movenet (MoveNet MultiPose keypoints rendered into part fields; faster).',
                  choices=('openpose', 'movenet')),
    ParameterSpec('part_network_input_width', P.PARAMETER_INTEGER, 0,
                  '2D network input width in pixels (movenet: the long side, a multiple of 32); '
                  'smaller is faster and coarser. 0: the network default (openpose 432, '
                  'movenet 256).', value_range=(0, 8192)),
    ParameterSpec('publish_markers', P.PARAMETER_BOOL, True,
                  'Publish visualization_msgs/MarkerArray on markers (in the node namespace).'),
    ParameterSpec('marker_lifetime', P.PARAMETER_DOUBLE, 1.0,
                  'Seconds RViz keeps a marker that is not refreshed (0: forever).',
                  value_range=(0.0, 3600.0), dynamic=True),
    ParameterSpec('marker_labels', P.PARAMETER_BOOL, True,
                  'Draw the track ID above each person.', dynamic=True),
    ParameterSpec('diagnostics_period', P.PARAMETER_DOUBLE, 1.0,
                  'Seconds between /diagnostics messages.', value_range=(0.1, 60.0),
                  dynamic=True),
    ParameterSpec('warning_throttle_period', P.PARAMETER_DOUBLE, 5.0,
                  'Seconds between repeated warnings about the same input problem.',
                  value_range=(0.1, 3600.0), dynamic=True),
    ParameterSpec('stage_timing_file', P.PARAMETER_STRING, '',
                  'Write one JSON line per frame with the milliseconds of decode, sync, every '
                  "tracker stage and publish to this file ('': off; docs/speed.md)."),
) + TF_PARAMETERS

# Ranges of the numeric model parameters of core.build.MODEL_PARAMETERS.
MODEL_RANGES: Dict[str, Tuple[float, float]] = {
    'gaussian_motion_std': (0.0, 1.0),
    'motion_dropout': (-1.0, 0.99),
    'generator_dropout': (-1.0, 0.99),
    'num_threads': (0, 256),
    'seed': (0, 2 ** 31 - 1),
}

# Ranges of the numeric TrackerConfig fields (the core's own checks are stricter where needed).
TRACKER_RANGES: Dict[str, Tuple[float, float]] = {
    'num_samples': (1, 20000),
    'paf_samples': (1, 100),
    'eps': (1e-6, 10.0),
    'coverage_margin_px': (0.0, 500.0),
    'coverage_min_fraction': (0.0, 1.0),
    'refine_samples': (1, 1000),
    'joint_std': (1e-4, 1.0),
    'joint_std_wide': (1e-4, 2.0),
    'refine_wide_fraction': (0.0, 1.0),
    'refine_samples_settled': (0, 1000),
    'num_samples_settled': (0, 100000),
    'settled_max_step': (0.0, 1.0),
    'seen_confidence': (0.0, 1.0),
    'refine_prior_std': (0.0, 10.0),
    'exclusion_radius': (0.0, 2.0),
    'exclusion_tolerance': (1e-4, 1.0),
    'exclusion_reach': (0.0, 5.0),
    'limb_length_tolerance': (0.0, 1.0),
    'own_limb_margin': (0.0, 1.0),
    'own_limb_frames': (1, 100000),
    'own_limb_outlier': (1e-4, 1.0),
    'track_velocity': (0.0, 2.0),
    'proposal_fraction': (0.0, 1.0),
    'proposal_radius': (0.0, 5.0),
    'proposal_min_pairs': (1, 100),
    'ray_proposal_radius': (0.0, 5.0),
    'limb_proposal_fraction': (0.0, 1.0),
    'limb_proposal_paf': (0.0, 1.0),
    'limb_proposal_margin': (0.0, 1.0),
    'claim_radius': (0.0, 2.0),
    'floor_depth_gain': (0.0, 1.0),
    'floor_frames': (1, 100000),
    'one_view_forecast_depth': (0.0, 1.0),
    'min_ray_descent': (0.0, 0.99),
    'max_floor_shift': (1e-4, 5.0),
    'peak_threshold': (0.0, 1.0),
    'epipolar_threshold_px': (0.1, 1000.0),
    'reprojection_threshold_px': (0.1, 1000.0),
    'cluster_distance': (1e-3, 2.0),
    'fragment_join_distance': (0.0, 1.0),
    'paf_threshold': (0.0, 1.0),
    'min_joints': (1, 14),
    'pose_distance_threshold': (0.0, 5.0),
    'reseed_margin': (0.0, 100.0),
    'reacquire_ray_distance': (0.0, 5.0),
    'max_reacquire_distance': (1e-4, 20.0),
    'trigger_threshold': (-100.0, 100.0),
    'kill_threshold': (-100.0, 100.0),
    'frames_kept': (1, 100000),
    'frames_kept_one_view': (0, 100000),
    'one_view_confirmed_frames': (0, 100000),
    'confirm_frames': (0, 100000),
    'merge_distance': (0.0, 5.0),
    'max_new_tracks': (1, 1000),
    'subtraction_radius_px': (0.0, 1000.0),
    'max_body_step': (1e-4, 5.0),
    'max_peaks_per_map': (0, 10000),
    'max_points_per_joint': (0, 100000),
    'max_clusters_per_joint': (0, 10000),
    'max_tracks': (1, 1000),
    'field_max_active_fraction': (0.001, 1.0),
    'field_max_peaks_per_map': (0.0, 100000.0),
}

# Allowed values of the string TrackerConfig fields.
TRACKER_CHOICES: Dict[str, Tuple[str, ...]] = {
    'estimate_weights': ('joint', 'pose'),
    'cluster_linkage': ('ward', 'average', 'complete', 'single', 'centroid'),
    'one_view_forecast_scope': ('track', 'joints', 'no_floor'),
}

_SCALAR_TYPES = {bool: P.PARAMETER_BOOL, int: P.PARAMETER_INTEGER,
                 float: P.PARAMETER_DOUBLE, str: P.PARAMETER_STRING}
_ARRAY_TYPES = {bool: P.PARAMETER_BOOL_ARRAY, int: P.PARAMETER_INTEGER_ARRAY,
                float: P.PARAMETER_DOUBLE_ARRAY, str: P.PARAMETER_STRING_ARRAY}


def _ros_type(annotation) -> Tuple[int, bool]:
    """Map a TrackerConfig annotation to (ParameterType, optional)."""
    args = typing.get_args(annotation)
    optional = typing.get_origin(annotation) is typing.Union and type(None) in args
    if optional:
        (annotation,) = [a for a in args if a is not type(None)]
    if annotation in _SCALAR_TYPES:
        return _SCALAR_TYPES[annotation], optional
    origin = typing.get_origin(annotation)
    if origin in (tuple, list, Sequence):
        item_types = {a for a in typing.get_args(annotation) if a is not Ellipsis}
        if len(item_types) == 1 and next(iter(item_types)) in _ARRAY_TYPES:
            return _ARRAY_TYPES[next(iter(item_types))], optional
    raise TypeError(f'TrackerConfig annotation {annotation} has no ROS parameter type')


def tracker_parameter_specs() -> List[ParameterSpec]:
    """Return the specs of every TrackerConfig field, named tracker.<field>."""
    hints = typing.get_type_hints(TrackerConfig)
    docs = TrackerConfig.field_docs()
    specs = []
    for item in fields(TrackerConfig):
        ros_type, optional = _ros_type(hints[item.name])
        default = docs[item.name][0]
        if isinstance(default, tuple):
            default = list(default)
        if ros_type == P.PARAMETER_DOUBLE:
            default = float(default)
        description = ' '.join(docs[item.name][1].split()) or f'TrackerConfig.{item.name}'
        if optional:
            description += ' Unset: none.'
        specs.append(ParameterSpec(TRACKER_PREFIX + item.name, ros_type, default, description,
                                   value_range=TRACKER_RANGES.get(item.name),
                                   choices=TRACKER_CHOICES.get(item.name)))
    return specs


def model_parameter_specs() -> List[ParameterSpec]:
    """Return the specs of core.build's model parameters (same names as build_tracker's keys)."""
    specs = []
    for name, (default, description) in MODEL_PARAMETERS.items():
        ros_type = _SCALAR_TYPES[type(default)]
        specs.append(ParameterSpec(name, ros_type, default, description[0].upper()
                                   + description[1:] + '.', value_range=MODEL_RANGES.get(name),
                                   choices=CHOICES.get(name)))
    return specs


def all_parameter_specs() -> List[ParameterSpec]:
    """Every parameter of the tracker node."""
    return list(NODE_PARAMETERS) + model_parameter_specs() + tracker_parameter_specs()


def _read(node, spec: ParameterSpec):
    try:
        value = node.get_parameter(spec.name).value
    except ParameterUninitializedException:
        return None
    if isinstance(value, (list, tuple)) or hasattr(value, 'tolist'):
        value = list(value.tolist() if hasattr(value, 'tolist') else value)
    return value


def declare_parameters(node) -> Dict[str, Any]:
    """Declare every parameter on node and return name -> validated value.

    Out-of-range or wrongly typed overrides make rclpy raise at declaration; the other
    inconsistencies raise ValueError with a message naming the parameter.
    """
    specs = all_parameter_specs()
    reject_unknown_overrides(node, [spec.name for spec in specs])
    _widen_integer_overrides(node, specs)
    for spec in specs:
        default = spec.default if spec.default is not None else Parameter.Type(spec.ros_type)
        node.declare_parameter(spec.name, default, spec.descriptor())
    values = {spec.name: _read(node, spec) for spec in specs}
    validate(values)
    return values


def _widen_integer_overrides(node, specs):
    """Take `sync_slop: 1` (YAML's integer) for the double 1.0, as a user means it."""
    overrides = getattr(node, '_parameter_overrides', {})
    for spec in specs:
        given = overrides.get(spec.name)
        if given is None:
            continue
        if spec.ros_type == P.PARAMETER_DOUBLE and given.type_ == Parameter.Type.INTEGER:
            overrides[spec.name] = Parameter(spec.name, Parameter.Type.DOUBLE,
                                             float(given.value))
        elif (spec.ros_type == P.PARAMETER_DOUBLE_ARRAY
              and given.type_ == Parameter.Type.INTEGER_ARRAY):
            overrides[spec.name] = Parameter(spec.name, Parameter.Type.DOUBLE_ARRAY,
                                             [float(v) for v in given.value])


# (lower, upper, why): tracker.* pairs whose lower must not exceed upper.
ORDERED_PAIRS = (
    ('tracker.kill_threshold', 'tracker.trigger_threshold',
     'a track would be killed at a score that is enough to start one'),
    ('tracker.joint_std', 'tracker.joint_std_wide', 'the wide proposal must be the wider one'),
)


def check_consistency(values: Dict[str, Any]):
    """Raise ValueError for parameter combinations that no single range can express."""
    for low, high, why in ORDERED_PAIRS:
        if values.get(low) is not None and values.get(high) is not None \
                and values[low] > values[high]:
            raise ValueError(f'parameter {low} ({values[low]}) is above {high} '
                             f'({values[high]}): {why}')
    bounds = values.get('tracker.world_bounds')
    if bounds and len(bounds) == 6 and any(bounds[i] >= bounds[i + 3] for i in range(3)):
        raise ValueError(f'parameter tracker.world_bounds {list(bounds)} must be '
                         '[xmin, ymin, zmin, xmax, ymax, zmax] with each min below its max')


def validate(values: Dict[str, Any]):
    """Raise ValueError for values that the descriptors cannot express."""
    for spec in all_parameter_specs():
        value = values.get(spec.name)
        if spec.required and value in (None, '', []):
            raise ValueError(f'parameter {spec.name} is required: {spec.description}')
        if spec.choices and value not in spec.choices:
            raise ValueError(f'parameter {spec.name} must be one of {spec.choices}, got {value!r}')
    cameras = [str(c) for c in values['cameras']]
    if len(set(cameras)) != len(cameras):
        raise ValueError(f'parameter cameras has repeated names: {cameras}')
    namespaces = camera_namespaces(values)
    if len(set(namespaces)) != len(namespaces):
        raise ValueError(f'camera namespaces must be distinct, got {namespaces}')
    for namespace in namespaces:
        if not all(_ROS_TOKEN.match(part) for part in namespace.strip('/').split('/')):
            raise ValueError(f'camera namespace {namespace!r} is not a valid ROS namespace')
    validate_tf_values(values, namespaces)
    for name in ('world_frame', 'world_parent_frame'):
        frame = values.get(name) or ''
        if (frame or name == 'world_frame') and not _ROS_TOKEN.match(
                frame.replace('/', '_').lstrip('_') or '-'):
            raise ValueError(f'parameter {name} {frame!r} is not a frame id')
    size = values.get('calibration_image_size')
    if size not in (None, []) and (len(size) != 2 or min(size) <= 0):
        raise ValueError(f'parameter calibration_image_size must be [width, height], got {size}')
    if not _DEVICE.match(values['device']):
        raise ValueError(f'parameter device must be cpu, cuda or cuda:<index>, got '
                         f'{values["device"]!r}')
    check_consistency(values)
    try:
        tracker_config(values)
    except (TypeError, ValueError) as err:
        raise ValueError(f'tracker parameters: {err}') from err


def tracker_config(values: Dict[str, Any]) -> TrackerConfig:
    """Build the TrackerConfig from the tracker.* values (unset optional arrays: None)."""
    hints = typing.get_type_hints(TrackerConfig)
    kwargs = {}
    for item in fields(TrackerConfig):
        value = values.get(TRACKER_PREFIX + item.name)
        if isinstance(value, list):
            value = tuple(value) if value else None
            if value is not None and typing.get_origin(hints[item.name]) is typing.Union:
                # Fixed-length tuples (e.g. world_bounds) must have their length.
                (inner,) = [a for a in typing.get_args(hints[item.name])
                            if a is not type(None)]
                length = len(typing.get_args(inner))
                if Ellipsis not in typing.get_args(inner) and len(value) != length:
                    raise ValueError(f'{item.name} needs {length} values, got {len(value)}')
        kwargs[item.name] = value
    return TrackerConfig(**kwargs)


def build_params(values: Dict[str, Any]) -> Dict[str, Any]:
    """Return the flat parameter dict handed to core.build.build_tracker.

    Every TrackerConfig field by its own name (unset optional arrays: None, arrays as tuples)
    and every core.build model parameter.
    """
    config = tracker_config(values)
    params = {item.name: getattr(config, item.name) for item in fields(TrackerConfig)}
    params.update({name: values[name] for name in MODEL_PARAMETERS})
    return params
