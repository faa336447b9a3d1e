# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The edge of coverage: cameras a person has left drop out of its camera pairs.

The scene is the `edge_of_coverage` family's tuning seed 2 in frame 68, where the walker is
out of the images of cameras 0 and 1 and whole in cameras 2 and 3.
"""
from mvbayes_ros.core.build import build_tracker
from mvbayes_ros.core.coverage import covering_groups, shares
from mvbayes_ros.core.observation import FrameObservation
from mvbayes_ros.core.track import Track
from mvbayes_ros.core.tracker import TrackerConfig
from mvbayes_ros.data.families import edge_of_coverage
import numpy as np
import pytest
import torch

FAST = {'num_samples': 120, 'refine_samples': 20, 'motion_model': 'zero_velocity',
        'pose_generator': 'gaussian', 'subtractor': 'analytic', 'num_threads': 1,
        'trigger_threshold': 1e6}     # no births: only the planted track
DEFAULT = TrackerConfig()
HIPS = [0, 3]
SEED, FRAME = 2, 68


@pytest.fixture(scope='module')
def edge_frame():
    assert SEED in edge_of_coverage.TUNE_SEEDS
    scene = edge_of_coverage.make_scene(SEED, num_frames=FRAME + 1)
    frame = scene.frame(FRAME)
    assert frame.visible[:, edge_of_coverage.WALKER].sum(-1).tolist() == [0, 0, 14, 14]
    return scene, frame


def _samples_at(pose, n, std, seed=0):
    generator = torch.Generator().manual_seed(seed)
    pose = torch.as_tensor(pose, dtype=torch.float32)
    return pose[None] + std * torch.randn((n,) + pose.shape, generator=generator)


def test_only_the_pair_of_the_seeing_cameras_covers_the_walker(edge_frame):
    scene, frame = edge_frame
    tracker = build_tracker(scene.rig, FAST)
    obs = FrameObservation(frame.fields, tracker.torch_rig, tracker.device)
    samples = torch.cat([_samples_at(frame.joints[0], 10, 0.01),
                         _samples_at(frame.joints[1], 10, 0.01)])    # walker, the other
    usable = covering_groups(obs, samples, 2, 10, DEFAULT.coverage_margin_px,
                             DEFAULT.coverage_min_fraction)
    pairs = obs.groups.tolist()
    assert [pairs[g] for g in np.flatnonzero(usable[0].numpy())] == [[2, 3]]
    assert usable[1].all()                           # the other person: every camera sees it
    counts = shares(usable, 10)
    assert counts.sum(1).tolist() == [10, 10]
    assert counts[0, pairs.index([2, 3])] == 10
    assert counts[1].max() - counts[1].min() <= 1


def test_a_track_with_no_two_covering_cameras_keeps_every_pair(edge_frame):
    scene, frame = edge_frame
    tracker = build_tracker(scene.rig, FAST)
    obs = FrameObservation(frame.fields, tracker.torch_rig, tracker.device)
    far_out = _samples_at(frame.joints[0] + np.array([20.0, 20.0, 0.0]), 10, 0.01)
    usable = covering_groups(obs, far_out, 1, 10, DEFAULT.coverage_margin_px,
                             DEFAULT.coverage_min_fraction)
    assert usable.all()


def _hip_error_after_steps(scene, frame, coverage_pairs, steps=4):
    """Plant a track 15 cm along camera 3's line of sight from the walker; refine it."""
    truth = frame.joints[0]
    ray = truth[HIPS].mean(0) - scene.rig.cameras[3].center
    ray /= np.linalg.norm(ray)
    tracker = build_tracker(scene.rig, dict(FAST, coverage_pairs=coverage_pairs))
    tracker.tracks.append(Track.start(0, _samples_at(truth + 0.15 * ray, 120, 0.03), None,
                                      tracker.config))
    tracker._next_id = 1
    for _ in range(steps):
        tracker.step(frame.fields)
    assert len(tracker.tracks) == 1
    return np.linalg.norm(tracker.tracks[0].mean[HIPS].mean(0) - truth[HIPS].mean(0))


def test_two_views_that_see_the_walker_pin_it_down(edge_frame):
    """Camera 3 cannot see the offset, camera 2 can: every sample must be refined by both.

    With every pair sharing the samples, half of them are refined without camera 2 (pairs
    with camera 0 or 1, which see nothing of the walker) and the offset stays (measured 8 cm
    after 4 frames, 2.5 cm with the pairs of covering cameras only).
    """
    scene, frame = edge_frame
    with_default = _hip_error_after_steps(scene, frame, DEFAULT.coverage_pairs)
    every_pair = _hip_error_after_steps(scene, frame, False)
    assert with_default < 0.045, with_default
    assert every_pair > 0.06, every_pair
