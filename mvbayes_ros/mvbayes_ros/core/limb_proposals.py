# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Limb proposals: re-attach a weakly supported joint to where its own limb's PAF leads.

Detection proposals (`proposals`) trust a triangulated point only when three views agree on
it (two camera pairs): one pair's point is too often a chance match along an epipolar line.
But an arm is often seen by two views only (the body hides it from the others), and there the
filter keeps what one view says: on Shelf 300-600 the entering person's flagged arm joints
agreed with one view and lay 0.1-0.8 m off the others, while a point triangulated from two
views lay 0.15-0.4 m from them (the nearest point of 84 of 127 flagged joint-frames of its
first track came from one camera pair; proposals need two).

What tells a person's own two-view point from a chance match is the limb: the part affinity
field from the track's parent joint (shoulder for an elbow, elbow for a wrist) to the point.
A chance match fits the peaks of two views but the limb of at most one. So, per joint in tree
order (neck first), for every track whose limb to that joint is weakly supported (the limb's
PAF integral in its second-best view under `limb_proposal_paf`):

- every pairwise point of that joint at the track's limb length (its own, where learnt) from
  the track's parent joint is a candidate; its support is the PAF integral of that limb in its
  second-best view (two views must carry it), its rank the Eq. 7 term over all views;
- a candidate needs `limb_proposal_paf` support and `limb_proposal_margin` more than the
  track's current limb; it belongs to the track whose limb to it ranks best (a neighbour's
  own wrist is the neighbour's), and a track takes its best owned candidate;
- the joint's descendants move with it as a rigid chain unless they find a point of their own
  (searched from the moved parent): an arm comes back whole.

A fraction `limb_proposal_fraction` of the track's samples takes the proposed joints (plus
`joint_std` noise); the weights keep them only where all views support them.
"""
import numpy as np
import torch

from .initialisation import frame_peaks
from .proposals import insert_proposals, nearest_owned, PARENT, PARENT_LIMB
from .scoring import seen_twice
from .skeleton import LIMB_LENGTH_RANGE, LIMBS, NUM_JOINTS

# Children in an order in which every parent comes before its children (LIMBS' own order).
TREE_ORDER = [child for limb, (_, child) in enumerate(LIMBS) if PARENT_LIMB[child] == limb]


def limb_support(obs, anchors: torch.Tensor, ends: torch.Tensor, limb: int):
    """PAF support of segments anchors (T, 3) -> ends (T, K, 3) of one limb.

    Returns (second-best view's integral, sqrt of the sum of squared integrals over the
    present views), both (T, K): the first says whether two views carry the limb, the second
    ranks limbs as Eq. 7 does.
    """
    t, k, _ = ends.shape
    uv_a, _ = obs.project(anchors)                                   # (C, T, 2)
    uv_b, _ = obs.project(ends)                                      # (C, T, K, 2)
    uv_a = uv_a[:, :, None].expand(-1, t, k, 2).reshape(obs.num_cameras, t * k, 1, 2)
    uv_b = uv_b.reshape(obs.num_cameras, t * k, 1, 2)
    integral = torch.nan_to_num(obs.paf_integral(uv_a, uv_b, limbs=[limb])[..., 0], nan=0.0)
    second = obs.best_two_views(integral)[-1]
    rank = (integral.square() * obs.present_t[:, None]).sum(0).sqrt()
    return second.reshape(t, k), rank.reshape(t, k)


def propose_limbs(obs, samples: torch.Tensor, tracks, config, initialiser,
                  generator: torch.Generator, limb_bounds: np.ndarray = None) -> torch.Tensor:
    """Give a fraction of every track's samples the joints its own limbs' PAFs lead to.

    samples (T*N, J, 3), consecutive chunks of N per track; `initialiser` triangulates the
    full maps' peaks per camera pair; `limb_bounds` (T, L, 2): the tracks' limb lengths
    (None: the anatomical ranges). See the module docstring for the rule.
    """
    cfg = config
    n, t = cfg.num_samples, len(tracks)
    chosen_count = int(round(cfg.limb_proposal_fraction * n))
    if chosen_count == 0 or t == 0 or int(obs.present.sum()) < 2:
        return samples
    if limb_bounds is None:
        limb_bounds = np.broadcast_to(np.array(LIMB_LENGTH_RANGE), (t, len(LIMBS), 2))
    bounds = torch.as_tensor(np.array(limb_bounds, np.float32), dtype=samples.dtype,
                             device=samples.device)
    by_track = samples.reshape(t, n, NUM_JOINTS, 3)
    centres = by_track.mean(1)                                       # (T, J, 3)
    # Which joints hang on a weak limb now: only their types (and their descendants') need
    # points, and most frames need none.
    uv, _ = obs.project(centres)                                     # (C, T, J, 2)
    limbs = [PARENT_LIMB[child] for child in TREE_ORDER]
    integral = torch.nan_to_num(obs.paf_integral(uv[:, :, [PARENT[c] for c in TREE_ORDER]],
                                                 uv[:, :, TREE_ORDER], limbs=limbs), nan=0.0)
    weak = torch.zeros((t, NUM_JOINTS), dtype=torch.bool, device=samples.device)
    weak[:, TREE_ORDER] = obs.best_two_views(integral)[-1] < cfg.limb_proposal_paf
    if cfg.limb_proposal_unseen_only:
        weak &= ~seen_twice(obs, centres, cfg.seen_confidence)
    if not bool(weak.any()):
        return samples
    searched = weak.any(0).cpu().numpy()
    for child in TREE_ORDER:
        searched[child] |= searched[PARENT[child]]
    peaks = frame_peaks(obs, obs.conf, cfg.peak_threshold, cfg.max_peaks_per_map)
    peaks = peaks[np.isin(peaks[:, 1].astype(int), np.flatnonzero(searched))]
    points = initialiser.triangulate(peaks, obs.present)
    shift = torch.zeros_like(centres)                                # (T, J, 3)
    moved = torch.zeros((t, NUM_JOINTS), dtype=torch.bool, device=samples.device)
    for child in TREE_ORDER:
        parent, limb = PARENT[child], PARENT_LIMB[child]
        shift[:, child] = shift[:, parent]                           # the chain follows
        moved[:, child] = moved[:, parent]
        eligible = weak[:, child] | moved[:, parent]
        if not searched[child] or len(points[child]) == 0 or not bool(eligible.any()):
            continue
        anchors = centres[:, parent] + shift[:, parent]              # (T, 3)
        own = centres[:, child] + shift[:, parent]
        candidates = torch.as_tensor(points[child][:, :3], dtype=samples.dtype,
                                     device=samples.device)           # (K, 3)
        ends = torch.cat([own[:, None], candidates[None].expand(t, -1, -1)], 1)
        second, rank = limb_support(obs, anchors, ends, limb)        # (T, 1 + K)
        length = (candidates[None] - anchors[:, None]).norm(dim=-1)  # (T, K)
        fits = (length >= bounds[:, limb, :1]) & (length <= bounds[:, limb, 1:])
        supported = fits & (second[:, 1:] >= cfg.limb_proposal_paf)
        better = second[:, 1:] > second[:, :1] + cfg.limb_proposal_margin
        # Each point belongs to the track whose limb to it ranks best; a track whose limb is
        # strong (and whose parent stayed) competes for ownership but takes nothing.
        cost = torch.where(supported, -rank[:, 1:], torch.full_like(length, np.inf))
        allowed = better & eligible[:, None]
        best, ok = (torch.as_tensor(a, device=cost.device)
                    for a in nearest_owned(cost.cpu().numpy(), allowed.cpu().numpy()))
        if not bool(ok.any()):
            continue
        rows = ok.nonzero()[:, 0]
        shift[rows, child] = candidates[best[rows]] - centres[rows, child]
        moved[rows, child] = True
    if not bool(moved.any()):
        return samples
    chosen = torch.randperm(n, generator=generator, device=samples.device)[:chosen_count]
    noise = cfg.joint_std * torch.randn((chosen_count, NUM_JOINTS, 3), generator=generator,
                                        device=samples.device)
    proposed = insert_proposals(by_track, centres + shift, moved, chosen, noise)
    return proposed.reshape(t * n, NUM_JOINTS, 3)
