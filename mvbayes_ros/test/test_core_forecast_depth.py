# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The forecast's step along the one view's line of sight is damped (core.forecast_depth)."""
import dataclasses

from mvbayes_ros.core.build import build_tracker
from mvbayes_ros.core.forecast_depth import damp_forecast_depth
from mvbayes_ros.core.skeleton import NUM_JOINTS
from mvbayes_ros.core.track import TORSO, Track
from mvbayes_ros.core.tracker import TrackerConfig
from mvbayes_ros.data.synthetic import make_ring_rig, SceneConfig, SyntheticScene
import numpy as np
import torch

FAST = {'num_samples': 100, 'refine_samples': 20, 'motion_model': 'zero_velocity',
        'pose_generator': 'gaussian', 'subtractor': 'analytic'}


def _track(samples, seen_twice, best_view=0):
    track = Track.start(0, samples, None, TrackerConfig())
    track.seen_twice, track.best_view = seen_twice, best_view
    return track


def _split(step, sight):
    """(along, across) parts of steps (N, J, 3) for unit sight lines (N, J, 3)."""
    along = (step * sight).sum(-1)
    return along, (step - along[..., None] * sight).norm(dim=-1)


def test_a_coasting_track_keeps_its_sideways_step_and_loses_its_depth_step():
    rig = make_ring_rig(4)
    eye = torch.as_tensor(rig.cameras[1].center, dtype=torch.float32)
    n = 10
    before = torch.randn(n, NUM_JOINTS, 3) * 0.3 + torch.tensor([0.0, 0.0, 1.0])
    step = torch.randn(n, NUM_JOINTS, 3) * 0.05
    after = before + step
    sight = (before - eye) / (before - eye).norm(dim=-1, keepdim=True)
    along, across = _split(step, sight)
    coasting = np.zeros(NUM_JOINTS, bool)                     # no view pair sees anything
    seen = np.ones(NUM_JOINTS, bool)
    base = TrackerConfig(num_samples=n)
    for scale in (0.0, 0.5):
        config = dataclasses.replace(base, one_view_forecast_depth=scale)
        tracks = [_track(before, coasting, best_view=1), _track(before, seen, best_view=1)]
        out = damp_forecast_depth(torch.cat([before, before]), torch.cat([after, after]),
                                  tracks, config, rig)
        new_along, new_across = _split(out[:n] - before, sight)
        assert torch.allclose(new_along, scale * along, atol=1e-5)
        assert torch.allclose(new_across, across, atol=1e-5)
        assert torch.equal(out[n:], after)                    # two views see it: untouched
    off = damp_forecast_depth(before, after, [_track(before, coasting, 1)], base, rig)
    assert torch.equal(off, after)                            # default 1.0: off


def test_joints_scope_damps_only_the_joints_no_two_views_saw():
    rig = make_ring_rig(4)
    n = 5
    before = torch.randn(n, NUM_JOINTS, 3) * 0.3 + torch.tensor([0.0, 0.0, 1.0])
    after = before + torch.randn(n, NUM_JOINTS, 3) * 0.05
    seen = np.ones(NUM_JOINTS, bool)
    seen[[3, 7]] = False                                      # torso seen: not coasting
    config = TrackerConfig(num_samples=n, one_view_forecast_depth=0.0,
                           one_view_forecast_scope='joints')
    out = damp_forecast_depth(before, after, [_track(before, seen)], config, rig)
    changed = (out - after).norm(dim=-1).amax(0) > 1e-6
    assert changed.tolist() == (~seen).tolist()
    track_scope = dataclasses.replace(config, one_view_forecast_scope='track')
    assert torch.equal(damp_forecast_depth(before, after, [_track(before, seen)],
                                           track_scope, rig), after)


def test_the_tracker_forecast_of_a_coasting_track_holds_its_depth():
    rig = make_ring_rig(4)
    scene = SyntheticScene(rig, SceneConfig(num_people=1, num_frames=10), seed=0)
    moved = {}
    for scale in (1.0, 0.0):
        tracker = build_tracker(rig, {**FAST, 'one_view_forecast_depth': scale})
        for t in range(10):                                   # walks: body velocity forecast
            tracker.step(scene.frame(t).fields)
        track = tracker.tracks[0]
        track.seen_twice = np.zeros(NUM_JOINTS, bool)         # only one view sees it now
        before = track.samples.mean(0)
        samples, _ = tracker._predict()
        step = (samples.mean(0) - before)[TORSO].mean(0)
        eye = torch.as_tensor(rig.cameras[track.best_view].center, dtype=torch.float32)
        sight = before[TORSO].mean(0) - eye
        moved[scale] = float(step @ (sight / sight.norm())), float(step.norm())
    assert abs(moved[1.0][0]) > 0.002                         # the forecast walks in depth
    assert abs(moved[0.0][0]) < 1e-4


def test_no_floor_scope_leaves_a_track_with_a_floor_height_to_floor_depth():
    rig = make_ring_rig(4)
    n = 5
    before = torch.randn(n, NUM_JOINTS, 3) * 0.3 + torch.tensor([0.0, 0.0, 1.0])
    after = before + torch.randn(n, NUM_JOINTS, 3) * 0.05
    config = TrackerConfig(num_samples=n, one_view_forecast_depth=0.0,
                           one_view_forecast_scope='no_floor')
    young, floored = (_track(before, np.zeros(NUM_JOINTS, bool)) for _ in range(2))
    floored.floor_frames = config.floor_frames
    out = damp_forecast_depth(torch.cat([before, before]), torch.cat([after, after]),
                              [young, floored], config, rig)
    assert (out[:n] - after).norm(dim=-1).amin() > 1e-6       # no floor history: damped
    assert torch.equal(out[n:], after)                        # floor depth holds this one
