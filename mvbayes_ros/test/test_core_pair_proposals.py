# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Single-pair proposals: a point one camera pair triangulated, checked by own limb length."""
from mvbayes_ros.core.pair_proposals import assign_pair_points
from mvbayes_ros.core.proposals import _nearest_owned, PARENT, PARENT_LIMB
from mvbayes_ros.core.skeleton import JOINT_INDEX, LIMBS, NUM_JOINTS
import numpy as np

WRIST = JOINT_INDEX['left_wrist']
ELBOW = JOINT_INDEX['left_elbow']
FOREARM = LIMBS.index((ELBOW, WRIST))


def _track():
    """A track's joints: the elbow at the origin, the wrist 0.25 m below it."""
    pose = np.zeros((NUM_JOINTS, 3))
    pose[:, 2] = 1.0
    pose[ELBOW] = [0.0, 0.0, 1.0]
    pose[WRIST] = [0.0, 0.0, 0.75]
    return pose


def _assign(points, lengths, tolerance=0.03, radius=0.5):
    per_joint = [np.zeros((0, 4)) for _ in range(NUM_JOINTS)]
    per_joint[WRIST] = np.asarray(points, float)
    return assign_pair_points(_track()[None], per_joint, lengths, radius, tolerance,
                              PARENT, PARENT_LIMB, _nearest_owned)


def _lengths(forearm):
    lengths = np.full((1, len(LIMBS)), np.nan)
    lengths[0, FOREARM] = forearm
    return lengths


def test_a_point_at_the_own_forearm_length_proposes_the_wrist():
    # The true wrist swung forward: 0.26 m from the elbow, 0.2 m from the track's wrist.
    targets, found = _assign([[0.2, 0.0, 0.84, 1.0]], _lengths(0.26))
    assert found[0, WRIST] and found.sum() == 1
    assert np.allclose(targets[0, WRIST], [0.2, 0.0, 0.84])


def test_a_chance_match_off_the_forearm_length_is_refused():
    # Within the radius, but 0.40 m from the elbow where the track's forearm is 0.26 m.
    _, found = _assign([[0.3, 0.0, 0.74, 1.0]], _lengths(0.26))
    assert not found.any()


def test_no_point_is_taken_before_the_limb_length_is_known():
    _, found = _assign([[0.2, 0.0, 0.84, 1.0]], _lengths(np.nan))
    assert not found.any()


def test_the_point_must_be_near_the_joint_too():
    # At the right length from the elbow, but on the other side, 0.6 m from the wrist.
    _, found = _assign([[0.0, 0.0, 1.26, 1.0]], _lengths(0.26), radius=0.5)
    assert not found.any()
