# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Tests of the Shelf PCP protocol on hand-made cases."""
from mvbayes_ros.core.skeleton import JOINT_INDEX
from mvbayes_ros.data.shelf import GroundTruthFrame
from mvbayes_ros.evaluation.pcp import evaluate_pcp, part_correct, PART_NAMES, to_gt_layout
import numpy as np
import pytest


def _pose(offset=(0.0, 0.0, 0.0)):
    """Return a standing 14-joint pose (our order), metres, z up, shifted by offset."""
    joints = {
        'left_hip': (0.1, 0, 0.9), 'left_knee': (0.1, 0, 0.5), 'left_ankle': (0.1, 0, 0.1),
        'right_hip': (-0.1, 0, 0.9), 'right_knee': (-0.1, 0, 0.5), 'right_ankle': (-0.1, 0, 0.1),
        'left_shoulder': (0.2, 0, 1.45), 'left_elbow': (0.45, 0, 1.45),
        'left_wrist': (0.7, 0, 1.45), 'right_shoulder': (-0.2, 0, 1.45),
        'right_elbow': (-0.45, 0, 1.45), 'right_wrist': (-0.7, 0, 1.45),
        'neck': (0, 0, 1.5), 'nose': (0, 0.05, 1.65),
    }
    pose = np.array([joints[n] for n in sorted(joints, key=JOINT_INDEX.get)])
    return pose + np.asarray(offset)


def _ground_truth(frames, actors):
    """GT frames {frame: GroundTruthFrame} from {actor: 14-joint pose} per frame."""
    out = {}
    for frame in frames:
        gt = GroundTruthFrame()
        for actor, pose in actors.items():
            gt.joints[actor] = to_gt_layout(pose)
            gt.valid[actor] = np.ones(15, bool)
        out[frame] = gt
    return out


def test_head_derivation_from_nose_and_shoulders():
    gt = to_gt_layout(_pose())
    centre = np.array([0, 0, 1.45])
    np.testing.assert_allclose(gt[12], centre + 0.5 * np.array([0, 0.05, 0.2]))
    np.testing.assert_allclose(gt[13], centre + np.array([0, 0.0375, 0.3]))
    np.testing.assert_allclose(gt[14], [0, 0, 0.9])
    np.testing.assert_allclose(gt[0], [-0.1, 0, 0.1])  # right ankle first


def test_perfect_prediction_scores_100():
    gt = _ground_truth(range(300, 305), {0: _pose(), 2: _pose((2, 0, 0))})
    preds = {f: np.stack([_pose((2, 0, 0)), _pose()]) for f in range(300, 305)}
    result = evaluate_pcp(preds, gt)
    assert result.per_actor == {0: 100.0, 2: 100.0}
    assert result.aavg == 100.0 and result.gavg == 100.0
    assert result.frames_per_actor == {0: 5, 2: 5}
    assert 'A1' in result.table() and 'A3' in result.table()


def test_broken_limb_costs_exactly_that_part():
    gt = _ground_truth([300], {0: _pose()})
    pred = _pose()
    # Left lower arm is 0.25 m long: moving the wrist 0.3 m makes the mean endpoint error
    # 0.15 m > 0.125 m (wrong); 0.2 m gives 0.1 m (still correct).
    pred[JOINT_INDEX['left_wrist'], 2] += 0.3
    result = evaluate_pcp({300: pred[None]}, gt)
    wrong = [PART_NAMES[i] for i in np.flatnonzero(result.per_actor_part[0] < 100)]
    assert wrong == ['left_lower_arm']
    assert result.per_actor[0] == pytest.approx(90.0)
    pred[JOINT_INDEX['left_wrist'], 2] -= 0.1
    assert evaluate_pcp({300: pred[None]}, gt).per_actor[0] == 100.0


def test_threshold_is_inclusive_and_nan_is_wrong():
    gt = to_gt_layout(_pose())
    pred = gt.copy()
    pred[0] += [0, 0, 0.4]  # right ankle; the lower leg is 0.4 m: mean error 0.2 = half length
    correct, scored = part_correct(pred, gt)
    assert correct[0] and scored.all()
    pred[11] = np.nan
    correct, _ = part_correct(pred, gt)
    assert not correct[7] and correct[6]


def test_missing_prediction_counts_as_wrong():
    gt = _ground_truth([300, 301, 302, 303], {0: _pose()})
    preds = {300: _pose()[None], 301: np.zeros((0, 14, 3)), 303: _pose()[None]}
    result = evaluate_pcp(preds, gt)
    assert result.per_actor[0] == pytest.approx(50.0)
    assert result.missed_frames[0] == 2


def test_nearest_actor_matching_and_averages():
    a1, a3 = _pose(), _pose((1.0, 0, 0))
    gt = {}
    gt.update(_ground_truth([300, 301, 302], {0: a1}))
    gt.update(_ground_truth([303], {0: a1, 2: a3}))
    # A prediction near A3 but with a broken right upper arm, and an exact A1 further away:
    near_a3 = a3.copy()
    near_a3[JOINT_INDEX['right_elbow'], 2] += 0.5
    preds = {f: np.stack([near_a3, a1]) for f in range(300, 304)}
    result = evaluate_pcp(preds, gt)
    assert result.per_actor[0] == 100.0
    assert result.per_actor[2] == pytest.approx(80.0)  # upper and lower right arm wrong
    assert result.aavg == pytest.approx(90.0)
    assert result.gavg == pytest.approx(100 * (40 + 8) / 50)  # weighted by frames


def test_unscored_person_and_bad_input():
    gt = _ground_truth([300], {0: _pose(), 3: _pose((3, 0, 0))})
    result = evaluate_pcp({300: _pose()[None]}, gt)
    assert list(result.per_actor) == [0]
    with pytest.raises(ValueError, match='no ground truth'):
        evaluate_pcp({}, gt, frames=[301])
    with pytest.raises(ValueError, match=r'\(\.\.\., 14, 3\)'):
        evaluate_pcp({300: np.zeros((1, 15, 3))}, gt)


def test_ground_truth_from_synthetic_poses():
    from mvbayes_ros.evaluation.pcp import ground_truth_from_joints
    poses = np.stack([_pose(), _pose((2, 0, 0))])
    gt = ground_truth_from_joints({0: (np.array([0, 1]), poses), 1: (np.array([1]), poses[1:])})
    assert sorted(gt[0].joints) == [0, 1] and sorted(gt[1].joints) == [1]
    result = evaluate_pcp({0: poses, 1: poses[1:]}, gt, actors=(0, 1))
    assert result.per_actor == {0: 100.0, 1: 100.0} and result.frames_per_actor == {0: 1, 1: 2}
