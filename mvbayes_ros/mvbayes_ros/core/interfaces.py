# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""The three pluggable parts of the filter, each with a learned and a non-learned variant.

All arrays are torch float32 tensors on the tracker's device. Poses are in world
coordinates, metres, z up, shape (..., NUM_JOINTS, 3), joint order of `skeleton.JOINT_NAMES`.
"""
from typing import Optional, Protocol

import torch


class MotionModel(Protocol):
    """p(z_t | z_{t-1}): forecasts every sample one frame ahead (paper Sec. 3.1)."""

    def initial_state(self, poses: torch.Tensor) -> Optional[torch.Tensor]:
        """Return the per-sample state (e.g. GRU hidden, (N, H)) for new samples (N, J, 3).

        None when the model is stateless.
        """

    def predict(self, poses: torch.Tensor, state: Optional[torch.Tensor]):
        """Forecast (N, J, 3) poses; return (poses_t, state_t). Stochastic where the model is."""


class PoseGenerator(Protocol):
    """The generator g: samples of a new track from one, maybe incomplete, pose (Sec. 3.3)."""

    def sample(self, pose: torch.Tensor, visible: torch.Tensor, num_samples: int) -> torch.Tensor:
        """Draw (num_samples, J, 3) around pose (J, 3); rows not `visible` (J,) are unknown."""


class ConfidenceSubtractor(Protocol):
    """Removes one tracked person from the confidence maps of every camera (Sec. 3.3)."""

    def subtract(self, conf: torch.Tensor, joints_uv: torch.Tensor,
                 stride: torch.Tensor) -> torch.Tensor:
        """Remove the person whose sample joints project to joints_uv.

        conf: (C, J, H, W) confidence maps; joints_uv: (C, N, J, 2) projected sample joints in
        image pixels (NaN where behind the camera); stride: (C,) pixels per field cell.
        Returns the new (C, J, H, W) maps; the input is not modified. An implementation may
        also offer `subtract_many(conf, [joints_uv, ...], stride)` to remove several people in
        one call; the tracker uses it when present.
        """
