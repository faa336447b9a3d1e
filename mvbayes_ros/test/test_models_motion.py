# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""GRU motion model: shapes, MC dropout, vectorisation, training lowers the loss."""
from mvbayes_ros.core.skeleton import NUM_JOINTS
from mvbayes_ros.models import mocap
from mvbayes_ros.models.motion_gru import (evaluate_forecast, forecast_windows, GRUMotionModel,
                                           MotionGRU)
import numpy as np
import pytest
import torch


def synthetic_walks(count, frames, seed=0):
    """Rigid random bodies walking in a straight line with swinging joints."""
    rng = np.random.default_rng(seed)
    body = rng.normal(scale=0.2, size=(count, 1, NUM_JOINTS, 3))
    velocity = rng.normal(scale=0.04, size=(count, 1, 1, 3)) * np.array([1, 1, 0])
    phase = rng.uniform(0, 2 * np.pi, size=(count, 1, NUM_JOINTS, 1))
    t = np.arange(frames).reshape(1, -1, 1, 1)
    swing = 0.05 * np.sin(0.3 * t + phase)
    return (body + velocity * t + swing).astype(np.float32)


def test_predict_shapes_and_state():
    model = GRUMotionModel(MotionGRU(width=16), generator=torch.Generator().manual_seed(0))
    poses = torch.randn(30, NUM_JOINTS, 3)
    state = model.initial_state(poses)
    assert state.shape == (30, 16) and not bool(state.any())
    forecast, state = model.predict(poses, state)
    assert forecast.shape == (30, NUM_JOINTS, 3) and state.shape == (30, 16)
    forecast, _ = model.predict(poses, None)
    assert forecast.shape == (30, NUM_JOINTS, 3)
    with pytest.raises(ValueError, match='GRU state'):
        model.predict(poses, torch.zeros(29, 16))
    with pytest.raises(ValueError, match='poses'):
        model.predict(torch.zeros(30, 17, 3), None)


def test_dropout_varies_samples_at_inference_and_is_seeded():
    torch.manual_seed(0)
    network = MotionGRU(width=32, dropout=0.5)
    torch.nn.init.normal_(network.output.weight, std=0.1)
    pose = torch.randn(1, NUM_JOINTS, 3).expand(64, -1, -1)
    hidden = torch.randn(1, 32).expand(64, -1)

    def run(seed):
        model = GRUMotionModel(network, generator=torch.Generator().manual_seed(seed))
        return model.predict(pose, hidden)[0]

    first = run(1)
    assert float(first.std(0).mean()) > 1e-3  # identical inputs, different forecasts
    torch.testing.assert_close(first, run(1))  # the seed reproduces them
    deterministic = GRUMotionModel(network, stochastic=False).predict(pose, hidden)[0]
    assert float(deterministic.std(0).max()) < 1e-6


def test_predict_is_per_sample():
    """A batch forecast equals forecasting each sample on its own (dropout off)."""
    model = GRUMotionModel(MotionGRU(width=8), stochastic=False)
    poses = torch.randn(5, NUM_JOINTS, 3)
    hidden = torch.randn(5, 8)
    batch, _ = model.predict(poses, hidden)
    single = torch.cat([model.predict(poses[i:i + 1], hidden[i:i + 1])[0] for i in range(5)])
    torch.testing.assert_close(batch, single, atol=1e-5, rtol=0)


def test_tiny_training_lowers_the_loss():
    torch.manual_seed(0)
    network = MotionGRU(width=32, dropout=0.1)
    sampler = mocap.WindowSampler(list(synthetic_walks(8, 60)), 16)
    rng = np.random.default_rng(0)
    generator = torch.Generator().manual_seed(0)
    fixed = torch.from_numpy(sampler.sample(32, np.random.default_rng(99)))

    def loss():
        with torch.no_grad():
            return float(network.rollout_loss(fixed, 8, 0.0, torch.Generator().manual_seed(0)))

    before = loss()
    optimiser = torch.optim.Adam(network.parameters(), lr=3e-3)
    for _ in range(60):
        batch = mocap.augment(torch.from_numpy(sampler.sample(32, rng)), generator)
        value = network.rollout_loss(batch, 8, 0.0, generator)
        optimiser.zero_grad()
        value.backward()
        optimiser.step()
    assert loss() < 0.7 * before


def test_evaluation_reports_horizons_in_ms():
    windows = forecast_windows(list(synthetic_walks(3, 50)), warmup=10, horizon=10, spacing=10)
    result = evaluate_forecast(MotionGRU(width=8), windows, warmup=10, num_samples=2)
    assert set(result) == {'gru_mm', 'zero_velocity_mm', 'gru_sample_mm', 'gru_spread_mm'}
    assert set(result['gru_mm']) == {'40', '200', '400'}
    # Walking bodies move: zero velocity is off by more the further it looks ahead.
    zero = result['zero_velocity_mm']
    assert 0 < zero['40'] < zero['200'] < zero['400']
