# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Tests of the message <-> array conversions (mvbayes_ros.ros.conversions)."""
from dataclasses import dataclass
import math

import numpy as np
import pytest

pytest.importorskip('mvbayes_msgs.msg', reason='mvbayes_msgs is not built or not sourced '
                    '(bash scripts/setup.sh && source scripts/env.sh)')

from builtin_interfaces.msg import Time  # noqa: E402, I100
from mvbayes_msgs.msg import PartFields as PartFieldsMsg  # noqa: E402
from mvbayes_msgs.msg import TrackedSkeleton  # noqa: E402
from mvbayes_ros.core.cameras import Camera  # noqa: E402
from mvbayes_ros.core.fields import PartFields  # noqa: E402
from mvbayes_ros.core.skeleton import JOINT_NAMES, LIMB_NAMES, NUM_JOINTS, NUM_LIMBS  # noqa
from mvbayes_ros.ros import conversions as conv  # noqa: E402
from sensor_msgs.msg import CameraInfo  # noqa: E402
from std_msgs.msg import Header  # noqa: E402

H, W, STRIDE = 6, 9, 8.0
IMAGE_SIZE = (72, 44)  # ceil(72 / 8) = 9, ceil(44 / 8) = 6


def random_fields(seed=0):
    rng = np.random.default_rng(seed)
    conf = rng.random((NUM_JOINTS, H, W), dtype=np.float32)
    paf = rng.uniform(-1, 1, (NUM_LIMBS, 2, H, W)).astype(np.float32)
    return PartFields(conf, paf, STRIDE)


def test_camera_namespace_rule():
    assert [conv.camera_namespace(str(i)) for i in range(5)] == [f'cam{i}' for i in range(5)]
    assert conv.camera_namespace('left') == 'left'
    assert conv.camera_namespace('Camera 1') == 'Camera_1'
    assert conv.camera_namespace('_x') == 'cam_x'
    assert conv.camera_namespace('cam-3.hd') == 'cam_3_hd'
    with pytest.raises(ValueError):
        conv.camera_namespace('  ')


def test_stamp_to_ns():
    assert conv.stamp_to_ns(Time(sec=3, nanosec=5)) == 3_000_000_005


def test_float32_round_trip_is_exact():
    fields = random_fields()
    header = Header(frame_id='cam0_optical')
    msg = conv.part_fields_to_msg(fields, IMAGE_SIZE, header)
    assert (msg.height, msg.width, msg.stride) == (H, W, STRIDE)
    assert len(msg.confidence) == 4 * NUM_JOINTS * H * W
    back = conv.part_fields_from_msg(msg)
    np.testing.assert_array_equal(back.conf, fields.conf)
    np.testing.assert_array_equal(back.paf, fields.paf)
    assert back.stride == STRIDE


def test_uint8_round_trip_within_quantisation():
    fields = random_fields(1)
    msg = conv.part_fields_to_msg(fields, IMAGE_SIZE, encoding=PartFieldsMsg.ENCODING_UINT8)
    assert len(msg.confidence) == NUM_JOINTS * H * W
    assert len(msg.pafs) == NUM_LIMBS * 2 * H * W
    back = conv.part_fields_from_msg(msg)
    assert np.abs(back.conf - fields.conf).max() <= 0.5 / 255 + 1e-6
    assert np.abs(back.paf - fields.paf).max() <= 0.5 / 127 + 1e-6
    assert back.paf.min() >= -1.0


def test_uint8_decoding_rule():
    msg = conv.part_fields_to_msg(random_fields(), IMAGE_SIZE,
                                  encoding=PartFieldsMsg.ENCODING_UINT8)
    msg.confidence = bytes([255] * (NUM_JOINTS * H * W))
    msg.pafs = bytes([128] * (NUM_LIMBS * 2 * H * W))
    back = conv.part_fields_from_msg(msg)
    assert np.all(back.conf == 1.0) and np.all(back.paf == 0.0)


def test_names_are_matched_in_any_order_and_reversed_limbs_flip():
    fields = random_fields(2)
    msg = conv.part_fields_to_msg(fields, IMAGE_SIZE)
    conf = fields.conf[::-1].copy()
    paf = fields.paf.copy()
    paf[0] *= -1  # publish the first limb the other way round
    first, second = LIMB_NAMES[0].split('-')
    msg.joint_names = list(JOINT_NAMES[::-1])
    msg.limb_names = [f'{second}-{first}'] + list(LIMB_NAMES[1:])
    msg.confidence = conf.astype('<f4').tobytes()
    msg.pafs = paf.astype('<f4').tobytes()
    back = conv.part_fields_from_msg(msg)
    np.testing.assert_array_equal(back.conf, fields.conf)
    np.testing.assert_array_equal(back.paf, fields.paf)


def test_extra_joints_are_ignored():
    fields = random_fields(3)
    msg = conv.part_fields_to_msg(fields, IMAGE_SIZE)
    extra = np.full((1, H, W), 0.5, np.float32)
    msg.joint_names = list(JOINT_NAMES) + ['left_ear']
    msg.confidence = np.concatenate([fields.conf, extra]).astype('<f4').tobytes()
    np.testing.assert_array_equal(conv.part_fields_from_msg(msg).conf, fields.conf)


def corrupt(**changes):
    msg = conv.part_fields_to_msg(random_fields(), IMAGE_SIZE)
    for name, value in changes.items():
        setattr(msg, name, value)
    return msg


NAN_CONF = np.full((NUM_JOINTS, H, W), np.nan, '<f4').tobytes()
INF_PAF = np.full((NUM_LIMBS, 2, H, W), np.inf, '<f4').tobytes()


@pytest.mark.parametrize('changes, message', [
    ({'confidence': bytes(10)}, 'expected'),
    ({'pafs': bytes(4 * NUM_LIMBS * 2 * H * W - 4)}, 'expected'),
    ({'confidence': NAN_CONF}, 'NaN or inf'),
    ({'pafs': INF_PAF}, 'NaN or inf'),
    ({'encoding': 7}, 'unknown encoding'),
    ({'stride': 0.0}, 'stride'),
    ({'stride': float('nan')}, 'stride'),
    ({'height': 0}, 'field size'),
    ({'height': 12}, 'does not match image height'),
    ({'width': 3}, 'does not match image width'),
    ({'joint_names': list(JOINT_NAMES[:-1])}, 'missing from joint_names'),
    ({'joint_names': list(JOINT_NAMES[:-1]) + ['left_hip']}, 'must not repeat'),
    ({'limb_names': list(LIMB_NAMES[:-1]) + ['nose-neck-x']}, 'missing from limb_names'),
])
def test_malformed_part_fields_are_rejected(changes, message):
    with pytest.raises(ValueError, match=message):
        conv.part_fields_from_msg(corrupt(**changes))


def test_negative_float_confidence_is_clipped():
    fields = random_fields()
    fields.conf[0, 0, 0] = -0.01
    back = conv.part_fields_from_msg(conv.part_fields_to_msg(fields, IMAGE_SIZE))
    assert back.conf[0, 0, 0] == 0.0


def shelf_camera():
    k = np.array([[1000.0, 0, 640], [0, 1000.0, 480], [0, 0, 1]])
    return Camera('0', k, np.eye(3), np.zeros(3), 1280, 960)


def camera_info(fx=1000.0, fy=1000.0, cx=640.0, cy=480.0, width=1280, height=960):
    msg = CameraInfo(width=width, height=height)
    msg.k = [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]
    return msg


def test_camera_info_matching_calibration():
    assert conv.check_camera_info(camera_info(fx=1005.0, cx=641.5), shelf_camera()) is None
    # Size 0 means 'unset' in many drivers: only K is checked then.
    assert conv.check_camera_info(camera_info(width=0, height=0), shelf_camera()) is None


@pytest.mark.parametrize('kwargs, text', [
    ({'fx': 1100.0}, 'fx'), ({'fy': 900.0}, 'fy'), ({'cx': 600.0}, 'cx'), ({'cy': 500.0}, 'cy'),
    ({'width': 640, 'height': 480}, 'image size 640x480'),
])
def test_camera_info_mismatch_is_a_warning(kwargs, text):
    warning = conv.check_camera_info(camera_info(**kwargs), shelf_camera())
    assert warning is not None and text in warning and 'camera 0' in warning


@pytest.mark.parametrize('k', [[0.0] * 9, [math.nan] + [0.0] * 8,
                               [1000.0, 0, 640, 0, 0.0, 480, 0, 0, 1]])
def test_camera_info_with_unusable_k_is_an_error(k):
    msg = camera_info()
    msg.k = k
    with pytest.raises(ValueError, match='K'):
        conv.check_camera_info(msg, shelf_camera())


@dataclass
class Estimate:
    track_id: int
    joints: np.ndarray
    std: np.ndarray
    confidence: np.ndarray
    age: int
    frames_unobserved: int
    state: str
    score: float


def test_skeleton_array_from_estimates():
    joints = np.arange(NUM_JOINTS * 3, dtype=float).reshape(NUM_JOINTS, 3)
    confidence = np.linspace(0, 1, NUM_JOINTS)
    estimates = [
        Estimate(7, joints, np.full(NUM_JOINTS, 0.02), confidence, 12, 0, 'confirmed', -3.5),
        Estimate(9, joints + 1, np.full(NUM_JOINTS, 0.1), confidence, 1, 0, 'tentative', -9.0),
        Estimate(4, joints, np.full(NUM_JOINTS, 0.3), confidence, 30, 2, 'confirmed',
                 -math.inf),
    ]
    header = Header(frame_id='world', stamp=Time(sec=10, nanosec=40_000_000))
    msg = conv.skeleton_array_msg(estimates, header, confidence_threshold=0.5)
    assert msg.header == header
    assert list(msg.joint_names) == list(JOINT_NAMES)
    assert [s.track_id for s in msg.skeletons] == [7, 9, 4]
    assert [s.state for s in msg.skeletons] == [TrackedSkeleton.CONFIRMED,
                                                TrackedSkeleton.TENTATIVE, TrackedSkeleton.LOST]
    first = msg.skeletons[0]
    assert (first.age, first.frames_unobserved) == (12, 0)
    assert first.score == pytest.approx(-3.5)
    assert (first.joints[2].x, first.joints[2].y, first.joints[2].z) == (6.0, 7.0, 8.0)
    assert list(first.joint_valid) == list(confidence > 0.5)
    assert first.position_std[0] == pytest.approx(0.02)
    assert math.isfinite(msg.skeletons[2].score) and msg.skeletons[2].score < -1e30
    for skeleton in msg.skeletons:
        assert len(skeleton.joints) == len(skeleton.position_std) == NUM_JOINTS
        assert len(skeleton.joint_confidence) == len(skeleton.joint_valid) == NUM_JOINTS


def test_non_finite_joint_is_invalid():
    joints = np.zeros((NUM_JOINTS, 3))
    joints[3] = np.nan
    estimate = Estimate(1, joints, np.zeros(NUM_JOINTS), np.ones(NUM_JOINTS), 0, 0,
                        'confirmed', 0.0)
    skeleton = conv.tracked_skeleton_msg(estimate, 0.1)
    assert skeleton.joint_valid[3] is False and skeleton.joint_valid[2] is True


@pytest.mark.parametrize('changes, reason', [
    ({'confidence': bytes(10)}, 'wrong_size'), ({'confidence': NAN_CONF}, 'nan_or_inf'),
    ({'encoding': 7}, 'bad_encoding'), ({'stride': -1.0}, 'bad_stride'),
    ({'joint_names': []}, 'bad_names'),
])
def test_rejections_carry_a_reason_for_counting(changes, reason):
    with pytest.raises(conv.InvalidMessage) as error:
        conv.part_fields_from_msg(corrupt(**changes))
    assert error.value.reason == reason
