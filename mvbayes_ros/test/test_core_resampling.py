# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Stochastic universal sampling."""
from mvbayes_ros.core.resampling import split_evenly, stochastic_universal_sampling
import torch


def test_split_evenly():
    assert split_evenly(300, 10).tolist() == [30] * 10
    counts = split_evenly(301, 10)
    assert counts.sum() == 301 and counts.max() - counts.min() == 1


def test_sus_draws_floor_or_ceil_of_expected_counts():
    gen = torch.Generator().manual_seed(3)
    weights = torch.rand(6, 40, generator=gen) ** 4
    log_w = torch.log(weights)
    counts = torch.tensor([40, 13, 7, 100, 1, 40])
    index = stochastic_universal_sampling(log_w, counts, gen)
    assert len(index) == counts.sum()
    start = 0
    for row, n in enumerate(counts.tolist()):
        drawn = torch.bincount(index[start:start + n], minlength=40).float()
        expected = weights[row] / weights[row].sum() * n
        assert torch.all(drawn >= torch.floor(expected) - 1e-6)
        assert torch.all(drawn <= torch.ceil(expected) + 1e-6)
        start += n


def test_sus_is_reproducible_and_handles_degenerate_rows():
    log_w = torch.full((2, 5), -float('inf'))
    log_w[1, 3] = 0.0
    counts = torch.tensor([5, 5])
    a = stochastic_universal_sampling(log_w, counts, torch.Generator().manual_seed(1))
    b = stochastic_universal_sampling(log_w, counts, torch.Generator().manual_seed(1))
    assert torch.equal(a, b)
    assert sorted(a[:5].tolist()) == [0, 1, 2, 3, 4]   # no support: uniform
    assert a[5:].tolist() == [3] * 5                   # all mass on one sample
