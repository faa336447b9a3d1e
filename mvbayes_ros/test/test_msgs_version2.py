# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""TrackedSkeleton version 2: root, heading, velocity, covariance, confidence, limbs, ended."""
from types import SimpleNamespace

from mvbayes_ros.core import body_summary
from mvbayes_ros.core.build import build_tracker
from mvbayes_ros.core.skeleton import JOINT_INDEX, JOINT_NAMES, LIMB_NAMES, NUM_JOINTS
from mvbayes_ros.data.synthetic import make_ring_rig, SceneConfig, SyntheticScene
import numpy as np
import pytest
import torch

FAST = {'num_samples': 100, 'refine_samples': 20, 'motion_model': 'constant_velocity',
        'pose_generator': 'gaussian', 'subtractor': 'analytic'}


def _standing(facing_yaw: float, at=(1.0, 2.0)) -> np.ndarray:
    """Return a pose (J, 3) facing yaw (left-to-right = the facing turned by -90 deg)."""
    right = np.array([np.sin(facing_yaw), -np.cos(facing_yaw), 0.0])
    joints = np.zeros((NUM_JOINTS, 3))
    joints[:] = [at[0], at[1], 1.0]
    for name, side, height in (('hip', 0.1, 0.9), ('shoulder', 0.18, 1.4)):
        joints[JOINT_INDEX[f'left_{name}']] = [at[0], at[1], height] - side * right
        joints[JOINT_INDEX[f'right_{name}']] = [at[0], at[1], height] + side * right
    return joints


@pytest.mark.parametrize('yaw', [0.0, 0.7, np.pi / 2, -2.5, np.pi])
def test_root_and_heading(yaw):
    pose = _standing(yaw)
    root = body_summary.root_positions(pose[None])[0]
    np.testing.assert_allclose(root, [1.0, 2.0, 0.9])
    heading = body_summary.headings(pose[None])[0]
    assert np.isclose(np.cos(heading), np.cos(yaw)) and np.isclose(np.sin(heading), np.sin(yaw))
    assert -np.pi < heading <= np.pi


def test_heading_matches_the_motion_models_frame():
    """With hips alone, heading = theta + pi/2 of models.normalisation.frame_of."""
    from mvbayes_ros.models.normalisation import frame_of
    rng = np.random.default_rng(0)
    poses = rng.normal(size=(20, NUM_JOINTS, 3))
    for side in ('left_shoulder', 'right_shoulder'):
        poses[:, JOINT_INDEX[side]] = np.nan           # no shoulders: hips only
    _, rotation = frame_of(torch.as_tensor(np.nan_to_num(poses)))
    # R maps the world's facing direction onto +y: facing = R^T (0, 1, 0).
    facing = rotation.numpy().transpose(0, 2, 1) @ np.array([0.0, 1.0, 0.0])
    expected = np.arctan2(facing[:, 1], facing[:, 0])
    np.testing.assert_allclose(body_summary.headings(poses), expected, atol=1e-9)
    poses[:, JOINT_INDEX['left_hip']] = np.nan
    assert np.isnan(body_summary.headings(poses)).all()


def test_track_confidence_is_normalised_between_the_thresholds():
    confidence = body_summary.track_confidences([-np.inf, 0.5, 1.25, 2.0, 7.0, np.nan], 0.5, 2.0)
    np.testing.assert_allclose(confidence, [0.0, 0.0, 0.5, 1.0, 1.0, 0.0])


def test_tracker_reports_the_weighted_sample_covariance():
    rig = make_ring_rig(4)
    scene = SyntheticScene(rig, SceneConfig(num_people=2, num_frames=4), seed=1)
    tracker = build_tracker(rig, FAST)
    for t in range(4):
        estimates = tracker.step(scene.frame(t).fields)
    assert estimates
    for estimate in estimates:
        cov = estimate.covariance
        assert cov.shape == (NUM_JOINTS, 3, 3)
        np.testing.assert_allclose(cov, cov.transpose(0, 2, 1), atol=1e-9)
        assert (np.linalg.eigvalsh(cov) > -1e-9).all()
        # position_std is the RMS distance of the samples: the root of the trace.
        np.testing.assert_allclose(np.trace(cov, axis1=1, axis2=2), estimate.std ** 2,
                                   rtol=1e-4, atol=1e-10)
        assert estimate.velocity is None or estimate.velocity.shape == (3,)
    assert any(e.velocity is not None for e in estimates)


def _estimate(track_id, joints, score, velocity=None, covariance=None):
    return SimpleNamespace(track_id=track_id, joints=joints, std=np.full(NUM_JOINTS, 0.02),
                           confidence=np.ones(NUM_JOINTS), age=4, frames_unobserved=0,
                           state='confirmed', score=score, velocity=velocity,
                           covariance=covariance)


def test_skeleton_array_message_version_2():
    pytest.importorskip('mvbayes_msgs.msg', reason='needs the colcon-built mvbayes_msgs')
    from mvbayes_msgs.msg import TrackedSkeletonArray
    from mvbayes_ros.ros import conversions as conv
    from std_msgs.msg import Header
    assert TrackedSkeletonArray.VERSION == 2
    cov = np.zeros((NUM_JOINTS, 3, 3))
    cov[:, 0, 1] = cov[:, 1, 0] = 1e-4                   # off-diagonal: row-major order shows
    cov[:, 2, 2] = np.arange(NUM_JOINTS) * 1e-3
    estimates = [_estimate(3, _standing(0.7), 1.25, velocity=np.array([0.02, -0.01, 0.0]),
                           covariance=cov),
                 _estimate(8, _standing(-2.0, at=(0.0, 0.0)), -1.0)]
    interval = conv.FrameInterval()
    assert interval.update(12_000_000_000) is None
    dt = interval.update(12_040_000_000)
    assert dt == pytest.approx(0.04)
    msg = conv.skeleton_array_msg(estimates, Header(frame_id='world'), 0.5, frame_interval=dt,
                                  score_thresholds=(0.5, 2.0), ended_track_ids=[1, 6])
    assert list(msg.limb_names) == list(LIMB_NAMES) and list(msg.ended_track_ids) == [1, 6]
    first, second = msg.skeletons
    assert (first.root_position.x, first.root_position.y, first.root_position.z) == \
        pytest.approx((1.0, 2.0, 0.9))
    assert first.heading == pytest.approx(0.7, abs=1e-6)
    assert second.heading == pytest.approx(-2.0, abs=1e-6)
    # m per frame / 0.04 s per frame.
    assert (first.velocity.x, first.velocity.y, first.velocity.z) == \
        pytest.approx((0.5, -0.25, 0.0))
    assert np.isnan([second.velocity.x, second.velocity.y, second.velocity.z]).all()
    flat = np.asarray(first.position_covariance)
    assert flat.shape == (9 * NUM_JOINTS,)
    j = JOINT_NAMES.index('neck')
    np.testing.assert_allclose(flat[9 * j:9 * j + 9].reshape(3, 3), cov[j], rtol=1e-6)
    assert flat[9 * j + 1] == pytest.approx(1e-4) and flat[9 * j + 8] == pytest.approx(j * 1e-3)
    assert np.isnan(second.position_covariance).all()
    assert first.confidence == pytest.approx(0.5) and second.confidence == 0.0
