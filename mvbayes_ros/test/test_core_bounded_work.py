# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Bounded work per frame whatever the input (issue 19): caps, and hostile frames end to end."""
import time
import tracemalloc

from mvbayes_ros.core.build import build_tracker
from mvbayes_ros.core.caps import strongest_cells, strongest_rows
from mvbayes_ros.core.fields import decode_uint8, FrameFields
from mvbayes_ros.core.initialisation import find_peaks, PoseInitialiser
from mvbayes_ros.core.tracker import TrackerConfig
from mvbayes_ros.data.synthetic import make_ring_rig, NoiseConfig, SceneConfig, SyntheticScene
import numpy as np
import pytest
import torch

FAST = {'num_samples': 100, 'refine_samples': 20, 'motion_model': 'constant_velocity',
        'pose_generator': 'gaussian', 'subtractor': 'analytic'}
IMAGE = (1032, 776)


def _scene(num_people=3, frames=12, seed=0):
    rig = make_ring_rig(5, image_size=IMAGE)
    return rig, SyntheticScene(rig, SceneConfig(num_people=num_people, num_frames=frames,
                                                noise=NoiseConfig.realistic()), seed=seed)


def _saturated(frame: FrameFields, cameras) -> FrameFields:
    """Every confidence and PAF byte 255 on `cameras` (a stuck encoder)."""
    conf, paf = frame.conf.copy(), frame.paf.copy()
    conf[cameras] = decode_uint8(np.full(conf[cameras].shape, 255, np.uint8), False)
    paf[cameras] = decode_uint8(np.full(paf[cameras].shape, 255, np.uint8), True)
    return FrameFields(conf, paf, frame.stride, frame.present, frame.stamp)


# -- the caps -----------------------------------------------------------------------------------

def test_strongest_cells_keeps_the_top_k_of_every_map_in_nonzero_order():
    rng = np.random.default_rng(0)
    score = torch.as_tensor(rng.random((2, 3, 7, 9), dtype=np.float32))
    mask = score > 0.3
    cam, joint, row, col = strongest_cells(mask, score, 4)
    everything = torch.nonzero(mask)
    kept = torch.stack([cam, joint, row, col], 1)
    # Order: as torch.nonzero gives (a subsequence of it).
    flat = lambda rows: ((rows[:, 0] * 3 + rows[:, 1]) * 7 + rows[:, 2]) * 9 + rows[:, 3]  # noqa
    assert torch.all(flat(kept)[1:] > flat(kept)[:-1])
    for c in range(2):
        for j in range(3):
            mine = kept[(kept[:, 0] == c) & (kept[:, 1] == j)]
            theirs = everything[(everything[:, 0] == c) & (everything[:, 1] == j)]
            assert len(mine) == min(4, len(theirs))
            best = np.sort(score[c, j][mask[c, j]].numpy())[::-1][:4]
            np.testing.assert_array_equal(
                np.sort(score[c, j, mine[:, 2], mine[:, 3]].numpy())[::-1], best)
    assert torch.equal(torch.stack(strongest_cells(mask, score, 0), 1), everything)


def test_strongest_rows():
    weight = np.array([0.5, 3.0, 1.0, 2.0, 0.1])
    np.testing.assert_array_equal(strongest_rows(weight, 2), [1, 3])
    np.testing.assert_array_equal(strongest_rows(weight, 0), np.arange(5))
    np.testing.assert_array_equal(strongest_rows(weight, 9), np.arange(5))


def test_peaks_are_capped_per_camera_and_joint_by_score():
    conf = torch.ones((2, 14, 20, 30))                 # saturated: every cell a peak
    stride = torch.full((2,), 8.0)
    assert len(find_peaks(conf, stride, 0.3)) == 2 * 14 * 20 * 30
    peaks = find_peaks(conf, stride, 0.3, max_per_map=5)
    _, per_map = np.unique(peaks[:, 0] * 100 + peaks[:, 1], return_counts=True)
    assert len(per_map) == 28 and per_map.max() == 5
    # The strongest survive.
    conf = torch.zeros((1, 14, 20, 30))
    for k, value in enumerate((0.4, 0.9, 0.6, 0.8)):
        conf[0, 3, 2 + 4 * k, 5] = value
    peaks = find_peaks(conf, stride[:1], 0.3, max_per_map=2)
    np.testing.assert_allclose(sorted(peaks[:, 4]), [0.8, 0.9], rtol=1e-6)


def test_uncapped_and_capped_peaks_agree_where_the_cap_does_not_bind():
    _, scene = _scene(frames=1)
    frame = scene.frame(0).fields
    conf, stride = torch.as_tensor(frame.conf), torch.as_tensor(frame.stride)
    np.testing.assert_array_equal(find_peaks(conf, stride, 0.3),
                                  find_peaks(conf, stride, 0.3, max_per_map=32))


def test_triangulated_points_and_clusters_are_capped():
    rig, scene = _scene(frames=1)
    frame = scene.frame(0).fields
    peaks = find_peaks(torch.as_tensor(frame.conf), torch.as_tensor(frame.stride), 0.3)
    free = PoseInitialiser(rig, TrackerConfig(max_points_per_joint=0, max_clusters_per_joint=0))
    capped = PoseInitialiser(rig, TrackerConfig(max_points_per_joint=6, max_clusters_per_joint=2))
    for joint, (many, few) in enumerate(zip(free.triangulate(peaks, frame.present),
                                            capped.triangulate(peaks, frame.present))):
        assert len(few) == min(6, len(many))
        np.testing.assert_array_equal(np.sort(few[:, 3]), np.sort(many[:, 3])[::-1][:6][::-1])
        clusters = capped.cluster(many)
        assert len(clusters) <= 2
        if len(clusters):
            everything = free.cluster(many)
            assert clusters[:, 3].min() >= np.sort(everything[:, 3])[::-1][:2].min()


@pytest.mark.parametrize('name', ['max_peaks_per_map', 'max_points_per_joint',
                                  'max_clusters_per_joint', 'field_max_peaks_per_map'])
def test_negative_caps_are_refused(name):
    with pytest.raises(ValueError, match=name):
        TrackerConfig(**{name: -1})
    with pytest.raises(ValueError, match='max_tracks'):
        TrackerConfig(max_tracks=0)
    with pytest.raises(ValueError, match='field_max_active_fraction'):
        TrackerConfig(field_max_active_fraction=0.0)


def test_max_tracks_bounds_the_live_tracks():
    rig, scene = _scene(num_people=4, frames=3)
    tracker = build_tracker(rig, {**FAST, 'max_tracks': 2})
    for t in range(3):
        assert len(tracker.step(scene.frame(t).fields)) <= 2
    assert len(build_tracker(rig, FAST).step(scene.frame(0).fields)) == 4


# -- hostile frames end to end --------------------------------------------------------------------

def _timed_step(tracker, frame):
    tracemalloc.start()
    began = time.perf_counter()
    try:
        estimates = tracker.step(frame)
        elapsed = time.perf_counter() - began
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return estimates, elapsed, peak


def test_saturated_camera_among_good_ones_is_cheap_and_people_stay_tracked():
    rig, scene = _scene(num_people=3, frames=12)
    tracker = build_tracker(rig, FAST)
    clean_times = []
    for t in range(8):
        clean_times.append(_timed_step(tracker, scene.frame(t).fields)[1])
    for t in range(8, 12):
        frame = scene.frame(t)
        estimates, elapsed, peak = _timed_step(tracker, _saturated(frame.fields, [0]))
        assert tracker.rejected_cameras[0][0] == 'flat_fields'
        # Without the check the saturated camera costs ~10x a clean frame's time and ~100 MB
        # of numpy arrays (tracemalloc); with it the frame is cheaper than a clean one.
        assert elapsed < 2.0 * max(clean_times) + 0.2, (elapsed, clean_times)
        assert peak < 20e6, peak
        confirmed = [e for e in estimates if e.state == 'confirmed']
        assert len(confirmed) == 3
        for truth in frame.joints:
            error = min(np.linalg.norm(e.joints - truth, axis=1).mean() for e in confirmed)
            assert error < 0.05


def test_caps_alone_bound_a_frame_of_saturated_cameras():
    """Every camera saturated and the plausibility check off: the caps still bound the work.

    Uncapped, every cell is a peak and triangulation asks for a (cells x cells) matrix per
    camera pair (28 GiB for Shelf); capped, the numpy peak stays small.
    """
    rig, scene = _scene(num_people=2, frames=3)
    tracker = build_tracker(rig, {**FAST, 'field_checks': False, 'max_new_tracks': 1})
    tracker.step(scene.frame(0).fields)
    estimates, elapsed, peak = _timed_step(tracker, _saturated(scene.frame(1).fields,
                                                               list(range(5))))
    assert tracker.rejected_cameras == {}
    assert peak < 60e6, peak
    assert elapsed < 30.0
