# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Joint refinement by random search (Sec. 3.2), with the priors on its moves.

Every joint of every sample tries M Gaussian offsets and keeps the one with the highest
product of (confidence + eps) over the sample's camera pair, or stays where it is. Beyond
the paper (docs/tracker.md), a fifth of the offsets are wide (fast limbs), and each
candidate's score adds log priors: on the move itself, on limb lengths (the anatomical
range, or the track's own lengths) and against another track's same joint.

The offsets are common random numbers: one set per joint and frame, shared by all samples,
which makes every candidate's projection an addition of two precomputed projections instead
of a full camera transform (about 4x cheaper on the CPU). Lens distortion is not linear, so
rigs with distortion take the slower path that projects every candidate.
"""
from typing import List, Optional

import numpy as np
import torch

from .body_prior import exclusion_penalty, LimbLengthPrior
from .line_of_sight import depth_log_prior
from .observation import FrameObservation
from .skeleton import NUM_JOINTS
from .track import Track
from .tracker_config import TrackerConfig


def limb_bounds(tracks: List[Track], margin: float) -> Optional[np.ndarray]:
    """(T, L, 2) limb length bounds per track (own lengths where known), or None (off)."""
    if margin <= 0:
        return None
    return np.stack([track.limbs.bounds(margin) for track in tracks])


class JointRefinement:
    """The random search of Sec. 3.2 and its priors, for every sample of every track."""

    def __init__(self, config: TrackerConfig, device, generator: torch.Generator):
        """Set up the priors; `generator` draws the offsets (the tracker's own)."""
        self.config = config
        self.device = torch.device(device)
        self.generator = generator
        self.limb_prior = LimbLengthPrior(config.limb_length_tolerance, self.device) \
            if config.limb_length_tolerance > 0 else None

    def offsets(self) -> torch.Tensor:
        """Draw the frame's (M + 1, J, 3) offsets: row 0 stays, the last ones are wide."""
        cfg = self.config
        offsets = torch.randn((cfg.refine_samples + 1, NUM_JOINTS, 3), generator=self.generator,
                              device=self.device)
        wide = int(round(cfg.refine_wide_fraction * cfg.refine_samples))
        scale = torch.full((cfg.refine_samples + 1, 1, 1), cfg.joint_std, device=self.device)
        scale[len(scale) - wide:] = cfg.joint_std_wide
        offsets = offsets * scale
        offsets[0] = 0.0                                            # candidate 0: no move
        return offsets

    def settled_rows(self) -> Optional[torch.Tensor]:
        """Rows of offsets() a settled track tries (refine_samples_settled), None when off.

        Row 0 (no move), then the first narrow and the last wide rows, in the proportion of
        the full set: the same random numbers, fewer of them.
        """
        cfg = self.config
        settled = cfg.refine_samples_settled
        if settled <= 0 or settled >= cfg.refine_samples:
            return None
        wide = int(round(cfg.refine_wide_fraction * cfg.refine_samples))
        wide_settled = min(wide, int(round(cfg.refine_wide_fraction * settled)))
        narrow = settled - wide_settled
        rows = list(range(narrow + 1)) + \
            list(range(cfg.refine_samples + 1 - wide_settled, cfg.refine_samples + 1))
        return torch.as_tensor(rows, device=self.device)

    def refine(self, obs: FrameObservation, samples: torch.Tensor,
               group_of_sample: torch.Tensor, limb_bounds: np.ndarray = None,
               settled: np.ndarray = None, depth_axes: torch.Tensor = None) -> torch.Tensor:
        """Return the refined samples (S, J, 3); consecutive chunks of N are one track each.

        `group_of_sample` (S,): the camera pair (index into obs.groups) scoring each sample;
        `limb_bounds` (T, L, 2) gives track k // num_samples's own limb lengths to the limb
        prior (None: the anatomical ranges); `settled` (T,) bool marks the tracks that try
        only `settled_rows` (None: none does); `depth_axes` (T, J, 3) the lines of sight along
        which moves take `refine_depth_prior_std` (line_of_sight; None: none).
        """
        cfg = self.config
        if limb_bounds is not None:
            limb_bounds = torch.as_tensor(limb_bounds, device=self.device)
        s = samples.shape[0]
        offsets = self.offsets()
        pairs = obs.groups[group_of_sample]
        n = cfg.num_samples
        joint = torch.arange(NUM_JOINTS, device=self.device)[None]
        # Log prior of each move, (J, M): shared by all samples (common random numbers).
        move_prior = -0.5 * offsets.square().sum(-1).T / cfg.refine_prior_std ** 2 \
            if cfg.refine_prior_std > 0 else None
        # Chunk k // n holds one track's samples; the exclusion prior needs where every
        # track's joints are before refinement (callers may also refine bare samples).
        centres = samples.reshape(-1, n, NUM_JOINTS, 3).mean(1) \
            if cfg.exclusion_radius > 0 and s > n else None

        rows = self.settled_rows() if settled is not None and np.any(settled) else None
        lookups = {}

        def chunk_best(k):
            few = rows is not None and bool(settled[k // n])
            offs = offsets[rows] if few else offsets
            prior = None if move_prior is None else (move_prior[:, rows] if few else move_prior)
            chunk_pairs = pairs[k:k + n]
            # Every track has the same pair pattern: one prepared lookup serves them all.
            key = (few, chunk_pairs.numpy().tobytes() if chunk_pairs.device.type == 'cpu'
                   else k)
            if key not in lookups:
                lookups[key] = pair_lookup(obs, offs, chunk_pairs, cfg.eps)
            score = lookups[key](samples[k:k + n])
            if self.limb_prior is not None:
                bounds = None if limb_bounds is None else limb_bounds[k // n]
                score += self.limb_prior.log_prior(samples[k:k + n], offs, bounds)
            if centres is not None:
                others = torch.cat([centres[:k // n], centres[k // n + 1:]])
                penalty = exclusion_penalty(samples[k:k + n], offs, others,
                                            cfg.exclusion_radius, cfg.exclusion_tolerance,
                                            cfg.exclusion_reach)
                if penalty is not None:
                    joints, inside = penalty
                    score[:, joints] += inside.transpose(0, 1)
            if prior is not None:
                score += prior
            if depth_axes is not None:
                score += depth_log_prior(offs, depth_axes[k // n], cfg.refine_depth_prior_std,
                                         cfg.refine_prior_std)
            return offs[score.argmax(2), joint]                    # (n, J, 3)

        return samples + torch.cat([chunk_best(k) for k in range(0, s, n)])


def pair_log_confidence(obs: FrameObservation, samples, offsets, pairs, eps: float):
    """Sum over each sample's camera pair of log(confidence + eps) at samples + offsets.

    samples (S, J, 3), offsets (M, J, 3), pairs (S, 2) -> (S, J, M). The maps'
    log(confidence + eps) is the frame's cached one, whose eps is the observation's (the
    tracker's `eps`). See `PairLookup`, which refinement prepares once for all tracks.
    """
    return pair_lookup(obs, offsets, pairs, eps)(samples)


def pair_lookup(obs: FrameObservation, offsets, pairs, eps: float):
    """Return a function samples (S, J, 3) -> (S, J, M), as pair_log_confidence computes."""
    if obs.rig.has_distortion:
        return lambda samples: pair_log_confidence_distorted(obs, samples, offsets, pairs, eps)
    return PairLookup(obs, offsets, pairs)


class PairLookup:
    """Score candidates samples + offsets in each sample's camera pair (no lens distortion).

    Samples are regrouped per camera so that one grid_sample call over the (camera x joint)
    planes serves every lookup; each camera sees the samples of the pairs it belongs to.
    What depends only on the offsets and the pairs (the slot layout, the offsets'
    projections) is computed once and serves every chunk of samples with the same pairs
    (every track: each gets the same pair pattern). Coordinates are kept planar (x, y, z as
    separate tensors), which the CPU handles much faster than a trailing axis of 3.
    """

    def __init__(self, obs: FrameObservation, offsets: torch.Tensor, pairs: torch.Tensor):
        """Prepare the lookups of candidates `offsets` (M, J, 3) for samples in `pairs` (S, 2)."""
        self.obs = obs
        c, m, j = obs.num_cameras, offsets.shape[0], offsets.shape[1]
        self.slots, used = slots_per_camera(pairs, c)            # (C, L) each
        self.to_grid = obs.grid_projection()                      # (C, 3, 4)
        step = torch.matmul(offsets.reshape(1, m * j, 3), self.to_grid[:, :, :3].transpose(1, 2))
        # (3, C, J, 1, M), contiguous: the per-call additions then run on unit strides.
        self.step = step.reshape(c, m, j, 3).permute(3, 0, 2, 1)[:, :, :, None].contiguous()
        # Row of the grid_sample output, (camera * J + joint) * L + slot, that holds each
        # sample's joint in its pair's first and second camera.
        longest = self.slots.shape[1]
        rank = torch.full((c, pairs.shape[0]), -1, dtype=torch.long, device=pairs.device)
        rank[torch.arange(c, device=pairs.device)[:, None].expand_as(self.slots)[used],
             self.slots[used]] = torch.nonzero(used)[:, 1]
        rows = torch.arange(pairs.shape[0], device=pairs.device)
        joint = torch.arange(j, device=pairs.device)
        self.first = ((pairs[:, 0, None] * j + joint) * longest + rank[pairs[:, 0], rows, None])
        self.second = ((pairs[:, 1, None] * j + joint) * longest + rank[pairs[:, 1], rows, None])
        self.distinct = pairs[:, 1] != pairs[:, 0]               # a singleton counts once
        self.all_distinct = bool(self.distinct.all())
        self.shape = (pairs.shape[0], j, m)

    def __call__(self, samples: torch.Tensor) -> torch.Tensor:
        """(S, J, 3) samples -> (S, J, M) summed log(confidence + eps) over the pair."""
        obs, slots, step = self.obs, self.slots, self.step
        s, j, _ = samples.shape
        c, longest = slots.shape
        m = step.shape[-1]
        to_grid = self.to_grid
        # Homogeneous grid coordinates: G K [R | t] applied to sample and offset separately.
        base = torch.matmul(samples.reshape(1, s * j, 3), to_grid[:, :, :3].transpose(1, 2))
        base = (base + to_grid[:, None, :, 3]).reshape(c, s, j, 3)
        base = torch.gather(base, 1, slots[:, :, None, None].expand(-1, -1, j, 3))
        base = base.permute(3, 0, 2, 1).contiguous()[..., None]  # (3, C, J, L, 1)
        inv_z = torch.add(base[2], step[2]).reciprocal_()       # (C, J, L, M)
        # x and y summed on unit strides, then scaled straight into grid_sample's
        # interleaved layout (no stack): a third cheaper than adding into the layout.
        grid = torch.empty((c, j, longest, m, 2), device=samples.device)
        torch.mul(torch.add(base[0], step[0]), inv_z, out=grid[..., 0])
        torch.mul(torch.add(base[1], step[1]), inv_z, out=grid[..., 1])
        values = torch.nn.functional.grid_sample(
            obs.log_conf().reshape(c * j, 1, obs.height, obs.width),
            grid.reshape(c * j, 1, longest * m, 2), mode='bilinear', padding_mode='border',
            align_corners=True).reshape(c * j * longest, m)
        # Each sample reads its two rows (padding slots are never read); joints behind a
        # camera add nothing.
        behind = (base[2, ..., 0] <= 1e-6).reshape(-1)
        first = values.index_select(0, self.first.reshape(-1)).reshape(self.shape)
        if behind.any():
            first.masked_fill_(behind[self.first][..., None], 0.0)
        second = values.index_select(0, self.second.reshape(-1)).reshape(self.shape)
        if behind.any():
            second.masked_fill_(behind[self.second][..., None], 0.0)
        if not self.all_distinct:
            second.masked_fill_(~self.distinct[:, None, None], 0.0)
        return first.add_(second)


def pair_log_confidence_distorted(obs: FrameObservation, samples, offsets, pairs, eps: float):
    """Compute what pair_log_confidence does, for cameras with lens distortion.

    Distortion is not linear, so every candidate is projected in full (to every camera,
    then the pair's two are picked): slower, for rigs that need it.
    """
    s, j, _ = samples.shape
    m = offsets.shape[0]
    points = (samples[:, None] + offsets[None]).reshape(s * m, j, 3)
    log_conf = torch.log(obs.points_joint_confidence(points) + eps)
    log_conf = log_conf.reshape(obs.num_cameras, s, m, j)
    rows = torch.arange(s, device=samples.device)
    score = log_conf[pairs[:, 0], rows]
    second = log_conf[pairs[:, 1], rows] * (pairs[:, 1] != pairs[:, 0])[:, None, None]
    return (score + second).transpose(1, 2)                     # (S, J, M)


def slots_per_camera(pairs: torch.Tensor, num_cameras: int):
    """Lay out which samples each camera serves: (C, L) sample indices and a (C, L) used mask.

    Camera c serves every sample whose pair contains it; rows are padded with sample 0.
    """
    s = pairs.shape[0]
    sample_ids = torch.arange(s, device=pairs.device).repeat(2)
    cameras = torch.cat([pairs[:, 0], pairs[:, 1]])
    distinct = torch.cat([torch.ones(s, dtype=torch.bool, device=pairs.device),
                          pairs[:, 1] != pairs[:, 0]])   # a singleton group counts once
    sample_ids, cameras = sample_ids[distinct], cameras[distinct]
    order = torch.argsort(cameras, stable=True)
    sample_ids, cameras = sample_ids[order], cameras[order]
    per_camera = torch.bincount(cameras, minlength=num_cameras)
    rank = torch.arange(len(cameras), device=pairs.device) - \
        (torch.cumsum(per_camera, 0) - per_camera)[cameras]
    longest = int(per_camera.max())
    slots = torch.zeros((num_cameras, longest), dtype=torch.long, device=pairs.device)
    used = torch.zeros((num_cameras, longest), dtype=torch.bool, device=pairs.device)
    slots[cameras, rank] = sample_ids
    used[cameras, rank] = True
    return slots, used
