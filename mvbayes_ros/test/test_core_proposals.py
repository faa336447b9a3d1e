# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Detection-driven joint proposals: who gets which triangulated point, and what changes."""
from mvbayes_ros.core.build import build_tracker
from mvbayes_ros.core.proposals import assign_points, insert_proposals, PARENT
from mvbayes_ros.core.skeleton import JOINT_INDEX, NUM_JOINTS
from mvbayes_ros.data.synthetic import make_ring_rig, SceneConfig, SyntheticScene
import numpy as np
import torch

ANKLE = JOINT_INDEX['left_ankle']
KNEE = JOINT_INDEX['left_knee']


def _empty_points():
    return [np.zeros((0, 4)) for _ in range(NUM_JOINTS)]


def _standing(x):
    """Return a crude upright skeleton at floor position x (only geometry matters here)."""
    pose = np.zeros((NUM_JOINTS, 3))
    pose[:, 0] = x
    heights = {'left_hip': 0.9, 'left_knee': 0.5, 'left_ankle': 0.1, 'right_hip': 0.9,
               'right_knee': 0.5, 'right_ankle': 0.1, 'left_shoulder': 1.4,
               'left_elbow': 1.15, 'left_wrist': 0.9, 'right_shoulder': 1.4,
               'right_elbow': 1.15, 'right_wrist': 0.9, 'neck': 1.5, 'nose': 1.65}
    for name, z in heights.items():
        pose[JOINT_INDEX[name], 2] = z
    return pose


def test_the_parent_table_is_a_tree_rooted_at_the_neck():
    assert PARENT[JOINT_INDEX['neck']] == -1
    assert PARENT[ANKLE] == KNEE and PARENT[KNEE] == JOINT_INDEX['left_hip']
    assert sum(p < 0 for p in PARENT) == 1


def test_a_point_goes_to_the_nearest_track_within_the_radius():
    centres = np.stack([_standing(0.0), _standing(1.0)])
    points = _empty_points()
    points[ANKLE] = np.array([[0.1, 0.0, 0.1, 1.0],     # near track 0's ankle
                              [0.6, 0.0, 0.1, 1.0],     # between: nearer track 1
                              [5.0, 0.0, 0.1, 1.0]])    # near nobody
    targets, found = assign_points(centres, points, radius=0.5)
    assert found[0, ANKLE] and found[1, ANKLE]
    assert np.allclose(targets[0, ANKLE], [0.1, 0.0, 0.1])
    assert np.allclose(targets[1, ANKLE], [0.6, 0.0, 0.1])
    assert found.sum() == 2                              # no other joint had points


def test_a_swung_off_leg_is_found_by_its_parent_reach():
    track = _standing(0.0)
    track[KNEE] = [0.0, 0.8, 0.9]       # the whole leg swung 0.8 m sideways, limbs intact
    track[ANKLE] = [0.0, 1.0, 0.6]
    points = _empty_points()
    points[KNEE] = np.array([[0.0, 0.0, 0.5, 1.0]])      # the detected knee, 0.4 m from hip
    targets, found = assign_points(track[None], points, radius=0.3)
    assert found[0, KNEE]
    assert np.allclose(targets[0, KNEE], [0.0, 0.0, 0.5])
    # The ankle's parent is the (wrong) knee: a point far from both is nobody's.
    points[ANKLE] = np.array([[0.0, 3.0, 0.1, 1.0]])
    _, found = assign_points(track[None], points, radius=0.3)
    assert not found[0, ANKLE]


def test_a_point_is_not_taken_from_the_track_it_belongs_to():
    near, far = _standing(0.0), _standing(0.3)
    points = _empty_points()
    points[ANKLE] = np.array([[0.02, 0.0, 0.1, 1.0]])
    _, found = assign_points(np.stack([far, near]), points, radius=0.5)
    assert list(found[:, ANKLE]) == [False, True]


def test_insert_changes_only_the_chosen_samples_and_found_joints():
    samples = torch.zeros((2, 6, NUM_JOINTS, 3))
    targets = torch.ones((2, NUM_JOINTS, 3))
    found = torch.zeros((2, NUM_JOINTS), dtype=torch.bool)
    found[1, ANKLE] = True
    chosen = torch.tensor([1, 4])
    noise = torch.zeros((2, NUM_JOINTS, 3))
    out = insert_proposals(samples, targets, found, chosen, noise)
    changed = (out != samples).any(-1)                   # (T, N, J)
    assert changed.sum() == 2
    assert changed[1, 1, ANKLE] and changed[1, 4, ANKLE]
    assert samples.abs().sum() == 0                      # the input is not modified


def test_the_tracker_refinds_a_lost_foot_with_proposals_only():
    rig = make_ring_rig(4)
    scene = SyntheticScene(rig, SceneConfig(num_people=1, num_frames=8), seed=5)
    fast = {'num_samples': 100, 'refine_samples': 20, 'motion_model': 'zero_velocity',
            'pose_generator': 'gaussian', 'subtractor': 'analytic'}
    errors = {}
    for fraction in (0.0, 0.2):
        tracker = build_tracker(rig, {**fast, 'proposal_fraction': fraction})
        tracker.step(scene.frame(0).fields)
        assert len(tracker.tracks) == 1
        # Swing the left leg 90 degrees about the hip in every sample: limbs keep their
        # lengths, the foot lands far beyond the local search.
        samples = tracker.tracks[0].samples
        hip = samples[:, JOINT_INDEX['left_hip']][:, None]
        leg = samples[:, [KNEE, ANKLE]] - hip
        swung = torch.stack([leg[..., 0], -leg[..., 2], leg[..., 1]], -1)   # 90 deg about x
        samples[:, [KNEE, ANKLE]] = hip + swung
        for t in range(1, len(scene)):
            estimate = tracker.step(scene.frame(t).fields)[0]
        truth = scene.frame(len(scene) - 1).joints[0][ANKLE]
        errors[fraction] = np.linalg.norm(estimate.joints[ANKLE] - truth)
    assert errors[0.2] < 0.05 < errors[0.0], errors


def test_the_proposal_settings_are_validated():
    import pytest
    from mvbayes_ros.core.tracker import TrackerConfig
    for bad in ({'proposal_fraction': 1.5}, {'proposal_fraction': -0.1},
                {'proposal_radius': -1.0}, {'proposal_min_pairs': 0},
                {'frames_kept_one_view': -1}, {'ray_proposal_radius': -0.1}):
        with pytest.raises(ValueError):
            TrackerConfig(**bad)
    TrackerConfig(proposal_fraction=0.0, frames_kept_one_view=0)     # off: the paper's filter


def test_a_peaks_line_of_sight_passes_through_the_point_it_sees():
    from mvbayes_ros.core.proposals import peak_rays
    rig = make_ring_rig(3)
    point = np.array([0.2, -0.3, 1.1])
    uv, _ = rig.project(point[None])                                 # (C, 1, 2)
    peaks = np.array([[c, ANKLE, uv[c, 0, 0], uv[c, 0, 1], 1.0] for c in range(3)])
    origins, directions = peak_rays(rig, peaks)
    offset = point - origins
    off_ray = offset - (offset * directions).sum(1, keepdims=True) * directions
    assert np.abs(np.linalg.norm(directions, axis=1) - 1.0).max() < 1e-9
    assert np.linalg.norm(off_ray, axis=1).max() < 1e-6


def test_a_ray_goes_to_the_nearest_track_and_its_point_lies_on_the_ray():
    from mvbayes_ros.core.proposals import assign_rays
    centres = np.stack([_standing(0.0), _standing(1.0)])
    # Rays along +y at ankle height: one 0.1 m from track 0's ankle, one 0.4 m from both.
    origins = np.array([[0.1, -3.0, 0.1], [0.5, -3.0, 0.1]])
    directions = np.array([[0.0, 1.0, 0.0], [0.0, 1.0, 0.0]])
    joints = np.array([ANKLE, ANKLE])
    targets, found = assign_rays(centres, joints, origins, directions, radius=0.3)
    assert found[0, ANKLE] and not found[1, ANKLE] and found.sum() == 1
    assert np.allclose(targets[0, ANKLE], [0.1, 0.0, 0.1])         # closest point on the ray
    _, found = assign_rays(centres, joints, origins, directions, radius=0.3,
                           allowed=np.zeros((2, 2), bool))
    assert not found.any()


def test_rays_keep_a_track_on_the_one_view_that_sees_a_walker():
    rig = make_ring_rig(4)
    scene = SyntheticScene(rig, SceneConfig(num_people=1, num_frames=30), seed=3)
    scene.hide(0, [1, 2, 3], range(8, 30))
    fast = {'num_samples': 100, 'refine_samples': 20, 'motion_model': 'zero_velocity',
            'pose_generator': 'gaussian', 'subtractor': 'analytic', 'track_velocity': 0.0}
    across = {}
    for radius in (0.0, 0.3):
        tracker = build_tracker(rig, {**fast, 'ray_proposal_radius': radius})
        errors = []
        for t in range(len(scene)):
            frame = scene.frame(t)
            if t == 8:
                # The spell starts with the body 0.25 m off camera 0's line of sight, beyond
                # the local search (as after a bad frame in a crowd).
                samples = tracker.tracks[0].samples
                sight = samples.mean((0, 1)).numpy() - rig.cameras[0].center
                side = np.cross(sight, [0.0, 0.0, 1.0])
                samples += torch.as_tensor(0.25 * side / np.linalg.norm(side),
                                           dtype=samples.dtype)
            estimates = tracker.step(frame.fields)
            if t >= 20 and not estimates:
                errors.append(np.inf)                # the track ended: the walker is lost
            elif t >= 20:
                truth = frame.joints[0]
                ray = truth - rig.cameras[0].center
                ray /= np.linalg.norm(ray, axis=1, keepdims=True)
                error = estimates[0].joints - truth
                error -= (error * ray).sum(1, keepdims=True) * ray
                errors.append(np.linalg.norm(error, axis=1).mean())
        across[radius] = np.mean(errors)
    assert across[0.3] < 0.05 and across[0.3] < 0.5 * across[0.0], across
