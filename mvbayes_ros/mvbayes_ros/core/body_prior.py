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


class LimbLengthPrior:
    """Log prior of moving each joint of each sample by each candidate offset."""

    def __init__(self, tolerance: float, device='cpu'):
        """Set up the neighbour tables; `tolerance` (m) is the std of the length excess."""
        if not tolerance > 0:
            raise ValueError('LimbLengthPrior tolerance must be > 0')
        self.tolerance = float(tolerance)
        neighbours = [[] for _ in range(NUM_JOINTS)]
        for (a, b), (lo, hi) in zip(LIMBS, LIMB_LENGTH_RANGE):
            neighbours[a].append((b, lo, hi))
            neighbours[b].append((a, lo, hi))
        degree = max(len(n) for n in neighbours)
        index = np.zeros((NUM_JOINTS, degree), np.int64)
        bounds = np.zeros((NUM_JOINTS, degree, 2), np.float32)
        used = np.zeros((NUM_JOINTS, degree), bool)
        for joint, row in enumerate(neighbours):
            for slot, (other, lo, hi) in enumerate(row):
                index[joint, slot] = other
                bounds[joint, slot], used[joint, slot] = (lo, hi), True
        self.device = torch.device(device)
        self.index = torch.as_tensor(index, device=self.device)          # (J, D)
        self.low = torch.as_tensor(bounds[..., 0], device=self.device)   # (J, D)
        self.high = torch.as_tensor(bounds[..., 1], device=self.device)
        self.used = torch.as_tensor(used, device=self.device)

    def log_prior(self, samples: torch.Tensor, offsets: torch.Tensor) -> torch.Tensor:
        """Return the log prior (S, J, M) of each move: samples (S, J, 3), offsets (M, J, 3).

        Limb lengths are measured to the neighbours' current positions:
        |a + o - b|^2 = |a - b|^2 + 2 o.(a - b) + |o|^2, without forming the candidates.
        """
        diff = samples[:, :, None, :] - samples[:, self.index]              # (S, J, D, 3)
        base = diff.square().sum(-1)                                        # (S, J, D)
        cross = torch.einsum('sjdc,mjc->sjdm', diff, offsets)               # (S, J, D, M)
        step = offsets.square().sum(-1).T                                   # (J, M)
        length = (base[..., None] + 2.0 * cross + step[None, :, None]).clamp_min(0.0).sqrt()
        excess = (length - self.high[None, :, :, None]).clamp_min(0.0) + \
            (self.low[None, :, :, None] - length).clamp_min(0.0)
        excess = excess * self.used[None, :, :, None]
        return -0.5 * (excess / self.tolerance).square().sum(2)             # (S, J, M)


def exclusion_log_prior(samples: torch.Tensor, offsets: torch.Tensor, others: torch.Tensor,
                        radius: float, tolerance: float = 0.03) -> torch.Tensor:
    """Return the log prior (S, J, M) against moving a joint onto another person's same joint.

    samples (S, J, 3) of one track, offsets (M, J, 3), others (T, J, 3): the other tracks'
    current joints. In a crowd, a weakly supported joint (or a whole torso) hops onto a
    neighbour: there the neighbour's own peaks support it in every view. Two people's
    same-type joints are rarely closer than `radius`; inside it the penalty grows with std
    `tolerance`.
    """
    if len(others) == 0:
        return torch.zeros((samples.shape[0], samples.shape[1], offsets.shape[0]),
                           device=samples.device)
    diff = samples[:, None] - others[None]                                  # (S, T, J, 3)
    base = diff.square().sum(-1)                                            # (S, T, J)
    cross = torch.einsum('stjc,mjc->stjm', diff, offsets)                   # (S, T, J, M)
    step = offsets.square().sum(-1).T                                       # (J, M)
    distance = (base[..., None] + 2.0 * cross + step[None, None]).clamp_min(0.0).sqrt()
    inside = (radius - distance).clamp_min(0.0)
    return -0.5 * (inside / tolerance).square().sum(1)                      # (S, J, M)
