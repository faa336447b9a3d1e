# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Pose normalisation of the motion model (paper Eq. 2-5), batched in torch.

Eq. 2: x_hat = R (x - root), root = hip midpoint of the pose at t-1.
Eq. 3-4: R is the rotation about z by -theta, theta = atan2(y_rhip - y_lhip, x_rhip - x_lhip),
so the left-to-right hip vector of the t-1 pose points along +x (the paper's prose says the hips
align with y; its equations, which we follow, put them on x, and the body then faces +y).
Eq. 5: x = R^T x_hat + root.
"""
from typing import Tuple

import torch

from ..core.skeleton import LEFT_HIP, NUM_JOINTS, RIGHT_HIP


def _check(poses: torch.Tensor, name: str):
    if poses.dim() < 2 or poses.shape[-2:] != (NUM_JOINTS, 3):
        raise ValueError(f'{name} must be (..., {NUM_JOINTS}, 3), got {tuple(poses.shape)}')


def frame_of(reference: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor]:
    """Return (root (..., 3), rotation R (..., 3, 3)) of Eq. 2-4 for poses (..., 14, 3)."""
    _check(reference, 'reference poses')
    left, right = reference[..., LEFT_HIP, :], reference[..., RIGHT_HIP, :]
    root = 0.5 * (left + right)
    theta = torch.atan2(right[..., 1] - left[..., 1], right[..., 0] - left[..., 0])
    cos, sin = torch.cos(theta), torch.sin(theta)
    zero, one = torch.zeros_like(cos), torch.ones_like(cos)
    rotation = torch.stack((
        torch.stack((cos, sin, zero), -1),
        torch.stack((-sin, cos, zero), -1),
        torch.stack((zero, zero, one), -1)), -2)
    return root, rotation


def normalise(poses: torch.Tensor, root: torch.Tensor, rotation: torch.Tensor) -> torch.Tensor:
    """Eq. 2: map world poses (..., 14, 3) into the frame (root, rotation)."""
    _check(poses, 'poses')
    return (poses - root.unsqueeze(-2)) @ rotation.transpose(-1, -2)


def denormalise(poses: torch.Tensor, root: torch.Tensor,
                rotation: torch.Tensor) -> torch.Tensor:
    """Eq. 5: map normalised poses (..., 14, 3) back to world coordinates."""
    _check(poses, 'normalised poses')
    return poses @ rotation + root.unsqueeze(-2)
