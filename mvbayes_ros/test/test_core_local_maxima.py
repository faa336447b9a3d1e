# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The sparse local maxima and the shared per-frame peaks give exactly the dense results."""
from mvbayes_ros.core.caps import strongest_cells
from mvbayes_ros.core.local_maxima import local_maxima, max_3x3, strongest_local_maxima
import numpy as np
import pytest
import torch


def dense_maxima(conf, threshold):
    return torch.nonzero((conf > threshold) & (conf >= max_3x3(conf)), as_tuple=True)


def sparse_maps(seed, share):
    rng = np.random.default_rng(seed)
    conf = rng.random((3, 4, 11, 13)).astype(np.float32)
    conf[rng.random(conf.shape) > share] = 0.0
    conf[0, 0, 0, :] = 0.9                 # a plateau along the border: ties at the edge
    conf[1, 2, 5, 6] = np.nan              # NaN is no peak and blocks its neighbours
    conf[2, 3, -1, -1] = 0.95              # corner cell
    return torch.from_numpy(conf)


@pytest.mark.parametrize('share', [0.02, 0.1, 0.9])   # 0.9: the dense branch
def test_local_maxima_match_the_dense_definition(share):
    for seed in range(5):
        conf = sparse_maps(seed, share)
        expected = dense_maxima(conf, 0.3)
        got = local_maxima(conf, 0.3)
        assert len(expected[0]) > 0
        for e, g in zip(expected, got):
            assert torch.equal(e, g)


def test_strongest_local_maxima_match_the_capped_dense_cells():
    conf = sparse_maps(3, 0.9)
    mask = (conf > 0.3) & (conf >= max_3x3(conf))
    for cap in (0, 1, 3, 1000):
        expected = strongest_cells(mask, conf, cap)
        got = strongest_local_maxima(conf, 0.3, cap)
        for e, g in zip(expected, got):
            assert torch.equal(e, g)


def test_frame_peaks_are_computed_once_per_frame():
    from mvbayes_ros.core import initialisation

    class Obs:
        conf = sparse_maps(0, 0.05)
        stride = torch.full((3,), 8.0)
        derived = {}
    calls = []
    original = initialisation.find_peaks

    def counting(*args, **kwargs):
        calls.append(1)
        return original(*args, **kwargs)
    initialisation.find_peaks = counting
    try:
        first = initialisation.frame_peaks(Obs, Obs.conf, 0.3, 32)
        second = initialisation.frame_peaks(Obs, Obs.conf, 0.3, 32)
        other = initialisation.frame_peaks(Obs, Obs.conf.clone(), 0.3, 32)
    finally:
        initialisation.find_peaks = original
    assert len(calls) == 2 and second is first and np.array_equal(other, first)
