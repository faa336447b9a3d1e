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
