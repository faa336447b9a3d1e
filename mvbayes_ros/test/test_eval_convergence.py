# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Time to converge on hand-made tracks: right at once, a wrong arm that heals, never right."""
from mvbayes_ros.core.skeleton import JOINT_INDEX, NUM_JOINTS
from mvbayes_ros.evaluation.convergence import time_to_converge
import numpy as np

WRIST = JOINT_INDEX['right_wrist']


def _walk(frames, offset=0.0):
    rng = np.random.default_rng(3)
    shape = rng.normal(0.0, 0.3, (NUM_JOINTS, 3)) + [offset, 0.0, 1.0]
    return np.array([shape + [0.0, 0.02 * t, 0.0] for t in range(frames)])


def test_wrong_wrist_that_heals_after_twelve_frames():
    truth_poses = _walk(40)
    predicted = truth_poses.copy()
    predicted[:12, WRIST] += [0.0, 0.0, 0.5]        # 0.5 m off for the first 12 frames
    truth = [(np.array([4]), truth_poses[t][None]) for t in range(40)]
    preds = [(np.array([9]), predicted[t][None]) for t in range(40)]
    result = time_to_converge(truth, preds)
    assert list(result.person_ids) == [4]
    assert result.frames[0, WRIST] == 12
    others = np.delete(result.frames[0], WRIST)
    assert np.all(others == 0)
    summary = result.summary()['right_wrist']
    assert summary['converged'] == 1.0 and summary['median_frames'] == 12


def test_a_right_frame_now_and_then_is_not_convergence():
    truth_poses = _walk(30)
    predicted = truth_poses.copy()
    predicted[:, WRIST] += [0.0, 0.0, 0.5]
    predicted[::4, WRIST] = truth_poses[::4, WRIST]     # right every fourth frame only
    truth = [(np.array([0]), truth_poses[t][None]) for t in range(30)]
    preds = [(np.array([0]), predicted[t][None]) for t in range(30)]
    result = time_to_converge(truth, preds)
    assert np.isnan(result.frames[0, WRIST])
    assert result.summary()['right_wrist']['converged'] == 0.0


def test_entering_person_counted_from_its_own_first_frame_and_matched_among_others():
    a, b = _walk(30), _walk(30, offset=2.0)
    truth, preds = [], []
    for t in range(30):
        if t < 10:     # b enters at frame 10 and is tracked from frame 13 on
            truth.append((np.array([0]), a[t][None]))
            preds.append((np.array([1]), a[t][None]))
        else:
            truth.append((np.array([0, 5]), np.stack([a[t], b[t]])))
            tracked = [a[t]] + ([b[t]] if t >= 13 else [])
            preds.append((np.array([1, 2][:len(tracked)]), np.stack(tracked)))
    result = time_to_converge(truth, preds, entering_only=True)
    assert list(result.person_ids) == [5] and list(result.first_frames) == [10]
    assert np.all(result.frames[0] == 3)
    everyone = time_to_converge(truth, preds)
    assert list(everyone.person_ids) == [0, 5] and np.all(everyone.frames[0] == 0)
