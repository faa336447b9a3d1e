# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Conversions between ROS messages and the ROS-free core's arrays.

Also the one place that maps calibration camera names to ROS topic namespaces
(:func:`camera_namespace`): every node, converter and config of the project uses it.
"""
import math
import re
from typing import Iterable, Optional, Sequence, Tuple

from geometry_msgs.msg import Point, Vector3
from mvbayes_msgs.msg import PartFields as PartFieldsMsg
from mvbayes_msgs.msg import TrackedSkeleton, TrackedSkeletonArray
import numpy as np

from .field_decoding import decode_uint8_fields
from ..core.body_summary import headings, root_positions, track_confidences
from ..core.field_checks import field_geometry_problem
from ..core.fields import decode_uint8, encode_uint8, PartFields
from ..core.skeleton import JOINT_NAMES, LIMB_NAMES, NUM_JOINTS

_TOKEN = re.compile(r'^[A-Za-z][A-Za-z0-9_]*$')
# Largest field plane we accept (cells); guards against absurd height/width fields before the
# byte counts are multiplied out.
MAX_FIELD_CELLS = 4096 * 4096
# Float32 fields a network writes may overshoot [0, 1] (confidences) or unit length (PAFs) a
# little, and are clipped or used as they are; far outside, the encoder is broken.
CONFIDENCE_RANGE = (-1.0, 2.0)
PAF_RANGE = (-2.0, 2.0)
FLOAT32_MAX = float(np.finfo(np.float32).max)
FLOAT32_MIN = -FLOAT32_MAX


class InvalidMessage(ValueError):
    """A message that cannot be used; ``reason`` is a short key for counting."""

    def __init__(self, reason: str, message: str):
        super().__init__(message)
        self.reason = reason


def camera_namespace(camera_name: str) -> str:
    """Return the ROS namespace (one name token) of a calibration camera.

    Rule: characters other than letters, digits and '_' become '_'; a name that does not start
    with a letter gets the prefix 'cam' (Shelf/Campus cameras "0".."4" -> "cam0".."cam4").
    Topics are then ``/<namespace>/part_fields``, ``/<namespace>/camera_info``, ...
    """
    name = str(camera_name).strip()
    if not name:
        raise ValueError('camera name must not be empty')
    token = re.sub(r'[^A-Za-z0-9_]', '_', name)
    if not token[0].isalpha():
        token = 'cam' + token
    if not _TOKEN.match(token):
        raise ValueError(f'cannot map camera name {camera_name!r} to a ROS name')
    return token


def stamp_to_ns(stamp) -> int:
    """builtin_interfaces/Time -> integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


# -- part fields ------------------------------------------------------------------------------

def _decode(payload, encoding: int, count: int, what: str, signed: bool) -> np.ndarray:
    raw = memoryview(payload).cast('B')
    if encoding == PartFieldsMsg.ENCODING_FLOAT32:
        if len(raw) != 4 * count:
            raise InvalidMessage(
                'wrong_size', f'{what}: expected {4 * count} bytes (float32), got {len(raw)}')
        values = np.frombuffer(raw, dtype='<f4').astype(np.float32)
        if not np.isfinite(values).all():
            raise InvalidMessage('nan_or_inf', f'{what} contain NaN or inf')
        return values
    if encoding == PartFieldsMsg.ENCODING_UINT8:
        if len(raw) != count:
            raise InvalidMessage(
                'wrong_size', f'{what}: expected {count} bytes (uint8), got {len(raw)}')
        return decode_uint8(np.frombuffer(raw, dtype=np.uint8), signed)
    raise InvalidMessage(
        'bad_encoding', f'unknown encoding {encoding} (expected ENCODING_FLOAT32=0 or '
        f'ENCODING_UINT8=1)')


def _check_range(values: np.ndarray, bounds, what: str):
    low, high = bounds
    if values.size and (values.min() < low or values.max() > high):
        raise InvalidMessage('out_of_range', f'{what} hold values in {values.min():g} .. '
                             f'{values.max():g}, outside [{low:g}, {high:g}]')


def _limb_sources(limb_names: Sequence[str]):
    """Per model limb: (index in the message, sign); a reversed 'b-a' limb flips the PAF."""
    index = {name: i for i, name in enumerate(limb_names)}
    sources = []
    for name in LIMB_NAMES:
        if name in index:
            sources.append((index[name], 1.0))
            continue
        first, second = name.split('-')
        reversed_name = f'{second}-{first}'
        if reversed_name not in index:
            raise InvalidMessage(
                'bad_names', f'limb {name!r} missing from limb_names {list(limb_names)}')
        sources.append((index[reversed_name], -1.0))
    return sources


def part_fields_from_msg(msg, image_size=None) -> PartFields:
    """Decode and validate a mvbayes_msgs/PartFields into core PartFields (model order).

    Joints and limbs are matched by name, so any order or a superset is accepted; a limb named
    in reverse ('b-a') has its PAF negated. `image_size`: the calibrated (width, height) of
    the camera; given, the field's geometry must fit it whether or not the message states its
    image size (core.field_checks.field_geometry_problem), checked before anything is
    allocated. Raises InvalidMessage (a ValueError with a `reason` for counting) on any
    inconsistency: geometry, sizes, names, encoding, NaN/inf, values out of range.
    """
    stated = (msg.image_width, msg.image_height)
    if image_size is not None:
        problem = field_geometry_problem(msg.height, msg.width, msg.stride, image_size, stated)
        if problem is not None:
            raise InvalidMessage(*problem)
    stride = float(msg.stride)
    if not (math.isfinite(stride) and stride > 0):
        raise InvalidMessage('bad_stride', f'stride must be finite and > 0, got {msg.stride}')
    height, width = int(msg.height), int(msg.width)
    if height <= 0 or width <= 0 or height * width > MAX_FIELD_CELLS:
        raise InvalidMessage('wrong_size', f'field size {height} x {width} is empty or too large')
    if image_size is None and msg.image_width > 0 and msg.image_height > 0:
        # Field size is ceil(image / stride); allow one cell of rounding either way.
        for name, cells, pixels in (('height', height, msg.image_height),
                                    ('width', width, msg.image_width)):
            if abs(cells - pixels / stride) > 1.0:
                raise InvalidMessage(
                    'wrong_size', f'field {name} {cells} does not match image {name} {pixels} '
                    f'at stride {stride:g} (expected {math.ceil(pixels / stride)})')
    joint_names = list(msg.joint_names)
    limb_names = list(msg.limb_names)
    if len(set(joint_names)) != len(joint_names) or len(set(limb_names)) != len(limb_names):
        raise InvalidMessage('bad_names', 'joint_names and limb_names must not repeat')
    missing = [j for j in JOINT_NAMES if j not in joint_names]
    if missing:
        raise InvalidMessage(
            'bad_names', f'joints {missing} missing from joint_names {joint_names}')
    limb_sources = _limb_sources(limb_names)
    cells = height * width
    if msg.encoding == PartFieldsMsg.ENCODING_UINT8:
        return _uint8_fields(msg, joint_names, limb_names, limb_sources, height, width, stride)
    conf = _decode(msg.confidence, msg.encoding, len(joint_names) * cells, 'confidence maps',
                   signed=False).reshape(len(joint_names), height, width)
    pafs = _decode(msg.pafs, msg.encoding, len(limb_names) * 2 * cells, 'PAFs',
                   signed=True).reshape(len(limb_names), 2, height, width)
    conf = conf[[joint_names.index(j) for j in JOINT_NAMES]]
    _check_range(conf, CONFIDENCE_RANGE, 'confidence maps')
    _check_range(pafs, PAF_RANGE, 'PAFs')
    paf_index = [i for i, _ in limb_sources]
    paf_sign = np.array([s for _, s in limb_sources], np.float32)[:, None, None, None]
    paf = pafs[paf_index] * paf_sign
    # Confidences are probabilities: a slightly negative float from a network would break the
    # likelihood's square roots downstream, so clip rather than reject.
    fields = PartFields(np.clip(conf, 0.0, 1.0), np.ascontiguousarray(paf, np.float32), stride)
    try:
        fields.validate()
    except ValueError as err:
        raise InvalidMessage('malformed', str(err)) from err
    return fields


def _uint8_fields(msg, joint_names, limb_names, limb_sources, height, width,
                  stride) -> PartFields:
    """Decode a uint8 message (`part_fields_from_msg`), two passes per array.

    Every byte decodes to a finite value inside CONFIDENCE_RANGE and PAF_RANGE, so only
    the sizes are checked (`field_decoding`).
    """
    cells = height * width
    for payload, count, what in ((msg.confidence, len(joint_names) * cells, 'confidence maps'),
                                 (msg.pafs, len(limb_names) * 2 * cells, 'PAFs')):
        if len(memoryview(payload).cast('B')) != count:
            raise InvalidMessage(
                'wrong_size', f'{what}: expected {count} bytes (uint8), got {len(payload)}')
    conf, paf = decode_uint8_fields(msg.confidence, msg.pafs,
                                    [joint_names.index(j) for j in JOINT_NAMES], limb_sources,
                                    height, width)
    return PartFields(conf, paf, stride)


def part_fields_to_msg(fields: PartFields, image_size, header=None,
                       encoding: int = PartFieldsMsg.ENCODING_FLOAT32) -> PartFieldsMsg:
    """Encode core PartFields as a mvbayes_msgs/PartFields; image_size is (width, height)."""
    fields.validate()
    msg = PartFieldsMsg()
    if header is not None:
        msg.header = header
    msg.image_width, msg.image_height = (int(v) for v in image_size)
    msg.stride = float(fields.stride)
    msg.height, msg.width = (int(v) for v in fields.conf.shape[1:])
    msg.joint_names = list(JOINT_NAMES)
    msg.limb_names = list(LIMB_NAMES)
    msg.encoding = int(encoding)
    if encoding == PartFieldsMsg.ENCODING_FLOAT32:
        msg.confidence = np.ascontiguousarray(fields.conf, '<f4').tobytes()
        msg.pafs = np.ascontiguousarray(fields.paf, '<f4').tobytes()
    elif encoding == PartFieldsMsg.ENCODING_UINT8:
        conf_q, paf_q = encode_uint8(fields)
        msg.confidence = conf_q.tobytes()
        msg.pafs = paf_q.tobytes()
    else:
        raise ValueError(f'unknown encoding {encoding}')
    return msg


# -- camera_info ------------------------------------------------------------------------------

def check_camera_info(msg, camera, rel_tol: float = 0.01,
                      abs_tol_px: float = 2.0) -> Optional[str]:
    """Check a sensor_msgs/CameraInfo against a calibrated core Camera.

    Raises ValueError when the message is unusable (zero or non-finite K); returns a warning
    string when its intrinsics or image size disagree with the calibration, None when they
    agree. Focal lengths are compared relatively (rel_tol), the principal point in pixels
    (abs_tol_px); a camera_info of a resized image is reported as a size mismatch.
    """
    k = np.asarray(msg.k, float)
    if k.size != 9 or not np.isfinite(k).all():
        raise InvalidMessage('bad_camera_info', 'camera_info K is not 9 finite values')
    k = k.reshape(3, 3)
    if k[0, 0] <= 0 or k[1, 1] <= 0 or abs(np.linalg.det(k)) < 1e-9:
        raise InvalidMessage(
            'zero_k', f'camera_info K is zero or singular (fx={k[0, 0]:g}, fy={k[1, 1]:g})')
    problems = []
    size = (int(msg.width), int(msg.height))
    if all(size) and size != (camera.width, camera.height):
        problems.append(f'image size {msg.width}x{msg.height} != calibration '
                        f'{camera.width}x{camera.height}')
    expected = camera.K
    for label, (r, c) in (('fx', (0, 0)), ('fy', (1, 1))):
        if abs(k[r, c] - expected[r, c]) > rel_tol * abs(expected[r, c]):
            problems.append(f'{label} {k[r, c]:.2f} != {expected[r, c]:.2f}')
    for label, (r, c) in (('cx', (0, 2)), ('cy', (1, 2))):
        if abs(k[r, c] - expected[r, c]) > abs_tol_px:
            problems.append(f'{label} {k[r, c]:.2f} != {expected[r, c]:.2f}')
    if not problems:
        return None
    return (f'camera_info of camera {camera.name} disagrees with the calibration file: '
            + '; '.join(problems) + ' (the calibration file is used)')


# -- tracker output ---------------------------------------------------------------------------

def _state_code(estimate) -> int:
    state = str(estimate.state).lower()
    if state == 'tentative':
        return TrackedSkeleton.TENTATIVE
    if state == 'lost' or int(estimate.frames_unobserved) > 0:
        return TrackedSkeleton.LOST
    return TrackedSkeleton.CONFIRMED


def tracked_skeleton_msg(estimate, confidence_threshold: float, root=None,
                         heading: float = math.nan, velocity=None,
                         confidence: float = 0.0) -> TrackedSkeleton:
    """Convert one core TrackEstimate into a TrackedSkeleton (joints in model order).

    root (3,), heading (rad), velocity (3,) in m/s and the normalised track confidence are
    the version-2 summaries (`skeleton_array_msg` computes them for a whole frame).
    """
    joints = np.asarray(estimate.joints, float).reshape(NUM_JOINTS, 3)
    std = np.asarray(estimate.std, float).reshape(NUM_JOINTS)
    joint_conf = np.asarray(estimate.confidence, float).reshape(NUM_JOINTS)
    valid = (joint_conf > confidence_threshold) & np.isfinite(joints).all(axis=1)
    skeleton = TrackedSkeleton()
    skeleton.track_id = int(estimate.track_id)
    skeleton.state = _state_code(estimate)
    skeleton.age = max(0, int(estimate.age))
    skeleton.frames_unobserved = max(0, int(estimate.frames_unobserved))
    # float32 field: keep the score finite and in range (a dying track may reach -inf).
    skeleton.score = _clip_scalar(estimate.score, FLOAT32_MIN, FLOAT32_MAX, nan=FLOAT32_MIN)
    # tolist(): Python floats and bools in one call, not a numpy scalar per element.
    skeleton.joints = [Point(x=x, y=y, z=z) for x, y, z in joints.tolist()]
    skeleton.position_std = std.tolist()
    skeleton.joint_confidence = np.clip(np.nan_to_num(joint_conf), 0, 1).tolist()
    skeleton.joint_valid = valid.tolist()
    root = root_positions(joints[None])[0] if root is None else np.asarray(root, float)
    skeleton.root_position = Point(x=float(root[0]), y=float(root[1]), z=float(root[2]))
    skeleton.heading = float(heading)
    speed = np.full(3, math.nan) if velocity is None else np.asarray(velocity, float)
    skeleton.velocity = Vector3(x=float(speed[0]), y=float(speed[1]), z=float(speed[2]))
    covariance = getattr(estimate, 'covariance', None)
    covariance = (np.full((NUM_JOINTS, 3, 3), math.nan) if covariance is None
                  else np.asarray(covariance, float).reshape(NUM_JOINTS, 3, 3))
    skeleton.position_covariance = covariance.astype(np.float32).ravel()
    skeleton.confidence = _clip_scalar(confidence, 0.0, 1.0, nan=0.0)
    return skeleton


def _clip_scalar(value, low: float, high: float, nan: float) -> float:
    """`float(np.clip(np.nan_to_num(value, nan=nan), low, high))` without numpy's overhead."""
    value = float(value)
    return nan if math.isnan(value) else min(max(value, low), high)


class FrameInterval:
    """Seconds between the stamps of consecutive processed frames (velocity m/frame -> m/s)."""

    def __init__(self):
        self.last_ns: Optional[int] = None

    def update(self, stamp_ns: int) -> Optional[float]:
        """Return the interval to the previous stamp (None: first frame or not forward)."""
        last, self.last_ns = self.last_ns, int(stamp_ns)
        if last is None or stamp_ns <= last:
            return None
        return (stamp_ns - last) / 1e9


def skeleton_array_msg(estimates: Iterable, header, confidence_threshold: float,
                       frame_interval: Optional[float] = None,
                       score_thresholds: Optional[Tuple[float, float]] = None,
                       ended_track_ids: Sequence[int] = ()) -> TrackedSkeletonArray:
    """Convert the tracker's estimates of one frame into a TrackedSkeletonArray (version 2).

    frame_interval: seconds since the previous processed frame, for the velocity in m/s
    (None: velocity NaN). score_thresholds: (kill_threshold, trigger_threshold) of the
    tracker for the normalised confidence (None: the TrackerConfig defaults).
    """
    estimates = list(estimates)
    msg = TrackedSkeletonArray()
    msg.header = header
    msg.joint_names = list(JOINT_NAMES)
    msg.limb_names = list(LIMB_NAMES)
    msg.ended_track_ids = [int(t) for t in ended_track_ids]
    if not estimates:
        return msg
    joints = np.stack([np.asarray(e.joints, float).reshape(NUM_JOINTS, 3) for e in estimates])
    roots = root_positions(joints)
    facing = headings(joints)
    if score_thresholds is None:
        from ..core.tracker import TrackerConfig   # torch: only when the caller gives none
        score_thresholds = (TrackerConfig.kill_threshold, TrackerConfig.trigger_threshold)
    kill, trigger = score_thresholds
    confidence = track_confidences([float(e.score) for e in estimates], kill, trigger)
    msg.skeletons = []
    for i, estimate in enumerate(estimates):
        step = getattr(estimate, 'velocity', None)
        velocity = None if step is None or not frame_interval else \
            np.asarray(step, float) / frame_interval
        msg.skeletons.append(tracked_skeleton_msg(estimate, confidence_threshold, roots[i],
                                                  facing[i], velocity, confidence[i]))
    return msg
