# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""A person only one camera sees: depth from the floor, and re-finding the track afterwards.

In a one-view spell no camera pair supports the body, so its depth along the one view's line
of sight is free (the track "coasts"). Two mechanisms beyond the paper use what is left:
the standing foot is on the floor (`floor_depth`), and the person coming out of the spell
is still on that line of sight (`reacquirable_track`). The life-cycle rules that keep such a
track alive and 'confirmed' are in `track.Track` (`frames_kept_one_view`,
`one_view_confirmed_frames`).
"""
from typing import List, Optional

import numpy as np
import torch

from .cameras import CameraRig
from .observation import FrameObservation
from .skeleton import NUM_JOINTS
from .track import ANKLES, TORSO, Track
from .tracker_config import TrackerConfig


def floor_depth(obs: FrameObservation, samples: torch.Tensor, tracks: List[Track],
                config: TrackerConfig, rig: CameraRig) -> torch.Tensor:
    """Move tracks no two views see along their lower ankle's ray to their floor height.

    samples (T*N, J, 3), N per track. The standing foot is on the floor. The ankle follows
    the one view that sees it (refinement, ray proposals), so it lies on that view's line of
    sight, and its height along a descending ray is its depth. A track moves
    `floor_depth_gain` of the way, at most `max_floor_shift`, once it has `floor_frames`
    frames of floor height. (The hips' height, tried as a second measure, made it worse:
    people bend and crouch.)
    """
    coasting = [k for k, track in enumerate(tracks)
                if track.coasting() and track.floor_frames >= config.floor_frames
                and obs.present[track.best_view]]
    if not coasting:
        return samples
    n = config.num_samples
    by_track = samples.reshape(len(tracks), n, NUM_JOINTS, 3)
    shifts = torch.zeros((len(tracks), 3), device=samples.device)
    centres = by_track.mean(1)                                    # (T, J, 3)
    conf = obs.points_joint_confidence(centres)                   # (C, T, J)
    for k in coasting:
        track = tracks[k]
        view = track.best_view
        lower = ANKLES[int(centres[k, ANKLES, 2].argmin())]
        if conf[view, k, lower] < config.seen_confidence:
            continue
        eye = torch.as_tensor(rig.cameras[view].center, dtype=samples.dtype,
                              device=samples.device)
        sight = centres[k, lower] - eye
        distance = sight.norm()
        sight = sight / distance
        if sight[2] > -config.min_ray_descent:
            continue
        step = ((track.floor_height() - eye[2]) / sight[2] - distance).clamp(
            -config.max_floor_shift, config.max_floor_shift)
        shifts[k] = config.floor_depth_gain * step * sight
    return (by_track + shifts[:, None, None]).reshape(samples.shape)


def reacquirable_track(candidate, tracks: List[Track], config: TrackerConfig,
                       rig: CameraRig) -> Optional[Track]:
    """Return the track a candidate near no track re-finds after a one-view spell, if any.

    A track that no two views see drifts in depth only: along the line of sight of the view
    that still sees it. A candidate whose torso lies within `reacquire_ray_distance` of that
    line (and within `max_reacquire_distance` of the track) is that person coming back.
    """
    limit = config.reacquire_ray_distance
    torso = [j for j in TORSO if candidate.visible[j]]
    if limit <= 0 or not torso:
        return None
    centre = candidate.joints[torso].mean(0)
    best, best_distance = None, limit
    for track in tracks:
        if track.seen_twice is None or track.seen_twice[TORSO].any():
            continue
        mine = track.mean[torso].mean(0)
        if np.linalg.norm(mine - centre) > config.max_reacquire_distance:
            continue
        eye = rig.cameras[track.best_view].center
        ray = (mine - eye) / max(np.linalg.norm(mine - eye), 1e-9)
        off = centre - eye
        distance = float(np.linalg.norm(off - (off @ ray) * ray))
        if distance < best_distance:
            best, best_distance = track, distance
    return best
