# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Damp the motion forecast along the line of sight where only one view sees a body.

Where one camera alone sees a track (or a joint), the depth along that camera's line of
sight is not observed: refinement and proposals move joints across the ray but nothing pulls
them back along it. A forecast that extrapolates a walk in depth (the GRU does) then slides
the body along the ray unchecked (issue 20 item 3: Shelf's young track from 433; issue 21
item 3: miscalibrated_three's one-view joints off 10-15 cm along the ray, 2-4 cm across).
Here the predicted displacement's component along that ray is scaled by
`one_view_forecast_depth` (1: off); the sideways part, which the view checks, stays.
"""
from typing import List, Optional

import numpy as np
import torch

from .cameras import CameraRig
from .track import Track
from .tracker_config import TrackerConfig

SCOPES = ('track', 'joints', 'no_floor')


def unobserved_depth_mask(tracks: List[Track], scope: str,
                          floor_frames: int = 0) -> Optional[np.ndarray]:
    """(T, J) bool: the joints whose forecast depth one view cannot check, or None if none.

    scope 'track': every joint of a track that no two views see at the torso (coasting);
    'joints': every joint two views did not see last frame; 'no_floor': every joint of a
    coasting track with fewer than `floor_frames` frames of floor height (floor depth cannot
    hold it).
    """
    rows = []
    for track in tracks:
        if track.seen_twice is None:
            rows.append(None)
        elif scope in ('track', 'no_floor'):
            held = scope == 'no_floor' and track.floor_frames >= floor_frames
            rows.append(np.full(track.seen_twice.shape, track.coasting() and not held))
        else:
            rows.append(~track.seen_twice)
    if all(r is None or not r.any() for r in rows):
        return None
    size = next(r.shape[0] for r in rows if r is not None)
    return np.stack([np.zeros(size, bool) if r is None else r for r in rows])


def damp_forecast_depth(before: torch.Tensor, after: torch.Tensor, tracks: List[Track],
                        config: TrackerConfig, rig: CameraRig) -> torch.Tensor:
    """Scale the depth part of each sample's forecast step along its track's best view.

    before, after (T*N, J, 3): samples before and after the forecast, N per track. The line
    of sight runs from the track's `best_view` camera (the one that sees its torso best)
    through the joint's position before the forecast.
    """
    scale = config.one_view_forecast_depth
    if scale >= 1.0 or not tracks:
        return after
    mask = unobserved_depth_mask(tracks, config.one_view_forecast_scope, config.floor_frames)
    if mask is None:
        return after
    n = config.num_samples
    eyes = torch.as_tensor(np.stack([rig.cameras[t.best_view].center for t in tracks]),
                           dtype=before.dtype, device=before.device)              # (T, 3)
    damped = torch.as_tensor(mask, device=before.device)                         # (T, J)
    by_before = before.reshape(len(tracks), n, *before.shape[1:])
    step = after.reshape(by_before.shape) - by_before                            # (T, N, J, 3)
    sight = by_before - eyes[:, None, None]
    sight = sight / sight.norm(dim=-1, keepdim=True).clamp_min(1e-9)
    along = (step * sight).sum(-1, keepdim=True) * sight
    cut = (1.0 - scale) * along * damped[:, None, :, None]
    return (by_before + step - cut).reshape(after.shape)
