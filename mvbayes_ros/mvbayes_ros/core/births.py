# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""New people (Sec. 3.3): subtract the tracked, find candidates, start or restart tracks.

The maps are cleared of everyone already tracked (a subtractor on the maps, or the analytic
one's peak filter), `initialisation.PoseInitialiser` proposes candidate poses, and the best
one that scores `trigger_threshold` decides, one person per round:

- near no track: a new track, unless its torso is on the line of sight of a coasting track
  (`one_view.reacquirable_track`: re-acquired, same ID);
- near a track it explains much better (`reseed_margin`): that track is re-seeded from it
  (same ID), instead of a duplicate next to a drifting filter;
- near a track it does not beat: the next candidate.

Each new or restarted person is subtracted before the next round (at most `max_new_tracks`).
"""
import functools
from typing import Callable, List, Optional

from .one_view import reacquirable_track
from .track import mean_joint_distance, Track
from .tracker_config import TrackerConfig


def initialise(obs, tracks: List[Track], config: TrackerConfig, initialiser, subtractor, rig,
               start_track: Callable[[object, Optional[Track]], Track]):
    """Start (or restart) the tracks of the people the maps show beyond `tracks`.

    `start_track(candidate, reuse)` builds a track from a candidate pose: a new one when
    `reuse` is None, else `reuse` restarted in place; it returns the track. Returns the
    number of candidates found over all rounds (for timing reports).
    """
    if config.young_track_frames > 0 and config.young_reseed_margin > 0:
        reseed_young_tracks(obs, tracks, config, initialiser, start_track)
    removed = [t.samples for t in tracks]   # people already explained
    peaks_only = hasattr(subtractor, 'suppress_peaks')
    conf = obs.conf
    if removed and not peaks_only:
        conf = subtract(obs, conf, removed, subtractor)
    found = 0
    for _ in range(config.max_new_tracks):
        track = None
        candidates = find_candidates(obs, conf, removed if peaks_only else [], config,
                                     initialiser, subtractor)
        found += len(candidates)
        for candidate in candidates:
            near = nearest_track(candidate, tracks, config.pose_distance_threshold)
            if near is None:
                if len(tracks) >= config.max_tracks:
                    continue    # bounded work: no new person beyond max_tracks
                track = start_track(candidate, reacquirable_track(candidate, tracks, config, rig))
                break
            if reseeds(candidate, near, config):
                track = start_track(candidate, near)
                break
        if track is None:
            return found
        removed.append(track.samples)
        if not peaks_only:
            conf = subtract(obs, conf, [track.samples], subtractor)
    return found


def reseed_young_tracks(obs, tracks: List[Track], config: TrackerConfig, initialiser,
                        start_track) -> int:
    """Restart young tracks that a pose assembled in the full maps explains much better.

    The re-seed rule below looks for candidates in maps cleared of every track, so a young
    track that is roughly on its person has cleared that person's peaks too, and a better
    birth is never found: the track carries its first frame's mistakes (a limb assembled
    along a neighbour's PAF, a depth guessed from few views). For tracks younger than
    `young_track_frames`, the candidates of the full maps are compared instead: the nearest
    one (mean joint distance under `pose_distance_threshold`, and nearer to this track than
    to any other) restarts the track (same ID) when it scores `young_reseed_margin` more.
    Returns the number of tracks restarted.
    """
    young = [t for t in tracks if t.age < config.young_track_frames]
    if not young:
        return 0
    candidates = [c for c in initialiser.candidates(obs, obs.conf)
                  if c.score >= config.trigger_threshold]
    restarted = 0
    taken = set()
    for track in young:
        best, best_distance = None, config.pose_distance_threshold
        for index, candidate in enumerate(candidates):
            if index in taken:
                continue
            distance = mean_joint_distance(candidate.joints, track.mean, candidate.visible)
            if distance < best_distance and nearest_track(
                    candidate, tracks, config.pose_distance_threshold) is track:
                best, best_distance = index, distance
        if best is not None and \
                candidates[best].score > track.score + config.young_reseed_margin:
            taken.add(best)
            start_track(candidates[best], track)
            restarted += 1
    return restarted


def find_candidates(obs, conf, removed, config: TrackerConfig, initialiser, subtractor):
    """Pose candidates that score `trigger_threshold`, best first, in maps `conf`.

    `removed`: the samples (N, J, 3) of each person a peak-level subtractor takes out of the
    peaks first (empty: `conf` is already subtracted, or nobody is tracked).
    """
    peak_filter = None
    if removed:
        uvs = [obs.project(samples)[0] for samples in removed]
        peak_filter = functools.partial(subtractor.suppress_peaks, joints_uv_list=uvs,
                                        stride=obs.stride)
    return [c for c in initialiser.candidates(obs, conf, peak_filter)
            if c.score >= config.trigger_threshold]


def reseeds(candidate, track: Track, config: TrackerConfig) -> bool:
    """Say whether to restart a track that drifted off a person whose peaks are here."""
    return candidate.score > track.score + config.reseed_margin


def subtract(obs, conf, samples_per_person, subtractor):
    """Remove people from the maps; one call when the subtractor can take them all."""
    uvs = [obs.project(samples)[0] for samples in samples_per_person]
    if hasattr(subtractor, 'subtract_many'):
        return subtractor.subtract_many(conf, uvs, obs.stride)
    for uv in uvs:
        conf = subtractor.subtract(conf, uv, obs.stride)
    return conf


def nearest_track(candidate, tracks: List[Track], threshold: float) -> Optional[Track]:
    """Return the track closer than `threshold` (mean visible joint distance) to a candidate."""
    best, best_distance = None, threshold
    for track in tracks:
        distance = mean_joint_distance(candidate.joints, track.mean, candidate.visible)
        if distance < best_distance:
            best, best_distance = track, distance
    return best
