# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Local maxima of confidence maps above a threshold: the cells peak finding starts from.

A cell is a maximum when it is above the threshold and not below any of its 8 neighbours
(cells outside the map do not count). Real maps are almost empty (Shelf: at most 0.2 % of
the cells above the peak threshold), so comparing only those cells with their neighbours
costs a threshold pass and a few gathers, where the dense 3x3 maximum over every cell cost
3.5 ms a frame on Shelf's 5 x 14 maps of 97 x 129. A saturated or noisy map has most of its
cells above; there the dense pass is used, whose memory does not grow with the count. Both
give the same cells in the same order (torch.nonzero's: map, then row-major).
"""
import math

import numpy as np
import torch
import torch.nn.functional as F

from .caps import strongest_cells

SPARSE_SHARE = 1.0 / 9.0
"""Above this share of cells over the threshold, the dense pass is cheaper than 9 gathers."""

_NEIGHBOURS = [(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if (dr, dc) != (0, 0)]


def max_3x3(maps: torch.Tensor) -> torch.Tensor:
    """Return the maximum over every cell's 3x3 neighbourhood of (..., H, W) maps.

    Shifted element-wise maxima, separably: 35x faster on the CPU than max_pool2d over
    one-channel planes (2 against 69 ms for Shelf's 5 x 14 maps of 97 x 129).
    """
    padded = F.pad(maps, (1, 1, 1, 1), value=-math.inf)
    rows = torch.maximum(torch.maximum(padded[..., :-2, :], padded[..., 1:-1, :]),
                         padded[..., 2:, :])
    return torch.maximum(torch.maximum(rows[..., :-2], rows[..., 1:-1]), rows[..., 2:])


def cells_above(conf: torch.Tensor, threshold: float) -> torch.Tensor:
    """Flat indices (ascending, int64) of the cells of `conf` above threshold."""
    flat = conf.reshape(-1)
    if flat.device.type == 'cpu':    # numpy's flatnonzero: 5x faster than torch.nonzero here
        return torch.from_numpy(np.flatnonzero(flat.numpy() > threshold))
    return torch.nonzero(flat > threshold).squeeze(1)


def local_maxima(conf: torch.Tensor, threshold: float, above: torch.Tensor = None):
    """(camera, joint, row, col) index tensors of the local maxima above threshold of (C, J, H, W).

    Same cells, same order as `torch.nonzero((conf > threshold) & (conf >= max_3x3(conf)))`.
    `above`: `cells_above(conf, threshold)` when the caller has it already.
    """
    c, j, h, w = conf.shape
    flat = conf.reshape(-1)
    index = cells_above(conf, threshold) if above is None else above
    if index.numel() > SPARSE_SHARE * flat.numel():
        return torch.nonzero((conf > threshold) & (conf >= max_3x3(conf)), as_tuple=True)
    col = index % w
    row = (index // w) % h
    value = flat[index]
    keep = torch.ones_like(index, dtype=torch.bool)
    for d_row, d_col in _NEIGHBOURS:
        r, k = row + d_row, col + d_col
        inside = (r >= 0) & (r < h) & (k >= 0) & (k < w)
        neighbour = flat[index + (d_row * w + d_col) * inside]   # itself where outside
        # NaN neighbours fail ">=" as they do in the dense maximum.
        keep &= ~inside | (value >= neighbour)
    index = index[keep]
    plane = index // (h * w)
    return plane // j, plane % j, (index // w) % h, index % w


def local_maxima_key(threshold: float):
    """Key of the local maxima above `threshold` of a frame's own maps in its per-frame cache.

    The field checks find them first (`field_checks.reject_implausible`); peak finding on
    the same maps and threshold takes them from there instead of searching again.
    """
    return ('local_maxima', float(threshold))


def strongest_local_maxima(conf: torch.Tensor, threshold: float, max_per_map: int,
                           maxima=None):
    """`local_maxima`, at most `max_per_map` per (camera, joint) map (`caps.strongest_cells`).

    `maxima`: `local_maxima(conf, threshold)` when the caller has them already.
    """
    c, j, h, w = conf.shape
    if maxima is None:
        maxima = local_maxima(conf, threshold)
    cam, joint, row, col = (v.to(conf.device) for v in maxima)
    if max_per_map <= 0 or max_per_map >= h * w or len(cam) == 0 or \
            int(torch.bincount(cam * j + joint, minlength=c * j).max()) <= max_per_map:
        return cam, joint, row, col
    mask = torch.zeros(conf.shape, dtype=torch.bool, device=conf.device)
    mask[cam, joint, row, col] = True
    return strongest_cells(mask, conf, max_per_map)
