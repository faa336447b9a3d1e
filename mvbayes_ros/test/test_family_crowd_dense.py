# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The dense crowd keeps about 12 people in view, and its bodies never pass through each other."""
from mvbayes_ros.data.families import crowd_dense
from mvbayes_ros.data.synthetic import load_motion_clips
import numpy as np


def _brute_segment_distance(p1, q1, p2, q2, steps=801):
    along = np.linspace(0.0, 1.0, steps)[:, None]
    a, b = p1 + along * (q1 - p1), p2 + along * (q2 - p2)
    return np.linalg.norm(a[:, None] - b[None], axis=-1).min()


def test_segment_distances_match_brute_force_also_for_points_and_parallel_axes():
    rng = np.random.default_rng(3)
    ends = rng.normal(size=(60, 4, 3))
    ends[:10, 1] = ends[:10, 0]                 # first segment a point
    ends[10:20, 3] = ends[10:20, 2]             # second segment a point
    ends[20:30, 3] = ends[20:30, 2] + 0.7 * (ends[20:30, 1] - ends[20:30, 0])  # parallel
    got = crowd_dense.segment_distances(ends[:, 0], ends[:, 1], ends[:, 2], ends[:, 3])
    want = [_brute_segment_distance(*e) for e in ends]
    np.testing.assert_allclose(got, want, atol=2e-3)


def _brute_clearance(pose_a, pose_b):
    from mvbayes_ros.data.synthetic import _hip_centre, BODY_CAPSULES
    ext_a = np.vstack([pose_a, _hip_centre(pose_a)])
    ext_b = np.vstack([pose_b, _hip_centre(pose_b)])
    return min(_brute_segment_distance(ext_a[i], ext_a[j], ext_b[k], ext_b[m], 101) - r - s
               for i, j, r in BODY_CAPSULES for k, m, s in BODY_CAPSULES)


def test_body_clearance_is_the_capsules_surface_distance_negative_where_bodies_overlap():
    standing = np.repeat(load_motion_clips()[0][:1].astype(float), 2, axis=0)
    clearances = []
    for shift in (0.1, 0.5, 0.6, 3.0):
        other = standing.copy()
        other[..., 0] += shift
        clearance = crowd_dense.body_clearance(standing, other)
        assert clearance.shape == (2,)
        clearances.append(clearance[0])
        if shift < 1.0:     # measured exactly, capsule to capsule
            np.testing.assert_allclose(clearance, _brute_clearance(standing[0], other[0]),
                                       atol=5e-3)
    assert clearances[0] < -0.1 and 0.0 < clearances[1] < clearances[2] < 0.2
    assert clearances[3] >= crowd_dense.EXACT_BELOW_M     # far apart: the box gap bounds it


def test_crowd_dense_scene_has_twelve_in_view_and_no_overlapping_bodies():
    seed = crowd_dense.CHECK_SEEDS[0]
    scene = crowd_dense.make_scene(seed, num_frames=60)
    assert len(scene.rig) == 4 and scene.config.num_people == crowd_dense.NUM_PEOPLE
    metrics = crowd_dense.extra_metrics(scene, scene.ground_truth(), None)
    assert metrics['people_in_view_mean'] >= 12.0
    assert metrics['min_body_clearance_m'] > 0.0
    assert (scene.presence[:, 0] > 0).sum() >= 3     # people still come and go
    assert (scene.presence[:, 1] < len(scene)).sum() >= 3
