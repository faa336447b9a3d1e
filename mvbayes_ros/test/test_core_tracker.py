# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The tracker end to end on synthetic scenes with known truth (non-learned models)."""
from mvbayes_ros.core.build import build_tracker
from mvbayes_ros.core.fields import FrameFields
from mvbayes_ros.core.observation import FrameObservation
from mvbayes_ros.core.track import Track
from mvbayes_ros.core.tracker import TrackerConfig
from mvbayes_ros.data.synthetic import make_ring_rig, NoiseConfig, SceneConfig, SyntheticScene
import numpy as np
import pytest
import torch

FAST = {'num_samples': 100, 'refine_samples': 20, 'motion_model': 'constant_velocity',
        'pose_generator': 'gaussian', 'subtractor': 'analytic'}


def _scene(num_people=3, frames=20, seed=0, cameras=5, **kwargs):
    rig = make_ring_rig(cameras)
    return rig, SyntheticScene(rig, SceneConfig(num_people=num_people, num_frames=frames,
                                                **kwargs), seed=seed)


def _track(track_id, **memory):
    """Return a bare track (one zero sample) with the given memory fields."""
    track = Track.start(track_id, torch.zeros((1, 14, 3)), None, TrackerConfig())
    for name, value in memory.items():
        setattr(track, name, value)
    return track


def _errors(estimates, truth):
    """Mean joint error (m) of the nearest estimate for every true person."""
    return [min(np.linalg.norm(e.joints - gt, axis=1).mean() for e in estimates)
            for gt in truth]


def test_initialisation_finds_everyone_in_a_clean_frame():
    rig, scene = _scene(num_people=4, frames=1)
    tracker = build_tracker(rig, FAST)
    frame = scene.frame(0)
    estimates = tracker.step(frame.fields)
    assert len(estimates) == 4
    assert max(_errors(estimates, frame.joints)) < 0.03


def test_no_one_in_an_empty_or_noise_only_frame():
    rig, scene = _scene(num_people=0, frames=3,
                        noise=NoiseConfig(false_peaks=2.0, false_peak_score=(0.4, 0.9)))
    tracker = build_tracker(rig, FAST)
    for t in range(3):
        assert tracker.step(scene.frame(t).fields) == []


def test_refinement_moves_a_perturbed_joint_back():
    rig, scene = _scene(num_people=1, frames=1)
    tracker = build_tracker(rig, {**FAST, 'refine_samples': 50})
    frame = scene.frame(0)
    truth = torch.as_tensor(frame.joints[0], dtype=torch.float32)
    samples = truth[None].repeat(100, 1, 1)
    samples[:, 8] += torch.tensor([0.04, -0.03, 0.02])          # left wrist off by 5.4 cm
    obs = FrameObservation(frame.fields, tracker.torch_rig, tracker.device, eps=0.1)
    groups = torch.arange(len(obs.groups)).repeat_interleave(10)
    refined = samples
    for _ in range(3):
        refined = tracker.refinement.refine(obs, refined, groups)
    before = (samples[:, 8] - truth[8]).norm(dim=-1).mean()
    after = (refined[:, 8] - truth[8]).norm(dim=-1).mean()
    assert after < 0.5 * before
    # Joints that were right stay right.
    assert (refined[:, 0] - truth[0]).norm(dim=-1).mean() < 0.02


def test_tracks_are_stable_and_accurate_with_noise():
    rig, scene = _scene(num_people=3, frames=25, seed=2, noise=NoiseConfig.realistic())
    tracker = build_tracker(rig, FAST)
    ids = None
    errors = []
    for t in range(len(scene)):
        frame = scene.frame(t)
        estimates = [e for e in tracker.step(frame.fields) if e.state != 'lost']
        errors += _errors(estimates, frame.joints)
        if t >= 2:
            current = sorted(e.track_id for e in estimates)
            ids = ids or current
            assert current == ids
    assert np.mean(errors) < 0.05
    assert len(ids) == 3


def test_person_seen_by_one_camera_keeps_track_and_id():
    rig, scene = _scene(num_people=2, frames=30, seed=3)
    scene.hide(0, cameras=[1, 2, 3, 4], frames=range(10, 20))
    tracker = build_tracker(rig, FAST)
    owner = {}
    for t in range(len(scene)):
        frame = scene.frame(t)
        estimates = tracker.step(frame.fields)
        for pid, gt in zip(frame.person_ids, frame.joints):
            best = min(estimates, key=lambda e: np.linalg.norm(e.joints - gt, axis=1).mean())
            assert np.linalg.norm(best.joints - gt, axis=1).mean() < 0.25, (t, pid)
            owner.setdefault(pid, set()).add(best.track_id)
    assert all(len(tracks) == 1 for tracks in owner.values()), owner
    assert len(set().union(*owner.values())) == 2


def test_people_entering_and_leaving_get_new_ids_and_ended_tracks():
    rig, scene = _scene(num_people=3, frames=40, seed=4,
                        presence=[(0, 40), (5, 18), (22, 40)])
    tracker = build_tracker(rig, {**FAST, 'frames_kept': 3})
    ended, seen = set(), {}
    for t in range(len(scene)):
        frame = scene.frame(t)
        estimates = [e for e in tracker.step(frame.fields) if e.state != 'lost']
        ended |= set(tracker.ended_track_ids)
        for pid, gt in zip(frame.person_ids, frame.joints):
            best = min(estimates, key=lambda e: np.linalg.norm(e.joints - gt, axis=1).mean())
            seen.setdefault(pid, set()).add(best.track_id)
    assert all(len(v) == 1 for v in seen.values()), seen
    track_of = {pid: next(iter(v)) for pid, v in seen.items()}
    assert len(set(track_of.values())) == 3
    assert track_of[scene.person_ids[1]] in ended        # the one who left has ended
    assert track_of[scene.person_ids[0]] not in ended


def test_fixed_seed_reproduces_a_run():
    rig, scene = _scene(num_people=2, frames=6, seed=5, noise=NoiseConfig.realistic())
    frames = [scene.frame(t).fields for t in range(6)]

    def run():
        tracker = build_tracker(rig, {**FAST, 'seed': 7})
        return [[e.joints for e in tracker.step(f)] for f in frames]
    first, second = run(), run()
    for a, b in zip(first, second):
        assert len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b))


def test_without_tracking_every_frame_starts_new_tracks():
    rig, scene = _scene(num_people=2, frames=3)
    tracker = build_tracker(rig, {**FAST, 'tracking': False})
    ids = [sorted(e.track_id for e in tracker.step(scene.frame(t).fields)) for t in range(3)]
    assert all(len(i) == 2 for i in ids)
    assert len(set(sum(ids, []))) == 6


def test_missing_cameras_still_track():
    rig, scene = _scene(num_people=2, frames=8, seed=6)
    tracker = build_tracker(rig, FAST)
    for t in range(8):
        frame = scene.frame(t)
        fields = frame.fields
        if t >= 3:   # cameras 0 and 3 stop delivering
            fields = FrameFields(fields.conf, fields.paf, fields.stride,
                                 fields.present & np.array([False, True, True, False, True]))
        estimates = tracker.step(fields)
        assert max(_errors(estimates, frame.joints)) < 0.05


def test_configuration_is_validated():
    with pytest.raises(ValueError, match='num_samples'):
        TrackerConfig(num_samples=0)
    with pytest.raises(ValueError, match='own_limb_margin'):
        TrackerConfig(own_limb_margin=-0.1)
    with pytest.raises(ValueError, match='claim_radius'):
        TrackerConfig(claim_radius=-0.1)
    with pytest.raises(ValueError, match='floor_depth_gain'):
        TrackerConfig(floor_depth_gain=-0.1)
    rig = make_ring_rig(2)
    with pytest.raises(ValueError, match='unknown tracker parameters'):
        build_tracker(rig, {'num_sample': 10})
    with pytest.raises(ValueError, match='motion_model'):
        build_tracker(rig, {'motion_model': 'lstm'})
    docs = TrackerConfig.field_docs()
    assert all(text for _, text in docs.values())


def test_shipped_learned_models_track_a_noisy_scene():
    rig, scene = _scene(num_people=3, frames=15, seed=8, noise=NoiseConfig.realistic())
    tracker = build_tracker(rig, {'num_samples': 100, 'refine_samples': 20})  # GRU + g
    errors = []
    for t in range(len(scene)):
        frame = scene.frame(t)
        estimates = [e for e in tracker.step(frame.fields) if e.state != 'lost']
        errors += _errors(estimates, frame.joints)
        assert len(estimates) == 3
    assert np.mean(errors) < 0.05


def test_cameras_with_lens_distortion_track():
    from mvbayes_ros.core.cameras import Camera, CameraRig
    ring = make_ring_rig(4)
    rig = CameraRig([Camera(c.name, c.K, c.R, c.t, c.width, c.height,
                            dist=[-0.15, 0.03, 0.001, -0.001, 0.0]) for c in ring.cameras])
    scene = SyntheticScene(rig, SceneConfig(num_people=2, num_frames=4), seed=9)
    tracker = build_tracker(rig, FAST)
    for t in range(4):
        frame = scene.frame(t)
        estimates = tracker.step(frame.fields)
        assert len(estimates) == 2
        assert max(_errors(estimates, frame.joints)) < 0.05


def test_a_track_one_view_sees_is_kept_longer_than_an_unseen_one():
    rig, _ = _scene(num_people=0, frames=1)
    tracker = build_tracker(rig, {**FAST, 'frames_kept': 3, 'frames_kept_one_view': 8,
                                  'kill_threshold': 0.5})
    seen, unseen = (_track(k, mean=np.full((14, 3), 2.0 * k)) for k in range(2))
    seen.one_view_sees, unseen.one_view_sees = True, False
    tracker.tracks = [seen, unseen]
    alive = []
    for _ in range(10):
        for track in tracker.tracks:
            track.score = 0.0                     # below the kill threshold: unobserved
        tracker._manage_tracks()
        alive.append(sorted(t.track_id for t in tracker.tracks))
    assert alive[2] == [0, 1] and alive[3] == [0]     # unseen: ends after frames_kept
    assert alive[7] == [0] and alive[8] == []         # one view: after frames_kept_one_view


def test_a_confirmed_track_one_view_sees_stays_confirmed_for_a_while():
    rig, _ = _scene(num_people=0, frames=1)
    tracker = build_tracker(rig, {**FAST, 'frames_kept': 3, 'frames_kept_one_view': 8,
                                  'one_view_confirmed_frames': 4, 'kill_threshold': 0.5})
    tracks = [_track(k, mean=np.full((14, 3), 2.0 * k), spread=np.zeros(14),
                     confidence=np.ones(14), observed_frames=2) for k in range(3)]
    tracks[0].one_view_sees = tracks[2].one_view_sees = True
    tracks[2].observed_frames = 1                     # never confirmed: tentative, then lost
    tracker.tracks = tracks
    states = []
    for _ in range(6):
        for track in tracker.tracks:
            track.kill_score = 0.0                    # below the kill threshold: unobserved
        tracker._manage_tracks()
        states.append({t.track_id: t.report(tracker.config).state for t in tracker.tracks})
    assert [s[0] for s in states] == ['confirmed'] * 4 + ['lost'] * 2
    assert [s[2] for s in states] == ['lost'] * 6
    assert [s.get(1) for s in states] == ['lost'] * 3 + [None] * 3   # no view: lost, ended
    tracker = build_tracker(rig, {**FAST, 'one_view_confirmed_frames': 0})
    tracks[0].frames_unobserved = 1                   # off: the paper's rule
    assert tracks[0].report(tracker.config).state == 'lost'


def test_a_coasting_track_is_refound_along_its_line_of_sight_only():
    from mvbayes_ros.core.initialisation import PoseCandidate
    from mvbayes_ros.core.one_view import reacquirable_track
    rig, scene = _scene(num_people=1, frames=1)
    tracker = build_tracker(rig, {**FAST, 'reacquire_ray_distance': 0.08})
    pose = scene.frame(0).joints[0]
    track = _track(7, mean=pose.copy(), seen_twice=np.zeros(14, bool), best_view=2)
    tracker.tracks = [track]
    eye = rig.cameras[2].center
    ray = (pose - eye) / np.linalg.norm(pose - eye, axis=1, keepdims=True)

    def candidate(shift):
        return PoseCandidate(pose + shift, np.ones(14, bool), 5.0)

    along = 0.6 * ray.mean(0) / np.linalg.norm(ray.mean(0))    # 0.6 m deeper: same ray
    side = np.cross(along, [0.0, 0.0, 1.0])
    side = 0.3 * side / np.linalg.norm(side)

    def refound(shift):
        return reacquirable_track(candidate(shift), tracker.tracks, tracker.config, rig)

    assert refound(along) is track
    assert refound(side) is None                                # 0.3 m off the ray
    track.seen_twice[:] = True                                  # two views see it: not coasting
    assert refound(along) is None


def test_a_ghost_on_a_persons_line_of_sight_cannot_claim_their_peaks():
    from mvbayes_ros.core.scoring import claimed_limbs
    rig, scene = _scene(num_people=1, frames=1, cameras=4)
    frame = scene.frame(0)
    tracker = build_tracker(rig, FAST)
    obs = FrameObservation(frame.fields, tracker.torch_rig, tracker.device, eps=0.1)
    person = torch.as_tensor(frame.joints[0], dtype=torch.float32)
    # A ghost 0.8 m further along camera 0's line of sight: the same pixels in camera 0.
    eye = torch.as_tensor(rig.cameras[0].center, dtype=torch.float32)
    ghost = eye + (person - eye) * (1.0 + 0.8 / (person - eye).norm(dim=-1, keepdim=True))
    mean = torch.stack([person, ghost])
    phi, conf = obs.points_limb_scores(mean, with_confidence=True)
    score = obs.all_camera_log_scores(phi)
    assert score[0] > score[1]
    claimed = claimed_limbs(obs, mean, conf, score, tracker.torch_rig.K[:, 0, 0],
                            tracker.config.claim_radius, tracker.config.seen_confidence)
    assert claimed[0, 1].all()                 # camera 0: the person's peaks are theirs
    assert not claimed[1:, 1].any()            # elsewhere the ghost projects elsewhere
    assert not claimed[:, 0].any()             # nobody claims the person's own peaks


def test_the_floor_gives_depth_when_one_view_sees_a_person():
    from mvbayes_ros.core.track import ANKLES
    FLOOR_FRAMES = TrackerConfig().floor_frames
    rig = make_ring_rig(4, height=1.8)
    scene = SyntheticScene(rig, SceneConfig(num_people=1, num_frames=24), seed=3)
    start = FLOOR_FRAMES + 3
    scene.hide(0, [1, 2, 3], range(start, 24))
    fast = {**FAST, 'motion_model': 'zero_velocity', 'track_velocity': 0.0}
    depth_error = {}
    for gain in (0.0, 0.3):
        tracker = build_tracker(rig, {**fast, 'floor_depth_gain': gain})
        for t in range(24):
            frame = scene.frame(t)
            if t == start:
                # The spell starts with the body 0.4 m too far along camera 0's line of sight.
                track = tracker.tracks[0]
                sight = track.samples.mean((0, 1)).numpy() - rig.cameras[0].center
                track.samples += torch.as_tensor(0.4 * sight / np.linalg.norm(sight),
                                                 dtype=track.samples.dtype)
            estimate = tracker.step(frame.fields)[0]
        truth = scene.frame(23).joints[0]
        sight = truth - rig.cameras[0].center
        sight /= np.linalg.norm(sight, axis=1, keepdims=True)
        depth_error[gain] = np.abs(((estimate.joints - truth) * sight).sum(1)).mean()
    assert tracker.tracks[0].floor_frames >= FLOOR_FRAMES and len(ANKLES) == 2
    # The leg slides along the ray too (the search is free there), so part of the error
    # stays: the floor takes it down by a quarter or more.
    assert depth_error[0.3] < 0.75 * depth_error[0.0], depth_error
