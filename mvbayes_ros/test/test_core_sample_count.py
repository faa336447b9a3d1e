# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Fewer samples for settled tracks (core/sample_count.py): layout, resampling, estimate."""
from mvbayes_ros.core.build import build_tracker
from mvbayes_ros.core.observation import FrameObservation
from mvbayes_ros.core.resampling import resample_per_pair
from mvbayes_ros.core.sample_count import active_rows, drawn_counts, retile, tiling
from mvbayes_ros.core.scoring import estimate_tracks
from mvbayes_ros.core.track import Track
from mvbayes_ros.core.tracker_config import TrackerConfig
from mvbayes_ros.data.synthetic import make_ring_rig, SceneConfig, SyntheticScene
import numpy as np
import pytest
import torch

FAST = {'num_samples': 60, 'refine_samples': 20, 'motion_model': 'zero_velocity',
        'pose_generator': 'gaussian', 'subtractor': 'analytic'}


def _observation(people=1):
    rig = make_ring_rig(4)
    scene = SyntheticScene(rig, SceneConfig(num_people=people, num_frames=1), seed=0)
    frame = scene.frame(0)
    tracker = build_tracker(rig, FAST)
    obs = FrameObservation(frame.fields, tracker.torch_rig, tracker.device,
                           tracker.config.paf_samples, tracker.config.eps)
    return tracker, obs, torch.as_tensor(frame.joints, dtype=torch.float32)


def _repeats_active(rows: torch.Tensor, count: int) -> bool:
    """Whether row i of a track's (N, ...) rows equals row i mod count."""
    return bool(torch.equal(rows, rows[torch.arange(len(rows)) % count]))


def test_the_layout_repeats_each_tracks_active_rows():
    counts = np.array([3, 5, 2])
    assert active_rows(counts, 5, 'cpu').tolist() == [0, 1, 2, 5, 6, 7, 8, 9, 10, 11]
    assert tiling(counts, 5, 'cpu').tolist() == [0, 1, 2, 0, 1, 3, 4, 5, 6, 7, 8, 9, 8, 9, 8]
    samples = torch.randn(15, 14, 3)
    tiled = retile(samples, counts, 5).reshape(3, 5, 14, 3)
    for k, count in enumerate(counts):
        assert _repeats_active(tiled[k], count)
        assert torch.equal(tiled[k, :count], samples[5 * k:5 * k + count])
    assert retile(samples, None, 5) is samples


def test_settled_tracks_draw_fewer_and_off_draws_all():
    config = TrackerConfig(num_samples=60, num_samples_settled=20)
    seen, partly = (Track.start(k, None, None, config) for k in range(2))
    seen.seen_twice = np.ones(14, bool)
    partly.seen_twice = np.ones(14, bool)
    partly.seen_twice[3] = False
    fresh = Track.start(2, None, None, config)        # no frame yet: not settled
    assert drawn_counts([seen, partly, fresh], config).tolist() == [20, 60, 60]
    assert drawn_counts([seen], TrackerConfig(num_samples=60)) is None
    # With a speed limit, only a slow settled track draws fewer (no velocity yet: not slow).
    slow_only = TrackerConfig(num_samples=60, num_samples_settled=20, settled_max_step=0.01)
    assert drawn_counts([seen], slow_only).tolist() == [60]
    seen.velocity = np.array([0.005, 0.0, 0.0], np.float32)
    assert drawn_counts([seen], slow_only).tolist() == [20]
    seen.velocity = np.array([0.02, 0.0, 0.0], np.float32)
    assert drawn_counts([seen], slow_only).tolist() == [60]
    with pytest.raises(ValueError):
        TrackerConfig(num_samples=60, num_samples_settled=61)


def test_resampling_scores_only_the_active_rows_and_repeats_what_it_draws():
    tracker, obs, truth = _observation()
    n = tracker.config.num_samples
    generator = torch.Generator().manual_seed(3)
    # Track 0's 10 active samples are far off; its repeats sit on the person (they would
    # win every draw if they were scored). Track 1 holds all 60, near the person.
    far = truth[0] + torch.tensor([0.0, 0.0, 0.4]) + \
        0.02 * torch.randn((10, 14, 3), generator=generator)
    samples = torch.cat([far, truth[0].expand(n - 10, -1, -1),
                         truth[0] + 0.02 * torch.randn((n, 14, 3), generator=generator)])
    out, _, groups = resample_per_pair(obs, samples, None, 2, n, generator,
                                       held=np.array([10, n]), drawn=np.array([7, n]))
    first, second = out[:n], out[n:]
    on_person = (first - truth[0]).norm(dim=-1).mean(-1) < 0.1
    assert not bool(on_person.any())                  # only the active rows were drawn
    assert _repeats_active(first, 7) and _repeats_active(groups[:n], 7)
    assert not _repeats_active(second, 7)             # all 60 drawn for track 1
    assert len(out) == 2 * n and len(groups) == 2 * n


def test_the_estimate_weighs_the_active_rows_only():
    tracker, obs, truth = _observation()
    config = tracker.config
    generator = torch.Generator().manual_seed(4)
    active = truth[0] + 0.03 * torch.randn((12, 14, 3), generator=generator)
    stale = truth[0] + torch.tensor([0.5, 0.0, 0.0])       # rows that must not count
    held = Track.start(0, torch.cat([active, stale.expand(48, -1, -1)]), None, config)
    held.active_samples = 12
    alone = Track.start(1, active, None, TrackerConfig(num_samples=12))
    focal = tracker.torch_rig.K[:, 0, 0]
    got = estimate_tracks(obs, [held], config, focal)[0]
    want = estimate_tracks(obs, [alone], TrackerConfig(num_samples=12), focal)[0]
    np.testing.assert_allclose(got.mean, want.mean, atol=1e-5)
    np.testing.assert_allclose(got.spread, want.spread, atol=1e-5)


def test_a_tracker_with_settled_tracks_keeps_the_layout_and_follows_the_people():
    rig = make_ring_rig(4)
    scene = SyntheticScene(rig, SceneConfig(num_people=2, num_frames=12), seed=1)
    tracker = build_tracker(rig, {**FAST, 'num_samples_settled': 20})
    fewer = 0
    for index in range(len(scene)):
        frame = scene.frame(index)
        estimates = tracker.step(frame.fields)
        for track in tracker.tracks:
            count = track.active_samples or tracker.config.num_samples
            fewer += count < tracker.config.num_samples
            assert _repeats_active(track.samples, count)
            assert track.state is None or _repeats_active(track.state, count)
    assert fewer > 0                                  # settled tracks drew 20
    error = [min(np.linalg.norm(e.joints - person, axis=-1).mean() for e in estimates)
             for person in frame.joints]
    assert max(error) < 0.05
