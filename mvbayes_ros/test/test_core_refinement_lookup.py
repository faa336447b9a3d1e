# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Refinement's fast candidate lookup against a plain one, and the settled tracks' subset."""
from mvbayes_ros.core.body_prior import exclusion_log_prior, exclusion_penalty
from mvbayes_ros.core.build import build_tracker
from mvbayes_ros.core.observation import FrameObservation
from mvbayes_ros.core.refinement import pair_log_confidence, PairLookup
from mvbayes_ros.data.synthetic import make_ring_rig, SceneConfig, SyntheticScene
import numpy as np
import torch
import torch.nn.functional as F

FAST = {'num_samples': 60, 'refine_samples': 20, 'motion_model': 'zero_velocity',
        'pose_generator': 'gaussian', 'subtractor': 'analytic'}


def _setup(cameras=4, people=2):
    rig = make_ring_rig(cameras)
    scene = SyntheticScene(rig, SceneConfig(num_people=people, num_frames=1), seed=0)
    frame = scene.frame(0)
    tracker = build_tracker(rig, FAST)
    cfg = tracker.config
    obs = FrameObservation(frame.fields, tracker.torch_rig, tracker.device, cfg.paf_samples,
                           cfg.eps)
    generator = torch.Generator().manual_seed(1)
    pose = torch.as_tensor(frame.joints[0], dtype=torch.float32)
    samples = pose[None] + 0.05 * torch.randn((30,) + pose.shape, generator=generator)
    return tracker, obs, samples, tracker.refinement.offsets()


def _plain_pair_log_confidence(obs, samples, offsets, pairs):
    """Every candidate projected to each of its pair's cameras and looked up on its own."""
    s, j, _ = samples.shape
    m = offsets.shape[0]
    points = samples[:, None] + offsets[None]                        # (S, M, J, 3)
    uv, depth = obs.project(points)                                  # (C, S, M, J, ...)
    grid = obs.to_grid(uv).permute(0, 3, 1, 2, 4).reshape(obs.num_cameras * j, 1, s * m, 2)
    values = F.grid_sample(obs.log_conf().reshape(-1, 1, obs.height, obs.width), grid,
                           mode='bilinear', padding_mode='border', align_corners=True)
    values = values.reshape(obs.num_cameras, j, s, m).permute(0, 2, 1, 3)   # (C, S, J, M)
    values = torch.where((depth > 1e-6).permute(0, 1, 3, 2), values, torch.zeros(()))
    rows = torch.arange(s)
    second = values[pairs[:, 1], rows] * (pairs[:, 1] != pairs[:, 0])[:, None, None]
    return values[pairs[:, 0], rows] + second


def test_the_pair_lookup_matches_a_plain_lookup_of_every_candidate():
    tracker, obs, samples, offsets = _setup()
    pairs = obs.groups[torch.arange(len(samples)) % len(obs.groups)]
    # Two samples' joints behind camera 0 (at its centre, pushed back along its axis).
    camera = tracker.rig.cameras[0]
    behind = torch.as_tensor(camera.center - 0.5 * camera.R[2], dtype=torch.float32)
    samples[:2, :3] = behind
    fast = pair_log_confidence(obs, samples, offsets, pairs, tracker.config.eps)
    plain = _plain_pair_log_confidence(obs, samples, offsets, pairs)
    assert fast.shape == (len(samples), samples.shape[1], len(offsets))
    assert fast.max() > fast.min() + 1.0                              # the maps are seen
    torch.testing.assert_close(fast, plain, rtol=1e-4, atol=1e-4)


def test_a_single_camera_group_counts_its_camera_once():
    tracker, obs, samples, offsets = _setup()
    cameras = torch.arange(len(samples)) % obs.num_cameras
    pairs = torch.stack([cameras, cameras], 1)
    fast = PairLookup(obs, offsets, pairs)(samples)
    torch.testing.assert_close(fast, _plain_pair_log_confidence(obs, samples, offsets, pairs),
                               rtol=1e-4, atol=1e-4)


def test_the_exclusion_shortcut_keeps_every_penalty():
    tracker, obs, samples, offsets = _setup()
    for distance, expect in ((0.2, True), (3.0, False)):
        neighbour = samples.mean(0, keepdim=True) + torch.tensor([distance, 0.0, 0.0])
        full = exclusion_log_prior(samples, offsets, neighbour, 0.25)
        penalty = exclusion_penalty(samples, offsets, neighbour, 0.25)
        assert (penalty is not None) == expect == bool((full < 0).any())
        if penalty is not None:
            joints, values = penalty
            rebuilt = torch.zeros_like(full)
            rebuilt[:, joints] = values.transpose(0, 1)
            assert torch.equal(rebuilt, full)
    # Just inside the radius: the shortcut must not round it away.
    joint = samples[:1]
    still = torch.zeros((1,) + offsets.shape[1:])
    neighbour = joint + torch.tensor([0.0, 0.249, 0.0])
    penalty = exclusion_penalty(joint, still, neighbour, 0.25)
    assert penalty is not None and bool((penalty[1] < 0).all())


def test_a_settled_track_tries_the_subset_of_candidates_in_proportion():
    rig = make_ring_rig(4)
    tracker = build_tracker(rig, {**FAST, 'refine_samples': 50, 'refine_samples_settled': 20})
    rows = tracker.refinement.settled_rows().tolist()
    cfg = tracker.config
    wide = int(round(cfg.refine_wide_fraction * cfg.refine_samples))          # 10 of 50
    assert len(rows) == 21 and rows[0] == 0
    assert sum(r > cfg.refine_samples - wide for r in rows) == 4              # 4 of 20 wide
    assert build_tracker(rig, FAST).refinement.settled_rows() is None         # off: all


def test_settled_tracks_move_only_by_their_subset():
    tracker, obs, samples, _ = _setup()
    tracker.config.refine_samples_settled = 6
    offsets_state = tracker.rng.get_state()
    offsets = tracker.refinement.offsets()
    tracker.rng.set_state(offsets_state)
    n = tracker.config.num_samples
    samples = torch.cat([samples, samples])[:n]
    group = torch.arange(n) % len(obs.groups)
    refined = tracker.refinement.refine(obs, samples, group, None, np.array([True]))
    moves = (refined - samples).permute(1, 0, 2)                      # (J, S, 3)
    allowed = offsets[tracker.refinement.settled_rows()].permute(1, 0, 2)   # (J, R, 3)
    others = offsets[[r for r in range(len(offsets))
                      if r not in tracker.refinement.settled_rows().tolist()]]
    near = torch.cdist(moves, allowed).min(-1).values                 # (J, S)
    assert near.max() < 2e-4                                          # round-off only
    assert torch.cdist(moves, others.permute(1, 0, 2)).min() > 1e-3   # none of the others
