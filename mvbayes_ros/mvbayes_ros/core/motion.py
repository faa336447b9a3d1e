# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Non-learned motion models behind the MotionModel interface (the paper's ablations)."""
import torch


class ZeroVelocityMotion:
    """Poses stay where they were: p(z_t | z_{t-1}) = delta(z_t - z_{t-1})."""

    def initial_state(self, poses):
        return None

    def predict(self, poses, state):
        return poses.clone(), state


class GaussianMotion:
    """Zero velocity plus isotropic Gaussian noise of `std` metres per joint and frame."""

    def __init__(self, std: float = 0.02, generator: torch.Generator = None):
        if std < 0:
            raise ValueError('GaussianMotion std must be >= 0')
        self.std = std
        self.generator = generator

    def initial_state(self, poses):
        return None

    def predict(self, poses, state):
        noise = torch.randn(poses.shape, generator=self.generator, device=poses.device,
                            dtype=poses.dtype)
        return poses + self.std * noise, state


class ConstantVelocityMotion:
    """Damped constant velocity per joint plus Gaussian noise; the state is the last pose.

    Not one of the paper's models: a non-learned baseline that follows walking people, whose
    limbs move several centimetres per frame. The state (N, J * 3) travels with each sample
    through resampling like the GRU's hidden state.
    """

    def __init__(self, std: float = 0.02, damping: float = 0.6,
                 generator: torch.Generator = None):
        if std < 0 or not 0 <= damping <= 1:
            raise ValueError('ConstantVelocityMotion needs std >= 0 and damping in [0, 1]')
        self.std = std
        self.damping = damping
        self.generator = generator

    def initial_state(self, poses):
        return poses.reshape(len(poses), -1).clone()

    def predict(self, poses, state):
        previous = state.reshape(poses.shape)
        noise = torch.randn(poses.shape, generator=self.generator, device=poses.device,
                            dtype=poses.dtype)
        forecast = poses + self.damping * (poses - previous) + self.std * noise
        return forecast, poses.reshape(len(poses), -1).clone()
