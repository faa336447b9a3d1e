# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The shared per-frame peak work gives exactly what the per-call code gave.

Pair matches of the frame's peaks (`core.pair_matches`) against a plain per-pair loop and
on subsets, the compiled clustering against scipy's public functions, the connectivity
test before assembly, and the lower median of the peak suppression.
"""
from mvbayes_ros.core.clustering import flat_clusters
from mvbayes_ros.core.initialisation import PoseInitialiser
from mvbayes_ros.core.limb_graph import could_hold_person, largest_connected_joints
from mvbayes_ros.core.pair_matches import match_peaks
from mvbayes_ros.core.skeleton import LIMBS, NUM_JOINTS
from mvbayes_ros.core.subtraction import nan_lower_median
from mvbayes_ros.core.tracker_config import TrackerConfig
from mvbayes_ros.core.triangulation import epipolar_distance, reprojection_error, triangulate_dlt
from mvbayes_ros.data.synthetic import make_ring_rig
import numpy as np
import pytest
import torch


def _frame_peaks(rig, people=3, strays=25, seed=0):
    """Peak rows [camera, joint, u, v, score] of people's joints in every view, plus strays."""
    rng = np.random.default_rng(seed)
    joints = rng.uniform([-1.5, -1.5, 0.1], [1.5, 1.5, 1.8], (people, NUM_JOINTS, 3))
    uv, _ = rig.project(joints.reshape(-1, 3))                    # (C, P*J, 2)
    rows = []
    for c in range(len(rig)):
        for k, (u, v) in enumerate(uv[c] + rng.normal(0, 1.5, uv[c].shape)):
            if rng.random() < 0.85:                               # missed detections
                rows.append([c, k % NUM_JOINTS, u, v, rng.uniform(0.3, 1.0)])
    for _ in range(strays):
        rows.append([rng.integers(len(rig)), rng.integers(NUM_JOINTS),
                     *rng.uniform(0, 800, 2), rng.uniform(0.3, 1.0)])
    peaks = np.array(rows, np.float32)
    return peaks[np.lexsort((peaks[:, 1], peaks[:, 0]))]         # camera, then joint order


def _per_pair_reference(peaks, present, rig, config):
    """Return the per-pair loop's per-joint (M, 4) points, in its order (the old code)."""
    cams = peaks[:, 0].astype(int)
    undistorted = peaks[:, 2:4].copy()
    per_joint = [[] for _ in range(NUM_JOINTS)]
    projections = rig.projection_matrices
    for a in range(len(rig)):
        for b in range(a + 1, len(rig)):
            ia, ib = np.flatnonzero(cams == a), np.flatnonzero(cams == b)
            if not (present[a] and present[b]) or len(ia) == 0 or len(ib) == 0:
                continue
            dist = epipolar_distance(rig.fundamental(a, b), undistorted[ia], undistorted[ib])
            same = peaks[ia, 1][:, None] == peaks[ib, 1][None, :]
            pa, pb = np.nonzero(same & (dist < config.epipolar_threshold_px))
            ia, ib = ia[pa], ib[pb]
            if len(ia) == 0:
                continue
            xyz, _ = triangulate_dlt(projections[a], projections[b], undistorted[ia],
                                     undistorted[ib])
            err = np.maximum(reprojection_error(projections[a], xyz, undistorted[ia]),
                             reprojection_error(projections[b], xyz, undistorted[ib]))
            ok = np.isfinite(xyz).all(1) & (err < config.reprojection_threshold_px)
            for k in np.flatnonzero(ok):
                per_joint[int(peaks[ia[k], 1])].append(
                    [*xyz[k], peaks[ia[k], 4] * peaks[ib[k], 4]])
    return [np.array(p).reshape(-1, 4) for p in per_joint]


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_the_shared_matches_are_the_per_pair_ones(seed):
    rig = make_ring_rig(5)
    config = TrackerConfig()
    peaks = _frame_peaks(rig, seed=seed)
    present = np.array([True, True, seed != 1, True, True])
    expected = _per_pair_reference(peaks, present, rig, config)
    _, got = match_peaks(peaks, present, rig, _fundamentals(rig), config).per_joint()
    assert sum(len(p) for p in expected) > 50
    for want, (points, _) in zip(expected, got):
        assert np.array_equal(want, points)


def test_a_subset_of_the_frame_matches_is_the_subset_triangulated():
    rig = make_ring_rig(5)
    config = TrackerConfig()
    peaks = _frame_peaks(rig, seed=3)
    present = np.ones(5, bool)
    matches = match_peaks(peaks, present, rig, _fundamentals(rig), config)
    keep = np.random.default_rng(0).random(len(peaks)) < 0.6
    undistorted, subset = matches.per_joint(keep, max_points=7)
    initialiser = PoseInitialiser(rig, TrackerConfig(max_points_per_joint=7))
    want_undistorted, want = initialiser.pair_points(peaks[keep], present)
    assert np.array_equal(undistorted, want_undistorted)
    assert sum(len(p) for p, _ in want) > 20
    for (points, generators), (want_points, want_generators) in zip(subset, want):
        assert np.array_equal(points, want_points)
        assert np.array_equal(generators, want_generators)      # rows of the kept peaks


def _fundamentals(rig):
    out = np.zeros((len(rig), len(rig), 3, 3))
    for a in range(len(rig)):
        for b in range(a + 1, len(rig)):
            out[a, b] = rig.fundamental(a, b)
    return out


@pytest.mark.parametrize('method', ['ward', 'single', 'average', 'complete', 'centroid'])
def test_compiled_clustering_gives_the_public_labels(method):
    rng = np.random.default_rng(4)
    for trial in range(20):
        centres = rng.uniform(-2, 2, (rng.integers(1, 6), 3))
        points = centres[rng.integers(len(centres), size=rng.integers(2, 40))]
        points = points + rng.normal(0, 0.05, points.shape)
        for threshold in (0.02, 0.1, 0.5):
            assert np.array_equal(flat_clusters(points, method, threshold),
                                  flat_clusters(points, method, threshold, compiled=False))


def test_the_limb_graph_test_counts_connected_joints_only():
    has = np.zeros(NUM_JOINTS, bool)
    chain = [LIMBS[0][0], LIMBS[0][1]]
    for a, b in LIMBS[1:]:                       # grow a connected chain of four joints
        if len(chain) < 4 and (a in chain) != (b in chain):
            chain.append(b if a in chain else a)
    has[chain] = True
    assert largest_connected_joints(has) == 4
    isolated = [j for j in range(NUM_JOINTS)
                if all(not (has[a] or has[b]) for a, b in LIMBS if j in (a, b))]
    per_joint = [(np.zeros((int(h), 4)),) for h in has]
    assert could_hold_person(per_joint, 4) and not could_hold_person(per_joint, 5)
    if isolated:                                 # a point elsewhere adds no connected joint
        has[isolated[0]] = True
        assert largest_connected_joints(has) == 4
    assert largest_connected_joints(np.ones(NUM_JOINTS, bool)) == NUM_JOINTS


def test_the_lower_median_is_torchs_nanmedian():
    rng = np.random.default_rng(5)
    for trial in range(40):
        values = torch.from_numpy(rng.normal(size=(3, 6 + trial % 5, 4, 2)).astype(np.float32))
        if trial % 2:
            values[torch.from_numpy(rng.random(values.shape) < 0.4)] = float('nan')
        if trial % 4 == 1:
            values[1, :, 2] = float('nan')       # all NaN: NaN
        want = values.nanmedian(dim=1).values
        got = nan_lower_median(values, 1)
        assert torch.equal(torch.nan_to_num(want, 99.0), torch.nan_to_num(got, 99.0))
