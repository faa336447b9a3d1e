# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Pose generator g: spawns the samples of a new track from one incomplete pose (Sec. 3.3).

Input: the 14 joints centred on the mean of the visible joints (missing joints zeroed) plus the
14 visibility flags (56 numbers). Three hidden fully connected layers with ReLU and Monte-Carlo
dropout (active at inference), then a linear layer to 42. The output is a residual to the
centred input (zero for missing joints), so visible joints stay near their observation and
missing ones are filled in; repeated forward passes with fresh dropout masks give the spread of
the track's initial samples.

Unlike the authors' network (2048 units, no rotation handling) the centred input is first
turned about z so that the left-to-right hip vector (or, with a hip missing, the shoulder
vector) points along +x, as in Eq. 3-4, and the output is turned back. A small network then
does not have to learn rotation equivariance; training still applies random yaws.
"""
from typing import Dict, Optional, Sequence

import numpy as np
import torch
from torch import nn
import torch.nn.functional as F

from .layers import mc_dropout
from ..core.skeleton import JOINT_INDEX, LEFT_HIP, NUM_JOINTS, RIGHT_HIP

POSE_DIM = NUM_JOINTS * 3
LEFT_SHOULDER = JOINT_INDEX['left_shoulder']
RIGHT_SHOULDER = JOINT_INDEX['right_shoulder']


class PoseGeneratorNet(nn.Module):
    """56 -> width -> width -> width -> 42 with MC dropout after every hidden layer."""

    def __init__(self, width: int = 256, dropout: float = 0.5):
        """Build the network with `width` units in each of the three hidden layers."""
        super().__init__()
        if width < 1 or not 0.0 <= dropout < 1.0:
            raise ValueError(f'need width >= 1 and 0 <= dropout < 1, got {width}, {dropout}')
        self.width = width
        self.dropout = dropout
        self.hidden = nn.ModuleList([nn.Linear(NUM_JOINTS * 4, width), nn.Linear(width, width),
                                     nn.Linear(width, width)])
        self.output = nn.Linear(width, POSE_DIM)
        nn.init.zeros_(self.output.bias)
        nn.init.normal_(self.output.weight, std=1e-3)

    @property
    def hparams(self) -> Dict:
        """Architecture hyper-parameters (saved with the weights)."""
        return {'width': self.width, 'dropout': self.dropout}

    def forward(self, poses: torch.Tensor, visible: torch.Tensor,
                generator: Optional[torch.Generator] = None, stochastic: bool = True):
        """Complete (B, 14, 3) poses with (B, 14) bool visibility; returns (B, 14, 3)."""
        flags = visible.to(poses.dtype).unsqueeze(-1)
        count = flags.sum(1, keepdim=True)
        if bool((count == 0).any()):
            raise ValueError('the pose generator needs at least one visible joint per pose')
        centre = (poses * flags).sum(1, keepdim=True) / count
        centred = torch.where(flags > 0, poses - centre, torch.zeros_like(poses))
        rotation = heading_rotation(centred, visible)
        centred = centred @ rotation.transpose(-1, -2)
        x = torch.cat((centred.flatten(1), flags.flatten(1)), 1)
        for layer in self.hidden:
            x = mc_dropout(F.relu(layer(x)), self.dropout, generator, stochastic)
        completed = centred + self.output(x).view(-1, NUM_JOINTS, 3)
        return completed @ rotation + centre

    def completion_loss(self, poses: torch.Tensor, max_missing: int, input_noise: float,
                        generator: Optional[torch.Generator] = None, huber_delta: float = 0.02):
        """Huber loss of completing poses with 0..max_missing random joints removed."""
        visible = random_visibility(poses.shape[0], max_missing, generator)
        noisy = poses + input_noise * torch.randn(poses.shape, generator=generator)
        return F.huber_loss(self(noisy, visible, generator), poses, delta=huber_delta)


def heading_rotation(poses: torch.Tensor, visible: torch.Tensor) -> torch.Tensor:
    """Rotations (B, 3, 3) about z putting the hip (else shoulder) vector of poses on +x.

    Identity where neither pair is fully visible.
    """
    visible = visible.bool()
    hips = poses[:, RIGHT_HIP] - poses[:, LEFT_HIP]
    shoulders = poses[:, RIGHT_SHOULDER] - poses[:, LEFT_SHOULDER]
    use_hips = (visible[:, LEFT_HIP] & visible[:, RIGHT_HIP]).unsqueeze(-1)
    use_shoulders = (visible[:, LEFT_SHOULDER] & visible[:, RIGHT_SHOULDER]).unsqueeze(-1)
    vector = torch.where(use_hips, hips, torch.where(use_shoulders, shoulders,
                                                     torch.zeros_like(hips)))
    # A zero vector gives atan2(0, 0) = 0: the identity.
    theta = torch.atan2(vector[:, 1], vector[:, 0])
    cos, sin = torch.cos(theta), torch.sin(theta)
    zero, one = torch.zeros_like(cos), torch.ones_like(cos)
    return torch.stack((torch.stack((cos, sin, zero), -1), torch.stack((-sin, cos, zero), -1),
                        torch.stack((zero, zero, one), -1)), -2)


def random_visibility(batch: int, max_missing: int, generator: Optional[torch.Generator],
                      exact: Optional[int] = None) -> torch.Tensor:
    """(batch, 14) bool masks with U{0..max_missing} (or exactly `exact`) random joints hidden."""
    if exact is None:
        missing = torch.randint(0, max_missing + 1, (batch, 1), generator=generator)
    else:
        missing = torch.full((batch, 1), exact)
    if int(missing.max()) >= NUM_JOINTS:
        raise ValueError(f'at most {NUM_JOINTS - 1} joints can be missing')
    rank = torch.rand(batch, NUM_JOINTS, generator=generator).argsort(1).argsort(1)
    return rank >= missing


class LearnedPoseGenerator:
    """core.interfaces.PoseGenerator backed by a PoseGeneratorNet."""

    def __init__(self, network: PoseGeneratorNet, device='cpu',
                 generator: Optional[torch.Generator] = None):
        """Wrap `network` (moved to `device`, eval mode); dropout draws from `generator`."""
        self.network = network.to(device).eval()
        self.device = torch.device(device)
        self.generator = generator

    @torch.no_grad()
    def sample(self, pose: torch.Tensor, visible: torch.Tensor, num_samples: int) -> torch.Tensor:
        """Draw (n, 14, 3) samples for pose (14, 3); joints where visible is False are ignored."""
        if pose.shape != (NUM_JOINTS, 3) or visible.shape != (NUM_JOINTS,):
            raise ValueError(f'need pose ({NUM_JOINTS}, 3) and visible ({NUM_JOINTS},), got '
                             f'{tuple(pose.shape)} and {tuple(visible.shape)}')
        if num_samples < 1:
            raise ValueError(f'num_samples must be positive, got {num_samples}')
        visible = visible.bool()
        if not bool(visible.any()):
            raise ValueError('the pose generator needs at least one visible joint')
        if not bool(torch.isfinite(pose[visible]).all()):
            raise ValueError('visible joints of the pose contain NaN or inf')
        pose = torch.where(visible.unsqueeze(-1), pose, torch.zeros_like(pose))
        return self.network(pose.expand(num_samples, -1, -1), visible.expand(num_samples, -1),
                            self.generator)


@torch.no_grad()
def evaluate_generator(network: PoseGeneratorNet, poses: np.ndarray,
                       missing: Sequence[int] = (0, 3, 6), num_samples: int = 32,
                       seed: int = 0, batch: int = 256) -> Dict[str, Dict[str, float]]:
    """Completion error (mm) of g on (P, 14, 3) poses per number of missing joints.

    generator_mm: mean joint error of the mean of num_samples MC-dropout samples, over all 14
    joints; generator_missing_joint_mm: the same over the removed joints only;
    generator_deterministic_mm: dropout off; generator_spread_mm: mean distance of the samples
    to their mean (the spread of a new track's samples).
    """
    network = network.eval()
    generator = torch.Generator().manual_seed(seed)
    poses = torch.from_numpy(np.asarray(poses, np.float32))
    keys = ('generator_mm', 'generator_missing_joint_mm', 'generator_deterministic_mm',
            'generator_spread_mm')
    result = {key: {} for key in keys}
    for count in missing:
        visible = random_visibility(poses.shape[0], 0, generator, exact=count)
        sums = np.zeros(4)
        for first in range(0, poses.shape[0], batch):
            truth, mask = poses[first:first + batch], visible[first:first + batch]
            size = truth.shape[0]
            samples = network(truth.repeat_interleave(num_samples, 0),
                              mask.repeat_interleave(num_samples, 0), generator)
            samples = samples.view(size, num_samples, NUM_JOINTS, 3)
            mean = samples.mean(1)
            error = (mean - truth).norm(dim=-1)
            sums[0] += error.mean(1).sum().item()
            hidden = ~mask
            if count:
                sums[1] += ((error * hidden).sum(1) / hidden.sum(1)).sum().item()
            sums[2] += (network(truth, mask, stochastic=False) - truth).norm(dim=-1).mean(1) \
                .sum().item()
            sums[3] += (samples - mean.unsqueeze(1)).norm(dim=-1).mean((1, 2)).sum().item()
        values = sums * 1000 / poses.shape[0]
        for index, key in enumerate(keys):
            if index != 1 or count:
                result[key][str(count)] = float(values[index])
    return result
