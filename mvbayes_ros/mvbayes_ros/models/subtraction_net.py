# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Confidence-subtraction network: removes one tracked person's peak (paper Sec. 3.3, Fig. 4).

For every (camera, joint) the adapter cuts a crop x crop cell window of the confidence map
centred on the mean of the person's projected sample joints, renders the samples' density into
a second channel, runs all crops through one fully convolutional conv-deconv pass and pastes
the results back. The network outputs a mask m in [0, 1] and the new crop is conf * (1 - m):
it can only lower confidence, and where peaks overlap (maps combine peaks by maximum) it can
leave exactly the neighbour's value.

Architecture: a 3 x 3 stem conv with `base` channels, `levels` stride-2 convs doubling the
channels, a mirrored transposed-conv decoder with additive skip connections, and a 1 x 1 head.
The authors use channels 16, 32, 64, 128 on 112 x 112 image crops; we work on stride-8 field
cells, where a 16-cell crop covers 128 px, and default to channels 8, 16, 32 because on a CPU
the per-person cost of 70 crops (5 cameras x 14 joints) is what the frame budget allows.
Crops whose maximum is below MIN_PEAK hold no peak worth removing and skip the network.
"""
from typing import Dict

import numpy as np
import torch
from torch import nn
import torch.nn.functional as F

MIN_PEAK = 0.05
# 3 x 3 binomial blur for the sample density: a point becomes a small blob the size of a peak.
_BLUR = torch.tensor([[1., 2., 1.], [2., 4., 2.], [1., 2., 1.]]).view(1, 1, 3, 3) / 16


class SubtractionNet(nn.Module):
    """Conv-deconv U-Net on (K, 2, S, S) crops [confidence, sample density] -> mask logits."""

    def __init__(self, base_channels: int = 8, crop: int = 16, levels: int = 2):
        """Build the network for crops of `crop` x `crop` field cells."""
        super().__init__()
        if base_channels < 1 or levels < 1 or crop < 2 ** levels or crop % 2 ** levels:
            raise ValueError(f'need base_channels >= 1, levels >= 1 and crop a multiple of '
                             f'2 ** levels, got {base_channels}, {crop}, {levels}')
        self.base_channels = base_channels
        self.crop = crop
        self.levels = levels
        widths = [base_channels * 2 ** i for i in range(levels + 1)]
        self.stem = nn.Conv2d(2, widths[0], 3, padding=1)
        self.down = nn.ModuleList([nn.Conv2d(widths[i], widths[i + 1], 3, stride=2, padding=1)
                                   for i in range(levels)])
        self.up = nn.ModuleList([nn.ConvTranspose2d(widths[i + 1], widths[i], 2, stride=2)
                                 for i in range(levels)])
        self.merge = nn.ModuleList([nn.Conv2d(widths[i], widths[i], 3, padding=1)
                                    for i in range(levels)])
        self.head = nn.Conv2d(widths[0], 1, 1)

    @property
    def hparams(self) -> Dict:
        """Architecture hyper-parameters (saved with the weights)."""
        return {'base_channels': self.base_channels, 'crop': self.crop, 'levels': self.levels}

    def forward(self, conf: torch.Tensor, density: torch.Tensor) -> torch.Tensor:
        """Return the subtracted crops (K, S, S) for confidence and density crops (K, S, S)."""
        x = F.relu(self.stem(torch.stack((conf, density), 1)))
        skips = []
        for layer in self.down:
            skips.append(x)
            x = F.relu(layer(x))
        for level in reversed(range(self.levels)):
            # Additive skips: half the cost of concatenation on CPU at the same accuracy class.
            x = F.relu(self.merge[level](F.relu(self.up[level](x)) + skips[level]))
        mask = torch.sigmoid(self.head(x)[:, 0])
        return conf * (1 - mask)

    def loss(self, conf: torch.Tensor, density: torch.Tensor, target: torch.Tensor):
        """Mean squared error to the map without the person, peaks weighted up."""
        # Background cells vastly outnumber peak cells; weight cells where either map is high
        # so that the network cannot win by ignoring small peaks.
        weight = 1 + 20 * torch.maximum(conf, target)
        return (weight * (self(conf, density) - target) ** 2).mean()


def render_density(points: torch.Tensor, crop: int) -> torch.Tensor:
    """Render (K, N, 2) points in crop cell coordinates (x, y; NaN = none) -> (K, S, S).

    Nearest-cell histogram, blurred, scaled so that each crop's maximum is 1.
    """
    count = points.shape[0]
    cells = torch.round(points)
    inside = torch.isfinite(cells).all(-1) & (cells >= 0).all(-1) & (cells < crop).all(-1)
    cells = torch.where(inside.unsqueeze(-1), cells, torch.zeros_like(cells)).long()
    flat = cells[..., 1] * crop + cells[..., 0] + crop * crop * torch.arange(
        count, device=points.device).unsqueeze(1)
    histogram = torch.zeros(count * crop * crop, device=points.device, dtype=points.dtype)
    histogram.index_add_(0, flat[inside], torch.ones_like(flat[inside], dtype=points.dtype))
    density = F.conv2d(histogram.view(count, 1, crop, crop),
                       _BLUR.to(points.device, points.dtype), padding=1)[:, 0]
    peak = density.flatten(1).amax(1).clamp_min(1e-12)
    return density / peak.view(-1, 1, 1)


class LearnedSubtractor:
    """core.interfaces.ConfidenceSubtractor backed by a SubtractionNet."""

    def __init__(self, network: SubtractionNet, device='cpu'):
        """Wrap `network` (moved to `device`, eval mode)."""
        self.network = network.to(device).eval()
        self.device = torch.device(device)

    @torch.no_grad()
    def subtract(self, conf: torch.Tensor, joints_uv: torch.Tensor,
                 stride: torch.Tensor) -> torch.Tensor:
        """Remove the person whose samples project to joints_uv (C, N, J, 2) px from conf."""
        if conf.dim() != 4:
            raise ValueError(f'conf must be (C, J, H, W), got {tuple(conf.shape)}')
        cameras, joints, rows, cols = conf.shape
        if joints_uv.dim() != 4 or joints_uv.shape[0] != cameras or \
                joints_uv.shape[2] != joints or joints_uv.shape[3] != 2:
            raise ValueError(f'joints_uv must be ({cameras}, N, {joints}, 2), '
                             f'got {tuple(joints_uv.shape)}')
        stride = torch.as_tensor(stride, dtype=conf.dtype, device=conf.device).reshape(-1)
        if stride.shape != (cameras,) or not bool((stride > 0).all()):
            raise ValueError(f'stride must be ({cameras},) positive, got {stride.tolist()}')
        size = self.network.crop
        points = (joints_uv.to(conf.dtype) / stride.view(-1, 1, 1, 1)).permute(0, 2, 1, 3)
        valid = torch.isfinite(points).all(-1)                        # (C, J, N)
        count = valid.sum(-1)
        centre = torch.where(valid.unsqueeze(-1), points, torch.zeros_like(points)).sum(2) \
            / count.clamp_min(1).unsqueeze(-1)                        # (C, J, 2) x, y
        origin = torch.round(centre).long() - size // 2
        overlaps = (origin[..., 0] > -size) & (origin[..., 0] < cols) & \
            (origin[..., 1] > -size) & (origin[..., 1] < rows)
        active = (count > 0) & overlaps
        if not bool(active.any()):
            return conf.clone()
        cam_idx, joint_idx = active.nonzero(as_tuple=True)
        origin = origin[cam_idx, joint_idx]                           # (K, 2)
        offsets = torch.arange(size, device=conf.device)
        row_idx = (origin[:, 1:2] + size + offsets).view(-1, size, 1)  # in padded coordinates
        col_idx = (origin[:, 0:1] + size + offsets).view(-1, 1, size)
        padded = F.pad(conf, (size, size, size, size))
        plane = (cam_idx.view(-1, 1, 1), joint_idx.view(-1, 1, 1), row_idx, col_idx)
        crops = padded[plane]                                         # (K, S, S)
        worth = crops.flatten(1).amax(1) >= MIN_PEAK
        if not bool(worth.any()):
            return conf.clone()
        cam_idx, joint_idx, origin = cam_idx[worth], joint_idx[worth], origin[worth]
        plane = tuple(index[worth] for index in plane)
        crops = crops[worth]
        local = points[cam_idx, joint_idx] - origin.unsqueeze(1).to(conf.dtype)
        density = render_density(local, size)
        padded[plane] = self.network(crops, density)
        return padded[:, :, size:size + rows, size:size + cols].contiguous()


def _gaussians(centres: torch.Tensor, heights: torch.Tensor, sigmas: torch.Tensor, crop: int):
    """Max-combined Gaussian peaks: centres (K, P, 2), heights/sigmas (K, P) -> (K, S, S)."""
    grid = torch.arange(crop, dtype=torch.float32)
    dx = grid.view(1, 1, 1, -1) - centres[..., 0, None, None]
    dy = grid.view(1, 1, -1, 1) - centres[..., 1, None, None]
    peaks = heights[..., None, None] * torch.exp(-(dx ** 2 + dy ** 2)
                                                 / (2 * sigmas[..., None, None] ** 2))
    return peaks.amax(1)


def synthetic_batch(batch: int, crop: int, generator: torch.Generator,
                    max_neighbours: int = 3, with_truth: bool = False):
    """Synthetic training crops: (conf, density, target) each (batch, S, S).

    conf: the target person's Gaussian peak near the crop centre (absent in 10 % of crops, as
    when the joint is occluded in that view), up to max_neighbours other people's peaks at 2 to
    S/2 cells from it (or anywhere), all combined by maximum, plus noise. The projected sample
    cloud scatters around the target with a random bias and spread. target: the same map
    without the target peak. with_truth also returns the peak positions and heights.
    """
    def uniform(low, high, *shape):
        return low + (high - low) * torch.rand(*shape, generator=generator)

    centre = crop / 2 - 0.5 + torch.randn(batch, 2, generator=generator) * 1.5
    height = uniform(0.35, 1.0, batch) * (torch.rand(batch, generator=generator) > 0.1)
    sigma = uniform(0.6, 2.2, batch)
    distance = uniform(2.0, crop / 2, batch, max_neighbours)
    angle = uniform(0, 2 * np.pi, batch, max_neighbours)
    near = centre.unsqueeze(1) + distance.unsqueeze(-1) * torch.stack(
        (torch.cos(angle), torch.sin(angle)), -1)
    anywhere = uniform(0, crop - 1, batch, max_neighbours, 2)
    neighbours = torch.where(torch.rand(batch, max_neighbours, 1, generator=generator) < 0.7,
                             near, anywhere)
    present = torch.rand(batch, max_neighbours, generator=generator) < 0.6
    n_height = uniform(0.2, 1.0, batch, max_neighbours) * present
    n_sigma = uniform(0.6, 2.2, batch, max_neighbours)
    noise = uniform(0, 0.03, batch, 1, 1) * torch.randn(batch, crop, crop, generator=generator)
    others = _gaussians(neighbours, n_height, n_sigma, crop)
    mine = _gaussians(centre.unsqueeze(1), height.unsqueeze(1), sigma.unsqueeze(1), crop)
    target = (others + noise).clamp(0, 1)
    conf = (torch.maximum(others, mine) + noise).clamp(0, 1)
    target = torch.minimum(target, conf)
    samples = int(torch.randint(30, 200, (1,), generator=generator))
    # Clouds sit off the detected peak by calibration, annotation and tracking errors: on
    # Shelf, ground-truth projections lie up to ~2.5 cells (20 px at stride 8) from OpenPose's.
    bias = torch.randn(batch, 1, 2, generator=generator) * 1.2
    spread = uniform(0.3, 3.0, batch, 1, 1)
    cloud = centre.unsqueeze(1) + bias + spread * torch.randn(batch, samples, 2,
                                                              generator=generator)
    density = render_density(cloud, crop)
    if with_truth:
        return conf, density, target, (centre, height, neighbours, n_height)
    return conf, density, target


@torch.no_grad()
def evaluate_subtraction(network: SubtractionNet, num_crops: int = 2000, seed: int = 1,
                         threshold: float = 0.3) -> Dict[str, float]:
    """Held-out synthetic metrics of the subtraction network.

    removed_fraction: mean over target peaks of the share of (conf - ideal) removed at the
    target's peak cell, ideal being the map without it (cells where the target rises at
    least 0.2 above the rest). kept_fraction: mean of out / conf at the neighbours' peak cells
    where they dominate. target_peak_gone / neighbour_peak_kept: the same judged as the
    tracker's initialisation sees it, by local maxima of at least `threshold` within 1.5 cells.
    """
    network = network.eval()
    generator = torch.Generator().manual_seed(seed)
    conf, density, ideal, (centre, height, neighbours, n_height) = synthetic_batch(
        num_crops, network.crop, generator, with_truth=True)
    out = network(conf, density)
    size = network.crop

    def at(maps, xy):  # values at the nearest cells of (K, P, 2) positions -> (K, P)
        cells = torch.round(xy).long().clamp(0, size - 1)
        k = torch.arange(maps.shape[0]).unsqueeze(1).expand(-1, xy.shape[1])
        return maps[k, cells[..., 1], cells[..., 0]]

    def has_peak(maps, xy):
        pooled = F.max_pool2d(maps.unsqueeze(1), 3, 1, 1)[:, 0]
        peaks = (maps >= pooled) & (maps >= threshold)
        ys, xs = torch.meshgrid(torch.arange(size), torch.arange(size), indexing='ij')
        grid = torch.stack((xs, ys), -1).float().view(1, 1, size, size, 2)
        near = (grid - xy[:, :, None, None, :]).norm(dim=-1) <= 1.5
        return (near & peaks.unsqueeze(1)).flatten(2).any(-1)

    mine = centre.unsqueeze(1)
    gain = at(conf, mine) - at(ideal, mine)
    scored = (gain[:, 0] > 0.2)
    removed = ((at(conf, mine) - at(out, mine)) / gain.clamp_min(1e-6)).clamp(0, 1)[:, 0]
    inside = ((neighbours >= 0) & (neighbours <= size - 1)).all(-1)
    dominant = inside & (n_height > 0.2) & (at(conf, neighbours) - at(ideal, neighbours) < 0.02)
    kept = (at(out, neighbours) / at(conf, neighbours).clamp_min(1e-6)).clamp(0, 1)
    visible_target = scored & (height > threshold + 0.1)
    detectable = dominant & has_peak(conf, neighbours) & (n_height > threshold + 0.1)
    return {
        'removed_fraction': float(removed[scored].mean()),
        'kept_fraction': float(kept[dominant].mean()),
        'target_peak_gone': float((~has_peak(out, mine)[:, 0])[visible_target].float().mean()),
        'neighbour_peak_kept': float(has_peak(out, neighbours)[detectable].float().mean()),
        'crops': num_crops, 'scored_targets': int(scored.sum()),
        'scored_neighbours': int(dominant.sum()),
    }
