# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Limb proposals: a joint two views see comes back to where its own limb's PAF leads."""
from mvbayes_ros.core.build import build_tracker
from mvbayes_ros.core.fields import FrameFields
from mvbayes_ros.core.limb_proposals import propose_limbs, TREE_ORDER
from mvbayes_ros.core.observation import FrameObservation
from mvbayes_ros.core.proposals import PARENT
from mvbayes_ros.core.skeleton import JOINT_INDEX, LIMBS, NUM_JOINTS
from mvbayes_ros.core.track import Track
from mvbayes_ros.core.tracker import TrackerConfig
from mvbayes_ros.data.synthetic import make_ring_rig, SceneConfig, SyntheticScene
import numpy as np
import pytest
import torch

FAST = {'num_samples': 100, 'refine_samples': 20, 'motion_model': 'zero_velocity',
        'pose_generator': 'gaussian', 'subtractor': 'analytic'}
ON = 0.2    # limb_proposal_fraction measured on
SHOULDER = JOINT_INDEX['left_shoulder']
ELBOW = JOINT_INDEX['left_elbow']
WRIST = JOINT_INDEX['left_wrist']
ARM = [ELBOW, WRIST]


def _arm_seen_by_two_views(seed=3, frames=8):
    """One person on a four-camera ring whose left arm only cameras 0 and 1 detect."""
    rig = make_ring_rig(4)
    scene = SyntheticScene(rig, SceneConfig(num_people=1, num_frames=frames), seed=seed)
    scene.hide(0, [2, 3], range(frames), ARM)
    return rig, scene


def _swing_arm(samples, axis=2):
    """Turn the left arm 90 degrees about the shoulder: lengths kept, the hand far off."""
    shoulder = samples[:, SHOULDER][:, None]
    arm = samples[:, ARM] - shoulder
    if axis == 2:
        turned = torch.stack([-arm[..., 1], arm[..., 0], arm[..., 2]], -1)
    else:
        turned = torch.stack([arm[..., 0], -arm[..., 2], arm[..., 1]], -1)
    samples[:, ARM] = shoulder + turned
    return samples


def test_the_tree_order_puts_every_parent_before_its_children():
    assert sorted(TREE_ORDER) == [j for j in range(NUM_JOINTS) if PARENT[j] >= 0]
    seen = {JOINT_INDEX['neck']}
    for child in TREE_ORDER:
        assert PARENT[child] in seen
        seen.add(child)


def test_a_swung_arm_two_views_see_moves_back_in_the_chosen_samples():
    rig, scene = _arm_seen_by_two_views()
    frame = scene.frame(0)
    tracker = build_tracker(rig, {**FAST, 'limb_proposal_fraction': ON})
    cfg = tracker.config
    obs = FrameObservation(frame.fields, tracker.torch_rig, tracker.device, cfg.paf_samples,
                           cfg.eps)
    truth = torch.as_tensor(frame.joints[0], dtype=torch.float32)
    samples = _swing_arm(truth[None].repeat(100, 1, 1).clone())
    track = Track.start(0, samples.clone(), None, cfg)
    out = propose_limbs(obs, samples, [track], cfg, tracker.initialiser, tracker.rng)
    changed = (out - samples).norm(dim=-1) > 1e-6                   # (N, J)
    rows = changed.any(1)
    assert int(rows.sum()) == round(ON * 100)
    # Only the arm moved, and the whole arm: elbow and wrist came back together.
    assert not changed[:, [j for j in range(NUM_JOINTS) if j not in ARM]].any()
    error = (out[rows][:, ARM] - truth[ARM]).norm(dim=-1)
    assert float(error.mean()) < 0.08, error.mean(0)
    assert float((samples[:, ARM] - truth[ARM]).norm(dim=-1).min()) > 0.2   # it was far off


def test_a_point_its_limb_barely_supports_is_not_taken():
    # The forearm's PAF is faint in the two views that see the arm (a quarter of its
    # strength): the wrist's two-view point is not linked to the elbow, so the wrist does not
    # jump to it; it only follows the elbow, which its upper arm's PAF brings back.
    rig, scene = _arm_seen_by_two_views()
    frame = scene.frame(0)
    paf = frame.fields.paf.copy()
    paf[:, LIMBS.index((ELBOW, WRIST))] *= 0.25
    fields = FrameFields(frame.fields.conf, paf, frame.fields.stride, frame.fields.present)
    tracker = build_tracker(rig, {**FAST, 'limb_proposal_fraction': ON})
    cfg = tracker.config
    obs = FrameObservation(fields, tracker.torch_rig, tracker.device, cfg.paf_samples, cfg.eps)
    truth = torch.as_tensor(frame.joints[0], dtype=torch.float32)
    samples = _swing_arm(truth[None].repeat(100, 1, 1).clone())
    out = propose_limbs(obs, samples, [Track.start(0, samples.clone(), None, cfg)], cfg,
                        tracker.initialiser, tracker.rng)
    rows = (out - samples).norm(dim=-1).amax(1) > 1e-6
    assert rows.any()
    elbow_error = (out[rows][:, ELBOW] - truth[ELBOW]).norm(dim=-1).mean()
    forearm = out[rows][:, WRIST] - out[rows][:, ELBOW]
    swung_forearm = samples[rows][:, WRIST] - samples[rows][:, ELBOW]
    assert float(elbow_error) < 0.08
    assert float((forearm - swung_forearm).norm(dim=-1).mean()) < 0.08   # moved as a chain


def test_a_well_supported_neighbour_keeps_its_joints():
    # Two people; the first track's arm swung off, the second tracked right: the second is
    # left alone, and the first takes no point of the second's arm.
    rig = make_ring_rig(4)
    scene = SyntheticScene(rig, SceneConfig(num_people=2, num_frames=1), seed=1)
    frame = scene.frame(0)
    tracker = build_tracker(rig, {**FAST, 'limb_proposal_fraction': ON})
    cfg = tracker.config
    obs = FrameObservation(frame.fields, tracker.torch_rig, tracker.device, cfg.paf_samples,
                           cfg.eps)
    first, second = (torch.as_tensor(j, dtype=torch.float32) for j in frame.joints)
    right = second[None].repeat(100, 1, 1)
    swung = _swing_arm(first[None].repeat(100, 1, 1).clone())
    tracks = [Track.start(0, swung.clone(), None, cfg), Track.start(1, right.clone(), None, cfg)]
    out = propose_limbs(obs, torch.cat([swung, right]), tracks, cfg, tracker.initialiser,
                        tracker.rng)
    assert torch.equal(out[100:], right)
    moved = (out[:100] - swung).norm(dim=-1).amax(1) > 1e-6
    assert moved.any()
    assert float((out[:100][moved][:, ARM] - second[ARM]).norm(dim=-1).min()) > 0.2


def test_the_tracker_brings_back_an_arm_two_views_see():
    rig, scene = _arm_seen_by_two_views()
    errors = {}
    for fraction in (0.0, ON):
        tracker = build_tracker(rig, {**FAST, 'limb_proposal_fraction': fraction})
        tracker.step(scene.frame(0).fields)
        assert len(tracker.tracks) == 1
        _swing_arm(tracker.tracks[0].samples)
        for t in range(1, len(scene)):
            estimate = tracker.step(scene.frame(t).fields)[0]
        truth = scene.frame(len(scene) - 1).joints[0]
        errors[fraction] = float(np.linalg.norm(estimate.joints[ARM] - truth[ARM], axis=-1).max())
    assert errors[ON] < 0.08 < errors[0.0], errors


def test_the_limb_proposal_settings_are_validated():
    for bad in ({'limb_proposal_fraction': 1.5}, {'limb_proposal_fraction': -0.1},
                {'limb_proposal_paf': 1.2}, {'limb_proposal_margin': -0.1}):
        with pytest.raises(ValueError):
            TrackerConfig(**bad)
    TrackerConfig(limb_proposal_fraction=0.0)
