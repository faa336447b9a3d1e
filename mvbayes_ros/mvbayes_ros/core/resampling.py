# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Importance resampling per camera pair (Eq. 6-8) by stochastic universal sampling (SUS).

SUS is vectorised over many weight vectors at once: every track's every camera pair is one
row, so the whole frame resamples in one call.
"""
import numpy as np
import torch

from .coverage import shares
from .observation import chunked, FrameObservation, LOOKUP_CHUNK_TRACKS
from .sample_count import active_rows, tiling, weigh_active_only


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


def resample_per_pair(obs: FrameObservation, samples: torch.Tensor, state, num_tracks: int,
                      num_samples: int, generator: torch.Generator, resampling: bool = True,
                      usable_groups: torch.Tensor = None, held: np.ndarray = None,
                      drawn: np.ndarray = None):
    """Eq. 6-7 per camera pair and SUS of each pair's share, for all tracks at once.

    samples (T*N, J, 3), state (T*N, H) or None. Each camera pair of the frame gets an equal
    share of every track's N samples, drawn by that pair's weights (Eq. 6 with v = the pair).
    Returns the resampled samples and states (hidden states travel with their samples) and
    the camera pair (group index) of every sample, which refinement scores it with. With
    `resampling` off the samples keep their order and each pair a fixed share (ablation).
    `usable_groups` (T, G) bool (`coverage.covering_groups`): the pairs each track's samples
    are shared among (None: every pair, Eq. 6).

    Fewer samples where a track is settled (`sample_count`): `held` (T,) are the active
    samples each track holds (its first rows; None: all N), the only ones scored, and
    `drawn` (T,) how many each draws (None: N); a track's other rows then repeat its drawn
    ones (`sample_count.tiling`), and so does `group_of_sample`.
    """
    n, t = num_samples, num_tracks
    groups = len(obs.groups)
    per_track = np.full(t, n) if drawn is None else np.asarray(drawn)
    counts = torch.zeros((t, groups), dtype=torch.long)
    for value in np.unique(per_track):     # one or two distinct counts
        share = split_evenly(int(value), groups).repeat(t, 1) if usable_groups is None \
            else shares(usable_groups, int(value)).cpu()
        chosen = torch.as_tensor(per_track == value)
        counts[chosen] = share[chosen]
    counts = counts.reshape(-1)
    group_of_sample = torch.repeat_interleave(torch.arange(groups).repeat(t), counts)
    group_of_sample = group_of_sample.to(obs.device)
    if not resampling:
        return samples, state, group_of_sample
    if held is None:
        phi = chunked(obs.points_limb_scores, samples, LOOKUP_CHUNK_TRACKS * n, 1)  # (C, T*N, L)
        log_w = obs.group_log_scores(phi)                            # (G, T*N)
    else:   # score the active rows only; the repeats get no weight
        rows = active_rows(held, n, obs.device)
        phi = chunked(obs.points_limb_scores, samples[rows], LOOKUP_CHUNK_TRACKS * n, 1)
        log_w = weigh_active_only(obs.group_log_scores(phi), rows, t * n, 1)
    log_w = log_w.reshape(groups, t, n).permute(1, 0, 2).reshape(t * groups, n)
    index = stochastic_universal_sampling(log_w, counts, generator)
    offset = torch.repeat_interleave(torch.arange(t, device=obs.device) * n,
                                     torch.as_tensor(per_track, device=obs.device))
    index = index + offset
    if drawn is not None:
        tiles = tiling(per_track, n, obs.device)
        index, group_of_sample = index[tiles], group_of_sample[tiles]
    return samples[index], (None if state is None else state[index]), group_of_sample
