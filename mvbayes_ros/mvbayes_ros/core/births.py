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


def find_candidates(obs, conf, removed, config: TrackerConfig, initialiser, subtractor):
    """Pose candidates that score `trigger_threshold`, best first, in maps `conf`.

    `removed`: the samples (N, J, 3) of each person a peak-level subtractor takes out of the
    peaks first (empty: `conf` is already subtracted, or nobody is tracked).
    """
    peak_filter = None
    peak_mask = None
    if removed:
        uvs = [obs.project(samples)[0] for samples in removed]
        if hasattr(subtractor, 'explained_peaks'):
            # A mask lets the initialiser reuse the frame's pair matches (pair_matches).
            peak_mask = functools.partial(_unexplained, subtractor, uvs, obs.stride)
        else:
            peak_filter = functools.partial(subtractor.suppress_peaks, joints_uv_list=uvs,
                                            stride=obs.stride)
    return [c for c in initialiser.candidates(obs, conf, peak_filter, peak_mask)
            if c.score >= config.trigger_threshold]


def _unexplained(subtractor, uvs, stride, peaks):
    return ~subtractor.explained_peaks(peaks, uvs, stride)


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
