# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Stochastic universal sampling (SUS), vectorised over many weight vectors at once."""
import torch


def split_evenly(total: int, parts: int) -> torch.Tensor:
    """Return `parts` shares of `total` that differ by at most one (larger shares first)."""
    base, extra = divmod(total, parts)
    return torch.tensor([base + (i < extra) for i in range(parts)], dtype=torch.long)


def stochastic_universal_sampling(log_weights: torch.Tensor, counts: torch.Tensor,
                                  generator: torch.Generator = None) -> torch.Tensor:
    """Draw counts[g] indices from each row g of log_weights (G, N) by SUS.

    One uniform offset per row, then equally spaced pointers: low variance, and a sample with
    normalised weight w is drawn floor(w n) or ceil(w n) times. Rows whose weights are all
    -inf or NaN fall back to uniform weights. Returns a flat (sum(counts),) index tensor,
    rows concatenated in order.
    """
    g, n = log_weights.shape
    device = log_weights.device
    counts = counts.to(device)
    finite = torch.isfinite(log_weights)
    safe = torch.where(finite, log_weights, torch.full_like(log_weights, -float('inf')))
    no_support = ~finite.any(dim=1)
    safe[no_support] = 0.0
    weights = torch.softmax(safe, dim=1)
    cumulative = weights.cumsum(dim=1)
    cumulative[:, -1] = 1.0  # guard against round-off below the last pointer
    # Shift row r's cumulative weights to [r, r + 1] so one searchsorted serves all rows.
    row = torch.arange(g, device=device, dtype=cumulative.dtype)
    shifted = (cumulative + row[:, None]).reshape(-1)
    rows = torch.repeat_interleave(torch.arange(g, device=device), counts)
    starts = torch.cumsum(counts, 0) - counts
    rank = torch.arange(int(counts.sum()), device=device) - starts[rows]
    offset = torch.rand(g, generator=generator, device=device, dtype=cumulative.dtype)
    pointers = rows.to(cumulative.dtype) + (rank.to(cumulative.dtype) + offset[rows]) / \
        counts[rows].to(cumulative.dtype)
    flat = torch.searchsorted(shifted, pointers, right=True)
    # Clamp into the row (round-off at row boundaries) and convert to per-row indices.
    flat = torch.minimum(torch.maximum(flat, rows * n), rows * n + n - 1)
    return flat - rows * n
