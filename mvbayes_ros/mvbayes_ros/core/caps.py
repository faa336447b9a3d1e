"""Caps that bound the per-frame work whatever the input: keep the strongest k of each group.

A saturated or noisy confidence map makes every cell a peak, and every peak pair a 3D point;
without a cap the pairwise matrices of triangulation and clustering grow with the square of
the field size (issue 19: 1.45 GB for one saturated camera, a 1.3 TB request for noise on
every camera). With one, every per-frame array is bounded by the configuration. The kept
rows stay in their original order, so that results are unchanged where no cap binds.
"""
import numpy as np
import torch


def strongest_per_group(group: torch.Tensor, score: torch.Tensor, k: int) -> torch.Tensor:
    """Mask (P,) of the rows among the k highest-scoring of their group (ties: first rows).

    group (P,) int64 group ids, score (P,) float. k <= 0 keeps every row.
    """
    if k <= 0 or len(group) <= k:
        return torch.ones(len(group), dtype=torch.bool, device=group.device)
    by_score = torch.argsort(score, descending=True, stable=True)
    order = by_score[torch.argsort(group[by_score], stable=True)]   # by group, then score
    sorted_group = group[order]
    first = torch.searchsorted(sorted_group, sorted_group, right=False)
    rank = torch.arange(len(order), device=group.device) - first
    keep = torch.zeros(len(group), dtype=torch.bool, device=group.device)
    keep[order[rank < k]] = True
    return keep


def strongest_rows(weight: np.ndarray, k: int) -> np.ndarray:
    """Indices (ascending) of the k largest weights (all rows when k <= 0 or fewer rows)."""
    if k <= 0 or len(weight) <= k:
        return np.arange(len(weight))
    return np.sort(np.argsort(-weight, kind='stable')[:k])
