# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""How many of its samples a track works with: fewer while two views see it whole.

Every per-track stage (prediction, resampling, refinement, the estimate) costs in proportion
to the samples it scores, and on Shelf a track whose every joint two views see tracks as
well with 150 samples as with 300 (docs/speed.md). So a settled track (two views saw its
every joint in the last frame) draws `num_samples_settled` samples in resampling and an
unsettled one `num_samples`.

The per-frame layout stays (tracks x num_samples): a track's first `count` rows are its
*active* samples and the rest repeat them in order (row i holds active sample i mod count),
so the stages that read every row (coverage, proposals, floor depth, the peak subtraction)
see the same set of poses, while the costly stages gather the active rows only (one index
per frame, no Python loop over samples) and tile their result back.
"""
from typing import Optional, Sequence

import numpy as np
import torch

from .track import Track
from .tracker_config import TrackerConfig


def seen_whole(tracks: Sequence[Track]) -> np.ndarray:
    """Return (T,) bool: the tracks whose every joint two views saw in the last frame."""
    return np.array([track.seen_twice is not None and bool(track.seen_twice.all())
                     for track in tracks], bool)


def drawn_counts(tracks: Sequence[Track], config: TrackerConfig) -> Optional[np.ndarray]:
    """Return the (T,) samples each track draws in this frame's resampling (None: off)."""
    if config.num_samples_settled <= 0 or not config.resampling:
        return None
    settled = seen_whole(tracks)
    if config.settled_max_step > 0:   # and standing or slow: a walker keeps every sample
        settled &= np.array([track.velocity is not None and
                             float(np.linalg.norm(track.velocity)) < config.settled_max_step
                             for track in tracks], bool)
    return np.where(settled, config.num_samples_settled, config.num_samples)


def held_counts(tracks: Sequence[Track], num_samples: int) -> Optional[np.ndarray]:
    """Return the (T,) active samples the tracks hold, None when every track holds all."""
    counts = np.array([track.active_samples or num_samples for track in tracks])
    return None if bool((counts == num_samples).all()) else counts


def active_rows(counts: np.ndarray, num_samples: int, device) -> torch.Tensor:
    """Return the layout rows (sum(counts),) of the active samples, track by track."""
    counts = torch.as_tensor(counts, dtype=torch.long, device=device)
    track = torch.repeat_interleave(torch.arange(len(counts), device=device), counts)
    rank = torch.arange(int(counts.sum()), device=device) - (counts.cumsum(0) - counts)[track]
    return track * num_samples + rank


def tiling(counts: np.ndarray, num_samples: int, device) -> torch.Tensor:
    """Return (T * num_samples,) positions in the concatenated active samples for each row.

    Row i of track k repeats track k's active sample i mod counts[k].
    """
    counts = torch.as_tensor(counts, dtype=torch.long, device=device)
    starts = counts.cumsum(0) - counts
    row = torch.arange(num_samples, device=device)
    return (starts[:, None] + row[None] % counts[:, None]).reshape(-1)


def retile(samples: torch.Tensor, counts: np.ndarray, num_samples: int) -> torch.Tensor:
    """Make every track's rows repeat its active ones again (after stages that touch all)."""
    if counts is None:
        return samples
    return samples[active_rows(counts, num_samples, samples.device)[
        tiling(counts, num_samples, samples.device)]]


def weigh_active_only(log_w: torch.Tensor, rows: torch.Tensor, total: int,
                      dim: int) -> torch.Tensor:
    """Return log weights over all `total` layout rows along `dim`, -inf for the repeats.

    `log_w` holds the active rows' own, in the order of `rows`; the repeats so weigh nothing.
    """
    shape = list(log_w.shape)
    shape[dim] = total
    return log_w.new_full(shape, -float('inf')).index_copy_(dim, rows, log_w)
