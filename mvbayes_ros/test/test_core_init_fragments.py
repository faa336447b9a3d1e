# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Initialisation: arm fragments join their person; two-view joints cannot borrow peaks."""
from mvbayes_ros.core.fragment_joining import join_fragments
from mvbayes_ros.core.generation import TEMPLATE_POSE
from mvbayes_ros.core.multiview_joints import consolidate_joint, dominated_groups, \
    project_linear
from mvbayes_ros.core.skeleton import JOINT_INDEX, LIMBS, NUM_JOINTS
from mvbayes_ros.data.synthetic import make_ring_rig
import numpy as np

from test_core_multiview_joints import _pairwise

TRUTH = TEMPLATE_POSE.numpy().astype(float) + np.array([0.0, 0.0, 1.0])
SHOULDER, ELBOW, WRIST = (JOINT_INDEX[n] for n in ('right_shoulder', 'right_elbow',
                                                   'right_wrist'))


def _connects(limb, a, b):
    """PAF support of a segment: high along the true limb, None more than 6 cm off it."""
    ja, jb = LIMBS[limb]
    error = np.linalg.norm(a - TRUTH[ja]) + np.linalg.norm(b - TRUTH[jb])
    return None if error > 0.06 else 1.0 - error


def _split_person(offset):
    """Joints with a second right shoulder `offset` from the true one; person and arm apart.

    The person took the second shoulder (point 0) and has no elbow or wrist; the fragment
    is the true shoulder (point 1), elbow and wrist: greedy assembly's split.
    """
    joints = [TRUTH[j][None].copy() for j in range(NUM_JOINTS)]
    joints[SHOULDER] = np.stack([TRUTH[SHOULDER] + offset, TRUTH[SHOULDER]])
    person = np.zeros(NUM_JOINTS, int)
    person[[ELBOW, WRIST]] = -1
    fragment = np.full(NUM_JOINTS, -1)
    fragment[[SHOULDER, ELBOW, WRIST]] = [1, 0, 0]
    return joints, person, fragment


def test_an_arm_fragment_joins_its_person_with_the_better_shoulder():
    joints, person, fragment = _split_person(np.array([0.05, 0.0, 0.0]))
    people = join_fragments([person, fragment], joints, _connects, min_joints=5,
                            max_distance=0.2)
    assert len(people) == 1
    assert (people[0] >= 0).all()
    assert people[0][SHOULDER] == 1       # the point the neck and the arm limbs support more


def test_a_fragment_too_far_from_the_person_stays_apart():
    # Another person's arm: its shoulder is 0.5 m from this person's.
    joints, person, fragment = _split_person(np.array([0.5, 0.0, 0.0]))
    people = join_fragments([person, fragment], joints, _connects, min_joints=5,
                            max_distance=0.2)
    assert len(people) == 2
    assert people[0][ELBOW] < 0


def test_a_fragment_no_limb_connects_stays_apart():
    joints, person, fragment = _split_person(np.array([0.05, 0.0, 0.0]))
    people = join_fragments([person, fragment], joints, lambda *_: None, min_joints=5,
                            max_distance=0.2)
    assert len(people) == 2


def test_dominated_groups_are_two_view_groups_sharing_a_peak_with_more_views():
    chosen = np.array([[0, 0, 0, 0, 0],     # group 0: views 0-3 (peak 0 in each)
                       [0, 1, 0, 0, 0],     # group 1: views 0, 1 (peak 0 of view 0: shared)
                       [1, 2, 0, 0, 0],     # group 2: views 0, 1, own peaks
                       [0, 0, 0, 0, 1]])    # group 3: views 3, 4, with group 0's view 3 peak
    kept = np.array([[1, 1, 1, 1, 0],
                     [1, 1, 0, 0, 0],
                     [1, 1, 0, 0, 0],
                     [0, 0, 0, 1, 1]], bool)
    assert dominated_groups(chosen, kept).tolist() == [False, True, False, True]
    # Groups of three views sharing a peak (two people's joints that meet in one view) stay.
    assert not dominated_groups(chosen[:1].repeat(2, 0), kept[:1].repeat(2, 0)).any()


def test_a_chance_match_borrowing_a_peak_of_a_five_view_joint_is_dropped():
    rig = make_ring_rig(5)
    projections = rig.projection_matrices
    truth = np.array([[0.0, 0.0, 1.0], [0.8, 0.3, 1.2]])     # one joint of two people
    uv = project_linear(projections, truth)
    peak_uv = (uv + np.random.default_rng(0).normal(0.0, 1.0, uv.shape)).reshape(-1, 2)
    peak_cam = np.repeat(np.arange(5), 2)
    person = np.tile([0, 1], 5)
    points, generators = _pairwise(projections, peak_uv, peak_cam)
    own = person[generators[:, 0]] == person[generators[:, 1]]
    keep = np.r_[np.flatnonzero(own), np.flatnonzero(~own)[:1]]
    merged = [consolidate_joint(points[keep], generators[keep], peak_uv, peak_cam, projections,
                                np.ones(5, bool), 15.0, drop_dominated=drop)
              for drop in (False, True)]
    assert len(merged[0]) == 3                   # two people and the chance match
    assert len(merged[1]) == 2                   # the two people
    errors = np.linalg.norm(merged[1][:, None, :3] - truth[None], axis=-1).min(0)
    assert (errors < 0.02).all()
