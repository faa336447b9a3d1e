# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Confidence-subtraction network: cropping, pasting, training on synthetic maps."""
from mvbayes_ros.models.subtraction_net import (evaluate_subtraction, LearnedSubtractor,
                                                render_density, SubtractionNet,
                                                synthetic_batch)
import pytest
import torch


def _peak(rows, cols, x, y, sigma=1.0):
    ys, xs = torch.meshgrid(torch.arange(rows).float(), torch.arange(cols).float(),
                            indexing='ij')
    return torch.exp(-((xs - x) ** 2 + (ys - y) ** 2) / (2 * sigma ** 2))


class _Erase(SubtractionNet):
    """Reference network: removes everything where the sample density is high."""

    def forward(self, conf, density):
        return conf * (density < 0.05)


def test_subtract_pastes_crops_back_in_place():
    conf = torch.zeros(2, 3, 40, 50)
    conf[0, 1] = torch.maximum(_peak(40, 50, 10, 12), _peak(40, 50, 40, 30))
    conf[1, 2] = _peak(40, 50, 45, 2)   # near the border: the crop reaches outside the map
    stride = torch.tensor([8.0, 4.0])
    uv = torch.full((2, 20, 3, 2), float('nan'))
    uv[0, :, 1] = torch.tensor([10.0, 12.0]) * 8 + torch.randn(20, 2)
    uv[1, :, 2] = torch.tensor([45.0, 2.0]) * 4 + torch.randn(20, 2)
    before = conf.clone()
    out = LearnedSubtractor(_Erase(base_channels=2, crop=16)).subtract(conf, uv, stride)
    torch.testing.assert_close(conf, before)  # input untouched
    assert out.shape == conf.shape
    assert float(out[0, 1, 12, 10]) < 0.05 and float(out[1, 2, 2, 45]) < 0.05
    assert float(out[0, 1, 30, 40]) > 0.99   # the other person's peak stays
    torch.testing.assert_close(out[0, 0], conf[0, 0])  # no samples: unchanged


def test_no_samples_or_out_of_view_leaves_maps_unchanged():
    conf = torch.rand(1, 2, 20, 20)
    subtractor = LearnedSubtractor(_Erase(base_channels=2, crop=8))
    nan = torch.full((1, 5, 2, 2), float('nan'))
    torch.testing.assert_close(subtractor.subtract(conf, nan, torch.tensor([8.0])), conf)
    far = torch.full((1, 5, 2, 2), 1e5)
    torch.testing.assert_close(subtractor.subtract(conf, far, torch.tensor([8.0])), conf)
    with pytest.raises(ValueError, match='joints_uv'):
        subtractor.subtract(conf, torch.zeros(2, 5, 2, 2), torch.tensor([8.0]))
    with pytest.raises(ValueError, match='stride'):
        subtractor.subtract(conf, nan, torch.tensor([0.0]))


def test_density_is_normalised_and_ignores_nan():
    points = torch.tensor([[[3.0, 4.0], [3.2, 4.1], [float('nan'), 1.0], [100.0, 1.0]]])
    density = render_density(points, 8)
    assert density.shape == (1, 8, 8)
    assert float(density.max()) == pytest.approx(1.0)
    assert float(density[0, 4, 3]) == pytest.approx(1.0)


def test_network_only_lowers_confidence():
    torch.manual_seed(0)
    network = SubtractionNet(base_channels=4, crop=16)
    conf, density, _ = synthetic_batch(8, 16, torch.Generator().manual_seed(0))
    out = network(conf, density)
    assert out.shape == conf.shape
    assert bool((out <= conf + 1e-7).all()) and bool((out >= 0).all())


def test_tiny_training_lowers_the_loss_and_removes_more():
    torch.manual_seed(0)
    network = SubtractionNet(base_channels=4, crop=16)
    generator = torch.Generator().manual_seed(0)
    fixed = synthetic_batch(128, 16, torch.Generator().manual_seed(7))
    with torch.no_grad():
        before = float(network.loss(*fixed))
    removed_before = evaluate_subtraction(network, 300)['removed_fraction']
    optimiser = torch.optim.Adam(network.parameters(), lr=5e-3)
    for _ in range(120):
        loss = network.loss(*synthetic_batch(32, 16, generator))
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
    with torch.no_grad():
        assert float(network.loss(*fixed)) < 0.7 * before
    assert evaluate_subtraction(network, 300)['removed_fraction'] > removed_before
