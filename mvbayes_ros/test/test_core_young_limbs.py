# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Young tracks re-take their limbs from their own assembled pose (core.young_limbs)."""
from mvbayes_ros.core.initialisation import PoseCandidate
from mvbayes_ros.core.skeleton import JOINT_INDEX, NUM_JOINTS
from mvbayes_ros.core.tracker_config import TrackerConfig
from mvbayes_ros.core.young_limbs import limb_targets, match_candidates, young_tracks
import numpy as np

ELBOW, WRIST = JOINT_INDEX['right_elbow'], JOINT_INDEX['right_wrist']
SHOULDER = JOINT_INDEX['right_shoulder']


def _standing(x):
    """Return a crude upright skeleton at floor position x (only geometry matters here)."""
    pose = np.zeros((NUM_JOINTS, 3))
    pose[:, 0] = x
    heights = {'left_hip': 0.9, 'left_knee': 0.5, 'left_ankle': 0.1, 'right_hip': 0.9,
               'right_knee': 0.5, 'right_ankle': 0.1, 'left_shoulder': 1.4,
               'left_elbow': 1.15, 'left_wrist': 0.9, 'right_shoulder': 1.4,
               'right_elbow': 1.15, 'right_wrist': 0.9, 'neck': 1.5, 'nose': 1.65}
    for name, z in heights.items():
        pose[JOINT_INDEX[name], 2] = z
    for side, dy in (('left', 0.2), ('right', -0.2)):
        for part in ('hip', 'knee', 'ankle', 'shoulder', 'elbow', 'wrist'):
            pose[JOINT_INDEX[f'{side}_{part}'], 1] = dy
    return pose


def _candidate(pose, visible=None):
    visible = np.ones(NUM_JOINTS, bool) if visible is None else visible
    return PoseCandidate(pose, visible, 5.0)


def test_only_tracks_younger_than_the_limit_are_young():
    class Aged:
        def __init__(self, age):
            self.age = age
    config = TrackerConfig(young_track_frames=5)
    assert young_tracks([Aged(0), Aged(4), Aged(5), Aged(40)], config).tolist() == \
        [True, True, False, False]
    assert not young_tracks([Aged(0)], TrackerConfig(young_track_frames=0)).any()


def test_a_candidate_is_the_young_track_whose_torso_it_lies_on():
    centres = np.stack([_standing(0.0), _standing(0.8)])
    mine = _standing(0.82)
    mine[WRIST] = [0.3, -0.2, 1.2]           # its arm differs; the torso decides
    candidates = [_candidate(_standing(0.03)), _candidate(mine), _candidate(_standing(3.0))]
    owner = match_candidates(centres, np.array([False, True]), candidates, distance=0.15)
    assert owner == [-1, 1]                   # track 0 is not young; the far pose is nobody's
    owner = match_candidates(centres, np.array([True, True]), candidates, distance=0.15)
    assert owner == [0, 1]
    # Beyond the match distance no candidate is the track's.
    assert match_candidates(centres, np.array([True, True]), candidates, 0.01) == [-1, -1]


def test_a_wrong_elbow_takes_its_wrist_along_and_the_torso_stays():
    track = _standing(0.0)
    pose = track.copy()
    track[ELBOW] = [0.0, -0.55, 1.5]          # born with the arm out sideways
    track[WRIST] = [0.0, -0.8, 1.45]
    pose[WRIST] += [0.02, 0.0, 0.0]           # the assembled wrist, a little off the truth
    targets, found = limb_targets(track[None], [0], [_candidate(pose)], distance=0.1)
    assert found[0, ELBOW] and found[0, WRIST]
    assert found[0].sum() == 2                # nothing else is off
    np.testing.assert_allclose(targets[0, ELBOW], pose[ELBOW])
    # A wrist only a few cm off goes with a wrong elbow all the same (down the chain).
    track2 = _standing(0.0)
    track2[ELBOW] += [0.0, -0.3, 0.1]
    _, found = limb_targets(track2[None], [0], [_candidate(_standing(0.0))], distance=0.1)
    assert found[0, ELBOW] and found[0, WRIST]
    # The torso is never re-taken, however far off.
    track3 = _standing(0.0)
    track3[SHOULDER] += [0.0, 0.0, 0.4]
    _, found = limb_targets(track3[None], [0], [_candidate(_standing(0.0))], distance=0.1)
    assert not found.any()


def test_joints_the_candidate_lacks_or_a_neighbour_has_are_not_taken():
    track = _standing(0.0)
    track[WRIST] += [0.0, -0.4, 0.3]
    pose = _standing(0.0)
    lacking = np.ones(NUM_JOINTS, bool)
    lacking[WRIST] = False
    _, found = limb_targets(track[None], [0], [_candidate(pose, lacking)], distance=0.1)
    assert not found.any()
    # The candidate's wrist lies on a neighbour's wrist: the assembly followed its limb.
    neighbour = _standing(0.6)
    neighbour[WRIST] = pose[WRIST] + [0.05, 0.0, 0.0]
    centres = np.stack([track, neighbour])
    _, found = limb_targets(centres, [0, -1], [_candidate(pose)], 0.1, exclusion=0.25)
    assert not found[0, WRIST]
    _, found = limb_targets(centres, [0, -1], [_candidate(pose)], 0.1, exclusion=0.0)
    assert found[0, WRIST]


class _Track:
    def __init__(self, track_id, pose, age, score):
        self.track_id, self.mean, self.age, self.score = track_id, pose, age, score
        self.samples = np.repeat(pose[None], 4, axis=0)


class _Obs:
    conf = 'full maps'
    stride = 8.0

    def project(self, samples):
        return None, None


class _Initialiser:
    """Finds `candidates` in the full maps only: the subtracted ones hold nobody new."""

    def __init__(self, candidates):
        self.found = candidates

    def candidates(self, obs, conf, peak_filter=None):
        return list(self.found) if peak_filter is None else []


class _PeakSubtractor:
    def suppress_peaks(self, peaks, joints_uv_list, stride):
        return peaks


def _births(tracks, candidates, config=None):
    """Run births.initialise; return the (candidate, track) pairs restarted."""
    from mvbayes_ros.core.births import initialise
    restarted = []

    def start_track(candidate, reuse):
        restarted.append((candidate, reuse))
        return reuse
    config = config or TrackerConfig()
    initialise(_Obs(), tracks, config, _Initialiser(candidates), _PeakSubtractor(), None,
               start_track)
    return restarted


def test_a_young_track_restarts_from_a_much_better_pose_of_the_full_maps():
    config = TrackerConfig(young_reseed_margin=1.0)    # shipped off: measured, did not pay
    born = _standing(0.0)
    born[WRIST] += [0.0, -0.4, 0.3]                  # born with a wrong arm
    better = _candidate(_standing(0.02))
    better.score = 2.0 + config.young_reseed_margin + 0.5
    young = _Track(0, born, age=2, score=2.0)
    other = _Track(1, _standing(1.5), age=100, score=4.0)
    restarted = _births([young, other], [better], config)
    assert len(restarted) == 1 and restarted[0] == (better, young)


def test_old_tracks_small_gains_and_others_candidates_restart_nothing():
    config = TrackerConfig(young_reseed_margin=1.0)
    pose = _candidate(_standing(0.02))
    pose.score = 2.0 + config.young_reseed_margin + 0.5
    old = _Track(0, _standing(0.0), age=config.young_track_frames, score=2.0)
    assert _births([old], [pose], config) == []
    young = _Track(0, _standing(0.0), age=1, score=pose.score - config.young_reseed_margin)
    assert _births([young], [pose], config) == []
    # The candidate is nearer to another track: it is that one's, not the young one's.
    young = _Track(0, _standing(0.0), age=1, score=0.0)
    neighbour = _Track(1, _standing(0.03), age=50, score=6.0)
    assert _births([young, neighbour], [pose], config) == []
    # Switched off, nothing restarts.
    young = _Track(0, _standing(0.0), age=1, score=0.0)
    off = TrackerConfig(young_reseed_margin=0.0)
    assert _births([young], [pose], off) == []
