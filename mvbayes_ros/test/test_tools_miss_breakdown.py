# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""miss_breakdown: every ground-truth joint in one class, and the spread-growth what-if."""
from mvbayes_ros.core.skeleton import JOINT_INDEX, NUM_JOINTS
from mvbayes_ros.tools.miss_breakdown import CLASSES, classify, with_growth
import numpy as np

WRIST = JOINT_INDEX['left_wrist']
NOSE = JOINT_INDEX['nose']


def _frame(wrist_off=0.0, wrist_std=0.03, seen=True, lost=False, views=3):
    """Return one recorded frame: one person, one track on it."""
    truth = np.random.default_rng(0).normal(size=(1, NUM_JOINTS, 3))
    joints = truth.copy()
    joints[0, WRIST, 0] += wrist_off
    std = np.full((1, NUM_JOINTS), 0.03)
    std[0, WRIST] = wrist_std
    return {'gt_ids': np.array([7]), 'gt': truth, 'views': np.full((1, NUM_JOINTS), views),
            'ids': np.array([3]), 'joints': joints, 'std': std,
            'confidence': np.ones((1, NUM_JOINTS)), 'lost': np.array([lost]),
            'seen_twice': np.full((1, NUM_JOINTS), seen)}


def _wrist_class(frame):
    counts, _ = classify({'frames': [frame]}, max_std=0.1)
    return CLASSES[int(np.flatnonzero(counts[WRIST].sum(0))[0])]


def test_each_joint_falls_in_the_class_of_its_cause():
    assert _wrist_class(_frame()) == 'reported'
    assert _wrist_class(_frame(wrist_std=0.2)) == 'spread'
    assert _wrist_class(_frame(lost=True)) == 'lost'
    assert _wrist_class(_frame(wrist_off=0.3)) == 'off'
    assert _wrist_class(_frame(wrist_off=0.3, wrist_std=0.2)) == 'off_hidden'
    counts, _ = classify({'frames': [_frame()]}, max_std=0.1)
    assert counts.sum() == NUM_JOINTS           # one class per joint
    assert counts[NOSE, 3, CLASSES.index('reported')] == 1   # counted under its 3 views


def test_growth_hides_a_joint_two_views_have_not_seen_for_long():
    run = {'frames': [_frame(seen=False) for _ in range(12)]}
    grown = with_growth(run, 0.01)['frames']
    assert np.isclose(grown[0]['std'][0, WRIST], np.hypot(0.03, 0.01))
    assert np.isclose(grown[-1]['std'][0, WRIST], np.hypot(0.03, 0.12))
    assert np.allclose(with_growth(run, 0.0)['frames'][-1]['std'], run['frames'][-1]['std'])
    seen_again = with_growth({'frames': run['frames'] + [_frame(seen=True)]}, 0.01)['frames']
    assert np.isclose(seen_again[-1]['std'][0, WRIST], 0.03)
