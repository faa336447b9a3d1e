# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Anatomical prior for joint refinement: limbs keep a plausible length.

Random-search refinement moves every joint on its own. Where a joint's evidence is weak (one
view, a false peak, another person's limb in a camera pair) nothing in the likelihood stops
it from wandering a metre away from its body, and the motion model then carries the broken
pose on. A soft penalty on limb lengths outside `skeleton.LIMB_LENGTH_RANGE` keeps candidates
anatomical and pulls a stretched limb back within a few frames. In a crowd the range alone
does not stop a joint from hopping onto a neighbour's same joint, where the neighbour's
peaks support it in every view: `exclusion_log_prior` keeps people's joints apart.
"""
import numpy as np
import torch

from .skeleton import LIMB_LENGTH_RANGE, LIMBS, NUM_JOINTS

_LIMB_ENDS = np.array(LIMBS)                            # (L, 2) joint indices
_LIMB_RANGE = np.array(LIMB_LENGTH_RANGE)               # (L, 2) min, max metres


class LimbLengthPrior:
    """Log prior of moving each joint of each sample by each candidate offset."""

    def __init__(self, tolerance: float, device='cpu'):
        """Set up the limb tables; `tolerance` (m) is the std of the length excess."""
        if not tolerance > 0:
            raise ValueError('LimbLengthPrior tolerance must be > 0')
        self.tolerance = float(tolerance)
        self.device = torch.device(device)
        self.ends = torch.as_tensor(np.array(LIMBS), device=self.device)     # (L, 2)
        bounds = np.array(LIMB_LENGTH_RANGE, np.float32)
        self.low = torch.as_tensor(bounds[:, 0], device=self.device)[:, None, None]
        self.high = torch.as_tensor(bounds[:, 1], device=self.device)[:, None, None]
        self.joint_terms = torch.as_tensor(limb_end_terms(), device=self.device)

    def log_prior(self, samples: torch.Tensor, offsets: torch.Tensor,
                  bounds: torch.Tensor = None) -> torch.Tensor:
        """Return the log prior (S, J, M) of each move: samples (S, J, 3), offsets (M, J, 3).

        `bounds` (L, 2) replaces the anatomical ranges with a body's own (min, max) lengths.

        Per limb (a, b), moving a by o gives |d + o|^2 = |d|^2 + 2 o.d + |o|^2 with d = a - b
        (moving b by o: o -> -o), measured to the other end's current position: one batched
        product for all limbs and both ends, without forming the candidates.
        """
        a, b = self.ends[:, 0], self.ends[:, 1]
        m = offsets.shape[0]
        d = (samples[:, a] - samples[:, b]).transpose(0, 1)                  # (L, S, 3)
        # Both ends at once: moving b by o is moving a by -o.
        moves = torch.cat([offsets[:, a], -offsets[:, b]]).permute(1, 2, 0)  # (L, 3, 2M)
        squared = torch.baddbmm(d.square().sum(-1, keepdim=True), d, moves, alpha=2.0)
        squared += moves.square().sum(1, keepdim=True)
        length = squared.clamp_min_(0.0).sqrt_()                             # (L, S, 2M)
        low, high = (self.low, self.high) if bounds is None else \
            (bounds[:, 0, None, None], bounds[:, 1, None, None])
        # The excess beyond [low, high] with its sign flipped (squared next): one clamp and
        # one subtraction instead of two of each; maximum/minimum is the clamp, 4x faster
        # than clamp with tensor bounds on the CPU.
        excess = torch.minimum(torch.maximum(length, low), high).sub_(length)
        penalty = excess.div_(self.tolerance).square_().mul_(-0.5)
        return self._per_joint(penalty, m)

    def _per_joint(self, penalty: torch.Tensor, m: int) -> torch.Tensor:
        """Sum the limb ends' penalties (L, S, 2M) onto their joints -> (S, J, M).

        Each joint adds its limbs' terms in a fixed order (the `a` ends in limb order, then
        the `b` ends), by a few row gathers and adds over a zero-padded (S, 2L + 1, M) copy,
        instead of an index_add_ (a scatter on the CPU, several times slower).
        """
        num_limbs, s = penalty.shape[0], penalty.shape[1]
        rows = torch.zeros((s, 2 * num_limbs + 1, m), device=penalty.device)
        # Row 2l: limb l's `a` end, row 2l + 1: its `b` end, the last row: zero padding.
        rows[:, :2 * num_limbs].view(s, num_limbs, 2, m).copy_(
            penalty.view(num_limbs, s, 2, m).transpose(0, 1))
        terms = self.joint_terms
        out = rows.index_select(1, terms[:, 0])
        for k in range(1, terms.shape[1]):
            out += rows.index_select(1, terms[:, k])
        return out                                                           # (S, J, M)


def limb_end_terms() -> np.ndarray:
    """(J, D) rows of LimbLengthPrior's (S, 2L + 1, M) penalty copy that add onto each joint.

    Row 2l is limb l's first end, 2l + 1 its second, 2L zero (padding). A joint lists the
    limbs it starts in limb order, then those it ends: the order in which the terms add.
    """
    terms = [[2 * limb for limb, (a, _) in enumerate(LIMBS) if a == joint] +
             [2 * limb + 1 for limb, (_, b) in enumerate(LIMBS) if b == joint]
             for joint in range(NUM_JOINTS)]
    width = max(len(t) for t in terms)
    return np.array([t + [2 * len(LIMBS)] * (width - len(t)) for t in terms], np.int64)


class OwnLimbLengths:
    """A track's own limb lengths, learnt from the frames in which two views saw both ends.

    A person's limbs keep their length, and a track knows it after a few well-seen frames.
    Refinement then holds a joint that one view sees at that length from its neighbour,
    which fixes its depth along the line of sight (up to a front-back mirror the motion
    model settles), where the anatomical range alone leaves it free by 10-30 cm.
    """

    def __init__(self, min_frames: int = 3, outlier: float = 0.1):
        self.min_frames = min_frames
        self.outlier = outlier
        self.total = np.zeros(len(LIMBS))
        self.count = np.zeros(len(LIMBS), int)

    def update(self, joints: np.ndarray, seen: np.ndarray):
        """Add the lengths of a pose's (J, 3) limbs whose ends are both `seen` (J,) bool."""
        ends = _LIMB_ENDS
        length = np.linalg.norm(joints[ends[:, 0]] - joints[ends[:, 1]], axis=-1)
        usable = seen[ends[:, 0]] & seen[ends[:, 1]] & \
            (length >= _LIMB_RANGE[:, 0]) & (length <= _LIMB_RANGE[:, 1])
        known = self.count >= self.min_frames
        # A wrong joint (a neighbour's, a false peak) must not teach a wrong length.
        usable &= ~known | (np.abs(length - self.mean()) <= self.outlier)
        self.total[usable] += length[usable]
        self.count[usable] += 1

    def mean(self) -> np.ndarray:
        """(L,) mean lengths; NaN where fewer than one frame counted."""
        with np.errstate(invalid='ignore', divide='ignore'):
            return self.total / self.count

    def bounds(self, margin: float) -> np.ndarray:
        """(L, 2) (min, max) lengths: own length +- margin where known, else the range."""
        bounds = _LIMB_RANGE.astype(np.float32)
        known = self.count >= self.min_frames
        mean = self.mean()
        bounds[known, 0] = np.maximum(bounds[known, 0], mean[known] - margin)
        bounds[known, 1] = np.minimum(bounds[known, 1], mean[known] + margin)
        return bounds


def exclusion_log_prior(samples: torch.Tensor, offsets: torch.Tensor, others: torch.Tensor,
                        radius: float, tolerance: float = 0.03, reach: float = 0.5
                        ) -> torch.Tensor:
    """Return the log prior (S, J, M) against moving a joint onto another person's same joint.

    samples (S, J, 3) of one track, offsets (M, J, 3), others (T, J, 3): the other tracks'
    current joints. In a crowd, a weakly supported joint (or a whole torso) hops onto a
    neighbour: there the neighbour's own peaks support it in every view. Two people's
    same-type joints are rarely closer than `radius`; inside it the penalty grows with std
    `tolerance`. Only the nearest other track per joint counts, and none further than
    `reach` beyond the radius from this track's mean joint (its samples cannot get there).
    """
    penalty = exclusion_penalty(samples, offsets, others, radius, tolerance, reach)
    if penalty is None:
        return torch.zeros((samples.shape[0], samples.shape[1], offsets.shape[0]),
                           device=samples.device)
    joints, inside = penalty
    out = torch.zeros((samples.shape[0], samples.shape[1], offsets.shape[0]),
                      device=samples.device)
    out[:, joints] = inside.transpose(0, 1)
    return out


def exclusion_penalty(samples: torch.Tensor, offsets: torch.Tensor, others: torch.Tensor,
                      radius: float, tolerance: float = 0.03, reach: float = 0.5):
    """Return what exclusion_log_prior is non-zero on: (joints (K,), log prior (K, S, M)).

    None when no candidate comes within `radius` of a neighbour's joint (the usual case
    when people stand apart): then the prior is zero everywhere and costs one distance pass.
    """
    if len(others) == 0:
        return None
    centre = samples.mean(0)                                                # (J, 3)
    gap = (others - centre[None]).norm(dim=-1)                              # (T, J)
    nearest = gap.argmin(0)                                                 # (J,)
    joints = torch.nonzero(gap.min(0).values < radius + reach).flatten()
    if len(joints) == 0:
        return None
    neighbour = others[nearest[joints], joints]                             # (K, 3)
    diff = (samples[:, joints] - neighbour[None]).transpose(0, 1)           # (K, S, 3)
    moves = offsets[:, joints].permute(1, 2, 0)                             # (K, 3, M)
    squared = (diff.square().sum(-1)[..., None] + 2.0 * torch.bmm(diff, moves)
               + moves.square().sum(1)[:, None, :]).clamp_min(0.0)          # (K, S, M)
    # Conservative in the squared distance (round-off of sqrt): nothing inside, all zero.
    if not bool((squared < radius * radius * (1.0 + 1e-4)).any()):
        return None
    inside = (radius - squared.sqrt()).clamp_min(0.0)
    return joints, -0.5 * (inside / tolerance).square()
