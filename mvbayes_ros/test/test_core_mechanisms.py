# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""One focused test per mechanism of the filter, on a small scene built for it.

Each test fails when its mechanism is switched off (its TrackerConfig setting) or broken;
`scripts/mutation_check.py` does both, one mechanism at a time, and prints which tests fail.
Tests that compare a setting on and off read the default from TrackerConfig, so that a
mechanism forced off by the mutation check makes both runs alike.
"""
from mvbayes_ros.core import births
from mvbayes_ros.core.build import build_tracker
from mvbayes_ros.core.fields import FrameFields
from mvbayes_ros.core.observation import FrameObservation
from mvbayes_ros.core.refinement import limb_bounds
from mvbayes_ros.core.resampling import resample_per_pair
from mvbayes_ros.core.skeleton import JOINT_INDEX, LIMB_LENGTH_RANGE, LIMBS
from mvbayes_ros.core.track import TORSO, Track
from mvbayes_ros.core.tracker import TrackerConfig
from mvbayes_ros.data.synthetic import make_ring_rig, SceneConfig, SyntheticScene
import numpy as np
import torch

FAST = {'num_samples': 100, 'refine_samples': 20, 'motion_model': 'zero_velocity',
        'pose_generator': 'gaussian', 'subtractor': 'analytic'}
DEFAULT = TrackerConfig()
WRIST = JOINT_INDEX['left_wrist']
ELBOW = JOINT_INDEX['left_elbow']
ANKLE = JOINT_INDEX['left_ankle']
FOREARM = LIMBS.index((ELBOW, WRIST)) if (ELBOW, WRIST) in LIMBS else LIMBS.index((WRIST, ELBOW))


def _scene(num_people=1, frames=1, seed=0, cameras=4, **kwargs):
    rig = make_ring_rig(cameras)
    return rig, SyntheticScene(rig, SceneConfig(num_people=num_people, num_frames=frames,
                                                **kwargs), seed=seed)


def _observation(tracker, fields):
    cfg = tracker.config
    return FrameObservation(fields, tracker.torch_rig, tracker.device, cfg.paf_samples, cfg.eps)


def _samples_at(pose, n=100, std=0.005, seed=0):
    """Return n samples (n, J, 3) around a pose, with a few millimetres of noise."""
    generator = torch.Generator().manual_seed(seed)
    pose = torch.as_tensor(pose, dtype=torch.float32)
    return pose[None] + std * torch.randn((n,) + pose.shape, generator=generator)


def _groups(obs, n):
    return torch.arange(len(obs.groups)).repeat_interleave(n // len(obs.groups) + 1)[:n]


def _track(track_id, samples, **memory):
    track = Track.start(track_id, samples, None, TrackerConfig())
    for name, value in memory.items():
        setattr(track, name, value)
    return track


# ---------------------------------------------------------------- observation
def test_the_fast_limb_scores_match_the_reference_path():
    rig, scene = _scene(num_people=2)
    frame = scene.frame(0)
    tracker = build_tracker(rig, FAST)
    obs = _observation(tracker, frame.fields)
    poses = torch.cat([_samples_at(joints, 20, std=0.03) for joints in frame.joints])
    fast = obs.points_limb_scores(poses)                            # planar grid path
    reference = obs.limb_scores(obs.project(poses)[0])              # pixels, paf_integral
    assert fast.max() > 0.3                                         # people are scored
    assert torch.allclose(fast, reference, atol=1e-3), (fast - reference).abs().max()


# ---------------------------------------------------------------- weight and resample
def test_resampling_keeps_the_samples_the_views_support():
    rig, scene = _scene()
    frame = scene.frame(0)
    tracker = build_tracker(rig, FAST)
    obs = _observation(tracker, frame.fields)
    samples = _samples_at(frame.joints[0])
    samples[::2] += torch.tensor([0.15, 0.0, 0.0])                  # half the samples off
    resampled, _, _ = resample_per_pair(obs, samples, None, 1, 100, tracker.rng,
                                        tracker.config.resampling)
    off = (resampled[:, 0] - torch.as_tensor(frame.joints[0][0])).norm(dim=-1) > 0.1
    assert off.float().mean() < 0.1


# ---------------------------------------------------------------- predict
def test_the_gru_forecast_leads_a_walker():
    rig, scene = _scene(frames=14)                                  # walks 5 cm per frame
    tracker = build_tracker(rig, {**FAST, 'motion_model': 'gru', 'track_velocity': 0.0})
    for t in range(12):
        tracker.step(scene.frame(t).fields)
    current = tracker.tracks[0].mean
    samples, _ = tracker._predict()
    forecast = samples.mean(0).numpy()
    truth = scene.frame(12).joints[0]
    stay = np.linalg.norm(current - truth, axis=1)[TORSO].mean()
    lead = np.linalg.norm(forecast - truth, axis=1)[TORSO].mean()
    assert stay > 0.01                                              # the person walks
    assert lead < 0.7 * stay, (lead, stay)


def test_the_body_velocity_follows_the_torso_and_moves_the_forecast():
    rig, scene = _scene(frames=10)                                  # walks 5 cm per frame
    tracker = build_tracker(rig, FAST)                              # zero-velocity motion
    for t in range(10):
        tracker.step(scene.frame(t).fields)
    track = tracker.tracks[0]
    walked = (scene.frame(9).joints[0] - scene.frame(8).joints[0])[TORSO].mean(0)
    assert track.velocity is not None
    assert np.linalg.norm(track.velocity - walked) < 0.5 * np.linalg.norm(walked)
    before = track.samples.mean(0)
    samples, _ = tracker._predict()
    moved = (samples.mean(0) - before).mean(0).numpy()
    assert np.allclose(moved, DEFAULT.track_velocity * track.velocity, atol=1e-4)
    assert np.linalg.norm(moved) > 0.002


# ---------------------------------------------------------------- refine
def _started(tracker, scene, t=0):
    """Step one frame (a track starts), return the observation of that frame."""
    frame = scene.frame(t)
    tracker.step(frame.fields)
    assert len(tracker.tracks) == 1
    return frame, _observation(tracker, frame.fields)


def test_refinement_pulls_perturbed_joints_back():
    rig, scene = _scene()
    tracker = build_tracker(rig, {**FAST, 'proposal_fraction': 0.0, 'floor_depth_gain': 0.0})
    frame, obs = _started(tracker, scene)
    truth = torch.as_tensor(frame.joints[0], dtype=torch.float32)
    samples = _samples_at(truth)
    samples[:, WRIST] += torch.tensor([0.04, -0.03, 0.02])          # 5.4 cm off
    refined = samples
    for _ in range(3):
        refined = tracker._refine(obs, refined, _groups(obs, 100))
    assert (refined[:, WRIST] - truth[WRIST]).norm(dim=-1).mean() < 0.025
    assert (refined[:, 0] - truth[0]).norm(dim=-1).mean() < 0.02


def test_a_fifth_of_the_refinement_candidates_are_wide():
    # The candidates are common random numbers (one set per frame and joint), so whether a
    # wide one helps a given foot is luck at the unit level; what the setting controls is
    # that the last refine_wide_fraction of them reach joint_std_wide.
    rig, _ = _scene()
    tracker = build_tracker(rig, {**FAST, 'refine_samples': 200})
    offsets = tracker.refinement.offsets()                          # (M + 1, J, 3)
    cfg = tracker.config
    wide = int(round(cfg.refine_wide_fraction * cfg.refine_samples))
    assert wide == 40 and (offsets[0] == 0).all()
    std = offsets[1:].reshape(cfg.refine_samples, -1).std(1)        # per candidate
    assert abs(float(std[:-wide].mean()) - cfg.joint_std) < 0.2 * cfg.joint_std
    assert abs(float(std[-wide:].mean()) - cfg.joint_std_wide) < 0.2 * cfg.joint_std_wide
    assert cfg.joint_std_wide >= 3 * cfg.joint_std


def _one_view(fields, camera=0):
    present = np.zeros_like(fields.present)
    present[camera] = True
    return FrameFields(fields.conf, fields.paf, fields.stride, present)


def test_the_move_prior_holds_a_joint_one_view_sees_in_depth():
    rig, scene = _scene()
    frame = scene.frame(0)
    fields = _one_view(frame.fields)
    truth = torch.as_tensor(frame.joints[0], dtype=torch.float32)
    eye = torch.as_tensor(rig.cameras[0].center, dtype=torch.float32)
    ray = (truth - eye) / (truth - eye).norm(dim=-1, keepdim=True)
    drift = {}
    for std in (0.0, DEFAULT.refine_prior_std):
        tracker = build_tracker(rig, {**FAST, 'refine_prior_std': std})
        obs = _observation(tracker, fields)
        refined = _samples_at(truth)
        for _ in range(10):
            refined = tracker.refinement.refine(obs, refined, _groups(obs, 100))
        depth = ((refined - truth) * ray).sum(-1)                  # along the line of sight
        drift[std] = float(depth.abs().mean())
    assert drift[DEFAULT.refine_prior_std] < 0.7 * drift[0.0], drift      # measured: 0.56


def test_the_exclusion_prior_keeps_a_joint_off_a_neighbours_joint():
    rig, scene = _scene()
    frame = scene.frame(0)
    person = torch.as_tensor(frame.joints[0], dtype=torch.float32)
    # A second track beside the person, in empty space but for its wrist, which sits 8 cm
    # from the person's wrist (whose peaks are there in every view).
    other = person + torch.tensor([0.7, 0.0, 0.0])
    other[WRIST] = person[WRIST] + torch.tensor([0.0, 0.08, 0.0])
    gap = {}
    for radius in (0.0, DEFAULT.exclusion_radius):
        tracker = build_tracker(rig, {**FAST, 'exclusion_radius': radius,
                                      'limb_length_tolerance': 0.0})
        obs = _observation(tracker, frame.fields)
        samples = torch.cat([_samples_at(person), _samples_at(other, seed=1)])
        for _ in range(4):
            samples = tracker.refinement.refine(obs, samples, _groups(obs, 200))
        gap[radius] = float((samples[100:, WRIST] - person[WRIST]).norm(dim=-1).mean())
    assert gap[0.0] < 0.04 and gap[DEFAULT.exclusion_radius] > 0.07, gap


def test_the_limb_length_prior_pulls_a_stretched_limb_back():
    rig, scene = _scene()
    frame = scene.frame(0)
    fields = FrameFields(np.zeros_like(frame.fields.conf), frame.fields.paf,
                         frame.fields.stride, frame.fields.present)   # no evidence anywhere
    pose = torch.as_tensor(frame.joints[0], dtype=torch.float32)
    forearm = pose[WRIST] - pose[ELBOW]
    pose[WRIST] = pose[ELBOW] + 0.6 * forearm / forearm.norm()        # beyond any forearm
    high = LIMB_LENGTH_RANGE[FOREARM][1]
    excess = {}
    for tolerance in (0.0, DEFAULT.limb_length_tolerance):
        tracker = build_tracker(rig, {**FAST, 'limb_length_tolerance': tolerance})
        obs = _observation(tracker, fields)
        refined = _samples_at(pose)
        for _ in range(3):
            refined = tracker.refinement.refine(obs, refined, _groups(obs, 100))
        length = (refined[:, WRIST] - refined[:, ELBOW]).norm(dim=-1).mean()
        excess[tolerance] = float(length) - high
    assert excess[0.0] > 0.15 and excess[DEFAULT.limb_length_tolerance] < 0.1, excess


def test_a_track_learns_its_own_limb_lengths():
    rig, scene = _scene(frames=6, cameras=5)
    tracker = build_tracker(rig, FAST)
    for t in range(6):
        tracker.step(scene.frame(t).fields)
    bounds = limb_bounds(tracker.tracks, tracker.config.own_limb_margin)
    assert bounds is not None
    truth = scene.frame(5).joints[0]
    lengths = np.array([np.linalg.norm(truth[a] - truth[b]) for a, b in LIMBS])
    width = bounds[0, :, 1] - bounds[0, :, 0]
    assert (width <= 2 * DEFAULT.own_limb_margin + 1e-6).all(), width
    assert ((lengths > bounds[0, :, 0] - 0.01) & (lengths < bounds[0, :, 1] + 0.01)).all()


# ---------------------------------------------------------------- estimate and manage
def _person_and_ghost(rig, frame):
    """Return the person's pose and a 'ghost' 0.8 m further along camera 0's rays."""
    person = torch.as_tensor(frame.joints[0], dtype=torch.float32)
    eye = torch.as_tensor(rig.cameras[0].center, dtype=torch.float32)
    ghost = eye + (person - eye) * (1.0 + 0.8 / (person - eye).norm(dim=-1, keepdim=True))
    return person, ghost


def test_a_ghost_on_a_persons_line_of_sight_is_unobserved_for_the_kill_test():
    rig, scene = _scene()
    frame = scene.frame(0)
    tracker = build_tracker(rig, FAST)
    obs = _observation(tracker, frame.fields)
    person, ghost = _person_and_ghost(rig, frame)
    tracks = [_track(0, _samples_at(person)), _track(1, _samples_at(ghost, seed=1))]
    tracker._estimate(obs, tracks)
    assert tracks[1].score > 0.5                   # camera 0's peaks support the ghost
    assert tracks[1].kill_score < 0.1              # but the person claims them
    assert tracks[0].kill_score == tracks[0].score


def test_two_tracks_on_one_person_merge_into_the_older():
    rig, scene = _scene()
    pose = scene.frame(0).joints[0]
    tracker = build_tracker(rig, FAST)
    tracker.tracks = [_track(4, torch.zeros((1, 14, 3)), mean=pose + 0.05, kill_score=5.0),
                      _track(2, torch.zeros((1, 14, 3)), mean=pose, kill_score=5.0),
                      _track(3, torch.zeros((1, 14, 3)), mean=pose + 1.0, kill_score=5.0)]
    tracker._manage_tracks()
    assert [t.track_id for t in tracker.tracks] == [2, 3]
    assert tracker.ended_track_ids == [4]


# ---------------------------------------------------------------- initialise
def test_the_tracked_people_are_subtracted_before_initialisation():
    rig, scene = _scene(num_people=2)
    frame = scene.frame(0)
    tracker = build_tracker(rig, FAST)
    tracker.step(frame.fields)
    assert len(tracker.tracks) == 2
    obs = _observation(tracker, frame.fields)
    removed = [tracker.tracks[0].samples]
    found = births.find_candidates(obs, obs.conf, removed, tracker.config,
                                   tracker.initialiser, tracker.subtractor)
    assert len(found) >= 1                         # the other person is still there
    near = [births.nearest_track(c, tracker.tracks[:1], 0.3) for c in found]
    assert all(track is None for track in near)    # the tracked one is not


def test_a_drifted_track_is_reseeded_and_keeps_its_id():
    rig, scene = _scene(frames=3, seed=1)                           # stands still
    # Nothing but re-seeding brings the track back: no search, no proposals, and the track
    # stays near the person (within pose_distance_threshold), so it is not re-acquired.
    tracker = build_tracker(rig, {**FAST, 'refinement': False, 'proposal_fraction': 0.0,
                                  'reacquire_ray_distance': 0.0})
    tracker.step(scene.frame(0).fields)
    tracker.tracks[0].samples += torch.tensor([0.0, 0.0, 0.2])      # the filter drifted up
    for t in (1, 2):
        estimates = tracker.step(scene.frame(t).fields)
    assert [e.track_id for e in estimates] == [0]
    assert tracker.tracks[0].reseeds == 1
    error = np.linalg.norm(estimates[0].joints - scene.frame(2).joints[0], axis=1).mean()
    assert error < 0.05
