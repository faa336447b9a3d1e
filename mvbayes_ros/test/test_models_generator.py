# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Pose generator g: shapes, centring, MC dropout, training lowers the loss."""
from mvbayes_ros.core.skeleton import NUM_JOINTS
from mvbayes_ros.models.pose_generator import (evaluate_generator, LearnedPoseGenerator,
                                               PoseGeneratorNet, random_visibility)
import numpy as np
import pytest
import torch


def _network(seed=0, dropout=0.5):
    torch.manual_seed(seed)
    network = PoseGeneratorNet(width=32, dropout=dropout)
    torch.nn.init.normal_(network.output.weight, std=0.1)
    return network


def test_sample_shapes_spread_and_seed():
    network = _network()
    pose = torch.randn(NUM_JOINTS, 3)
    visible = torch.ones(NUM_JOINTS, dtype=torch.bool)
    visible[[2, 5]] = False
    samples = LearnedPoseGenerator(network, generator=torch.Generator().manual_seed(4)) \
        .sample(pose, visible, 50)
    assert samples.shape == (50, NUM_JOINTS, 3)
    assert float(samples.std(0).mean()) > 1e-3  # dropout stays on at inference
    again = LearnedPoseGenerator(network, generator=torch.Generator().manual_seed(4)) \
        .sample(pose, visible, 50)
    torch.testing.assert_close(samples, again)


def test_missing_joint_values_are_ignored_and_translation_equivariant():
    network = _network()
    pose = torch.randn(NUM_JOINTS, 3)
    visible = torch.ones(NUM_JOINTS, dtype=torch.bool)
    visible[3] = False
    garbage = pose.clone()
    garbage[3] = torch.tensor([float('nan'), 1e6, -1e6])
    shift = torch.tensor([2.0, -1.0, 0.5])

    def draw(p):
        generator = torch.Generator().manual_seed(0)
        return LearnedPoseGenerator(network, generator=generator).sample(p, visible, 8)

    torch.testing.assert_close(draw(pose), draw(garbage))
    torch.testing.assert_close(draw(pose + shift), draw(pose) + shift, atol=1e-5, rtol=0)


def test_clear_errors():
    generator = LearnedPoseGenerator(_network())
    with pytest.raises(ValueError, match='visible joint'):
        generator.sample(torch.zeros(NUM_JOINTS, 3), torch.zeros(NUM_JOINTS, dtype=bool), 4)
    with pytest.raises(ValueError, match='pose'):
        generator.sample(torch.zeros(17, 3), torch.ones(17, dtype=bool), 4)
    with pytest.raises(ValueError, match='num_samples'):
        generator.sample(torch.zeros(NUM_JOINTS, 3), torch.ones(NUM_JOINTS, dtype=bool), 0)


def test_random_visibility_hides_the_requested_count():
    mask = random_visibility(100, 0, torch.Generator().manual_seed(0), exact=6)
    assert bool(((~mask).sum(1) == 6).all())
    mask = random_visibility(200, 5, torch.Generator().manual_seed(0))
    hidden = (~mask).sum(1)
    assert int(hidden.min()) == 0 and int(hidden.max()) == 5


def test_tiny_training_lowers_completion_error():
    rng = np.random.default_rng(0)
    template = rng.normal(scale=0.3, size=(NUM_JOINTS, 3))
    poses = torch.from_numpy((template + rng.normal(scale=0.03, size=(256, NUM_JOINTS, 3))
                              + rng.normal(size=(256, 1, 3))).astype(np.float32))
    torch.manual_seed(0)
    network = PoseGeneratorNet(width=32, dropout=0.1)
    before = evaluate_generator(network, poses.numpy(), missing=(3,), num_samples=4)
    optimiser = torch.optim.Adam(network.parameters(), lr=1e-3)
    generator = torch.Generator().manual_seed(0)
    for _ in range(300):
        loss = network.completion_loss(poses[torch.randint(0, 256, (64,), generator=generator)],
                                       5, 0.0, generator)
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
    after = evaluate_generator(network, poses.numpy(), missing=(3,), num_samples=4)
    assert after['generator_missing_joint_mm']['3'] < \
        0.7 * before['generator_missing_joint_mm']['3']
    assert set(after) >= {'generator_mm', 'generator_spread_mm'}


def test_generator_is_yaw_equivariant():
    """Hips (or shoulders) set the heading, so turning the input turns the samples."""
    network = _network()
    pose = torch.randn(NUM_JOINTS, 3)
    angle = torch.tensor(0.7)
    turn = torch.tensor([[torch.cos(angle), -torch.sin(angle), 0.0],
                         [torch.sin(angle), torch.cos(angle), 0.0], [0.0, 0.0, 1.0]])
    for hidden in ([], [0, 3]):  # all visible; a hip missing -> shoulders set the heading
        visible = torch.ones(NUM_JOINTS, dtype=torch.bool)
        visible[hidden] = False

        def draw(p):
            generator = torch.Generator().manual_seed(0)
            return LearnedPoseGenerator(network, generator=generator).sample(p, visible, 6)

        torch.testing.assert_close(draw(pose @ turn.T), draw(pose) @ turn.T, atol=1e-5,
                                   rtol=0)
