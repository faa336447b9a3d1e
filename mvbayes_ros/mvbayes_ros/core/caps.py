# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Caps that bound the per-frame work whatever the input: keep the strongest k of each group.

A saturated or noisy confidence map makes every cell a peak, and every peak pair a 3D point;
without a cap the pairwise matrices of triangulation and clustering grow with the square of
the field size (issue 19: 1.45 GB for one saturated camera, a 1.3 TB request for noise on
every camera). With one, every per-frame array is bounded by the configuration. The kept
rows stay in their original order, so that results are unchanged where no cap binds.
"""
import math

import numpy as np
import torch


def strongest_cells(mask: torch.Tensor, score: torch.Tensor, k: int):
    """(camera, joint, row, col) of the masked cells of (C, J, H, W), at most k per map.

    The k highest-scoring masked cells of every (camera, joint) map (ties: any), in the
    order torch.nonzero gives (map, then row-major); k <= 0 keeps every masked cell. One
    top-k over the maps: its cost does not depend on how many cells are masked.
    """
    c, j, h, w = mask.shape
    if k <= 0 or k >= h * w or int(mask.sum((2, 3)).max()) <= k:   # the cap does not bind
        return torch.nonzero(mask, as_tuple=True)
    masked = torch.where(mask, score, torch.full((), -math.inf, dtype=score.dtype,
                                                 device=score.device)).reshape(c * j, h * w)
    values, cells = masked.topk(k, dim=1, sorted=False)           # (C*J, k)
    cells, order = cells.sort(dim=1)
    kept = torch.gather(values, 1, order) > -math.inf
    plane = torch.arange(c * j, device=mask.device)[:, None].expand(-1, k)[kept]
    cells = cells[kept]
    return plane // j, plane % j, cells // w, cells % w


def strongest_rows(weight: np.ndarray, k: int) -> np.ndarray:
    """Return the indices (ascending) of the k largest weights (all when k <= 0 or fewer)."""
    if k <= 0 or len(weight) <= k:
        return np.arange(len(weight))
    return np.sort(np.argsort(-weight, kind='stable')[:k])
