# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The tighter move prior along the line of sight of joints one view sees (line_of_sight)."""
from mvbayes_ros.core.build import build_tracker
from mvbayes_ros.core.fields import FrameFields
from mvbayes_ros.core.line_of_sight import camera_centres, depth_log_prior, one_view_axes
from mvbayes_ros.core.observation import FrameObservation
from mvbayes_ros.data.synthetic import make_ring_rig, SceneConfig, SyntheticScene
import numpy as np
import torch

FAST = {'num_samples': 100, 'refine_samples': 20, 'motion_model': 'zero_velocity',
        'pose_generator': 'gaussian', 'subtractor': 'analytic'}


def _frame():
    rig = make_ring_rig(4)
    scene = SyntheticScene(rig, SceneConfig(num_people=1, num_frames=1), seed=0)
    return rig, scene.frame(0)


def _only(fields, camera):
    present = np.zeros_like(fields.present)
    present[camera] = True
    return FrameFields(fields.conf, fields.paf, fields.stride, present)


def _observation(tracker, fields):
    cfg = tracker.config
    return FrameObservation(fields, tracker.torch_rig, tracker.device, cfg.paf_samples, cfg.eps)


def _samples_at(pose, n=100, std=0.005, seed=0):
    generator = torch.Generator().manual_seed(seed)
    pose = torch.as_tensor(pose, dtype=torch.float32)
    return pose[None] + std * torch.randn((n,) + pose.shape, generator=generator)


def test_camera_centres_are_the_rigs():
    rig, frame = _frame()
    tracker = build_tracker(rig, FAST)
    obs = _observation(tracker, frame.fields)
    expected = np.stack([camera.center for camera in rig.cameras])
    assert np.allclose(camera_centres(obs).numpy(), expected, atol=1e-4)


def test_axes_are_the_one_seeing_views_lines_of_sight_and_zero_for_two_views():
    rig, frame = _frame()
    tracker = build_tracker(rig, FAST)
    truth = torch.as_tensor(frame.joints[0], dtype=torch.float32)
    samples = _samples_at(truth, std=0.0)
    one = one_view_axes(_observation(tracker, _only(frame.fields, 2)), samples, 1, 100, 0.3)[0]
    seen = one.norm(dim=-1) > 0
    assert int(seen.sum()) >= 10                       # camera 2 sees most of the body
    sight = truth - torch.as_tensor(rig.cameras[2].center, dtype=torch.float32)
    sight = sight / sight.norm(dim=-1, keepdim=True)
    assert torch.allclose(one[seen], sight[seen], atol=1e-4)
    every = one_view_axes(_observation(tracker, frame.fields), samples, 1, 100, 0.3)[0]
    # With four views, the joints two or more views see get no axis.
    assert int((every.norm(dim=-1) > 0).sum()) < int(seen.sum())


def test_depth_log_prior_charges_moves_along_the_axis_only():
    offsets = torch.zeros((3, 14, 3))
    offsets[1, :, 0] = 0.1                             # along the axis
    offsets[2, :, 1] = 0.1                             # across it
    axes = torch.zeros((14, 3))
    axes[:, 0] = 1.0
    prior = depth_log_prior(offsets, axes, 0.05, 0.2)  # (J, M)
    assert torch.allclose(prior[:, 0], torch.zeros(14))
    assert torch.allclose(prior[:, 2], torch.zeros(14))
    # Together with the move prior's -0.5 (0.1 / 0.2)^2, the along-axis move costs
    # -0.5 (0.1 / 0.05)^2.
    assert torch.allclose(prior[:, 1] - 0.5 * (0.1 / 0.2) ** 2, torch.full((14,), -2.0))
    assert torch.allclose(depth_log_prior(offsets, torch.zeros((14, 3)), 0.05, 0.2),
                          torch.zeros((14, 3)))


def test_the_depth_prior_holds_one_view_joints_in_depth_not_sideways():
    rig, frame = _frame()
    fields = _only(frame.fields, 0)
    truth = torch.as_tensor(frame.joints[0], dtype=torch.float32)
    eye = torch.as_tensor(rig.cameras[0].center, dtype=torch.float32)
    ray = (truth - eye) / (truth - eye).norm(dim=-1, keepdim=True)
    drift, sideways = {}, {}
    for std in (0.0, 0.03):
        tracker = build_tracker(rig, {**FAST, 'refine_depth_prior_std': std})
        obs = _observation(tracker, fields)
        refined = _samples_at(truth)
        groups = torch.zeros(100, dtype=torch.long)
        for _ in range(10):
            axes = one_view_axes(obs, refined, 1, 100, tracker.config.seen_confidence) \
                if std > 0 else None
            refined = tracker.refinement.refine(obs, refined, groups, depth_axes=axes)
        error = refined - truth
        depth = (error * ray).sum(-1)
        drift[std] = float(depth.abs().mean())
        sideways[std] = float((error - depth[..., None] * ray).norm(dim=-1).mean())
    assert drift[0.03] < 0.7 * drift[0.0], drift
    assert sideways[0.03] < 1.5 * sideways[0.0], sideways
