# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Proposals from one camera pair, checked against the track's own limb length.

A triangulated proposal needs two camera pairs (three views, `proposal_min_pairs`): one
pair's point is too often a chance match along the epipolar line. With three cameras that
means a joint one view misses (an occlusion, a missed detection) gets no triangulated
proposal at all, and a wrist the search lost stays lost while two views see it. A track
that knows its own limb lengths has a second check: its parent joint lies at a known
distance from the true point, and a chance match along an epipolar line rarely does. So a
point that only one pair triangulated may propose a joint when it is within
`proposal_radius` of it and within `pair_proposal_limb_tolerance` of the track's own limb
length from the parent joint (only where that length is known).
"""
from typing import List, Sequence

import numpy as np

from .skeleton import NUM_JOINTS


def own_lengths(tracks: Sequence) -> np.ndarray:
    """(T, L) each track's learnt limb lengths, NaN where not known yet."""
    return np.stack([np.where(tr.limbs.count >= tr.limbs.min_frames, tr.limbs.mean(), np.nan)
                     for tr in tracks])


def assign_pair_points(centres: np.ndarray, points_per_joint: List[np.ndarray],
                       lengths: np.ndarray, radius: float, tolerance: float,
                       parent: Sequence[int], parent_limb: Sequence[int], nearest_owned):
    """Pick at most one single-pair point per track and joint.

    centres (T, J, 3) the tracks' joints; points_per_joint: J arrays (K_j, >= 3);
    lengths (T, L) own limb lengths (NaN: unknown); `parent`, `parent_limb` the skeleton
    tree; `nearest_owned(cost)` picks each track's nearest owned point (proposals).
    Returns (T, J, 3) targets and a (T, J) found mask.
    """
    t = centres.shape[0]
    targets = np.zeros((t, NUM_JOINTS, 3), np.float32)
    found = np.zeros((t, NUM_JOINTS), bool)
    if t == 0:
        return targets, found
    for joint, points in enumerate(points_per_joint):
        up = parent[joint]
        if len(points) == 0 or up < 0:
            continue
        cost = np.linalg.norm(centres[:, None, joint] - points[None, :, :3], axis=-1)  # (T, K)
        reach = np.linalg.norm(centres[:, None, up] - points[None, :, :3], axis=-1)
        length = lengths[:, parent_limb[joint], None]                               # (T, 1)
        with np.errstate(invalid='ignore'):
            fits = np.abs(reach - length) <= tolerance                # NaN length: False
        cost[~((cost < radius) & fits)] = np.inf
        best, ok = nearest_owned(cost)
        targets[ok, joint] = points[best[ok], :3]
        found[ok, joint] = True
    return targets, found
