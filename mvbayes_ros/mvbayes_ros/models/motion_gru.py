# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Motion model p(z_t | z_{t-1}): a GRU with Monte-Carlo dropout (paper Sec. 3.1).

Each step normalises every sample by its own t-1 pose (Eq. 2-4), runs one GRU cell step on the
42 normalised coordinates, and predicts the normalised pose at t as a residual to the normalised
t-1 pose: z_hat_t = z_hat_{t-1} + W dropout(h_t) + b. The residual form makes an untrained or
cold-started network a zero-velocity model rather than a random pose. Dropout on the input of
the output layer stays active at inference so that the samples of a track fan out. The
forecast is mapped back to world coordinates with Eq. 5.
"""
from typing import Dict, Optional, Sequence

import numpy as np
import torch
from torch import nn
import torch.nn.functional as F

from .layers import mc_dropout
from .normalisation import denormalise, frame_of, normalise
from ..core.skeleton import NUM_JOINTS

POSE_DIM = NUM_JOINTS * 3


class MotionGRU(nn.Module):
    """GRU cell (42 -> width) and a linear output layer (width -> 42) with MC dropout."""

    def __init__(self, width: int = 64, dropout: float = 0.5):
        """Build the network; `width` is the number of GRU hidden units."""
        super().__init__()
        if width < 1 or not 0.0 <= dropout < 1.0:
            raise ValueError(f'need width >= 1 and 0 <= dropout < 1, got {width}, {dropout}')
        self.width = width
        self.dropout = dropout
        self.cell = nn.GRUCell(POSE_DIM, width)
        self.output = nn.Linear(width, POSE_DIM)
        nn.init.zeros_(self.output.bias)
        nn.init.normal_(self.output.weight, std=1e-3)

    @property
    def hparams(self) -> Dict:
        """Architecture hyper-parameters (saved with the weights)."""
        return {'width': self.width, 'dropout': self.dropout}

    def step(self, poses: torch.Tensor, hidden: torch.Tensor,
             generator: Optional[torch.Generator] = None, stochastic: bool = True):
        """Forecast world poses (N, 14, 3) one frame; return (poses_t, normalised_t, hidden_t).

        normalised_t is the forecast in the frame of the input poses (for the training loss).
        """
        root, rotation = frame_of(poses)
        current = normalise(poses, root, rotation)
        hidden = self.cell(current.reshape(-1, POSE_DIM), hidden)
        residual = self.output(mc_dropout(hidden, self.dropout, generator, stochastic))
        forecast = current + residual.view(-1, NUM_JOINTS, 3)
        return denormalise(forecast, root, rotation), forecast, hidden

    def rollout_loss(self, windows: torch.Tensor, warmup: int, input_noise: float,
                     generator: Optional[torch.Generator] = None, huber_delta: float = 0.02):
        """Huber loss of one-frame forecasts over (B, T, 14, 3) windows.

        The first `warmup` inputs are ground truth (plus Gaussian noise of std input_noise, like
        the tracker's refined samples); later inputs are the network's own forecasts, so the
        hidden state learns to carry the motion over several free-running frames.
        """
        batch, frames = windows.shape[:2]
        hidden = windows.new_zeros(batch, self.width)
        previous = windows[:, 0]
        losses = []
        for t in range(1, frames):
            if t <= warmup:
                previous = windows[:, t - 1]
                if input_noise > 0:
                    previous = previous + input_noise * torch.randn(
                        previous.shape, generator=generator, dtype=previous.dtype)
            root, rotation = frame_of(previous)
            target = normalise(windows[:, t], root, rotation)
            previous, forecast, hidden = self.step(previous, hidden, generator)
            losses.append(F.huber_loss(forecast, target, delta=huber_delta))
        return torch.stack(losses).mean()


class GRUMotionModel:
    """core.interfaces.MotionModel backed by a MotionGRU; vectorised over the N samples."""

    def __init__(self, network: MotionGRU, device='cpu',
                 generator: Optional[torch.Generator] = None, stochastic: bool = True):
        """Wrap `network` (moved to `device`, put in eval mode); dropout draws from generator."""
        self.network = network.to(device).eval()
        self.device = torch.device(device)
        self.generator = generator
        self.stochastic = stochastic

    def initial_state(self, poses: torch.Tensor) -> torch.Tensor:
        """Zero hidden states (N, width) for new samples (N, 14, 3)."""
        if poses.dim() != 3 or poses.shape[1:] != (NUM_JOINTS, 3):
            raise ValueError(f'poses must be (N, {NUM_JOINTS}, 3), got {tuple(poses.shape)}')
        return torch.zeros(poses.shape[0], self.network.width, device=poses.device,
                           dtype=poses.dtype)

    @torch.no_grad()
    def predict(self, poses: torch.Tensor, state: Optional[torch.Tensor]):
        """Forecast (N, 14, 3) poses one frame; return (poses_t, state_t)."""
        if poses.dim() != 3 or poses.shape[1:] != (NUM_JOINTS, 3):
            raise ValueError(f'poses must be (N, {NUM_JOINTS}, 3), got {tuple(poses.shape)}')
        if state is None:
            state = self.initial_state(poses)
        elif state.shape != (poses.shape[0], self.network.width):
            raise ValueError(f'GRU state must be ({poses.shape[0]}, {self.network.width}), '
                             f'got {tuple(state.shape)}')
        forecast, _, state = self.network.step(poses, state, self.generator, self.stochastic)
        return forecast, state


def forecast_windows(sequences: Sequence[np.ndarray], warmup: int, horizon: int,
                     spacing: int) -> np.ndarray:
    """Cut (W, warmup + horizon, 14, 3) evaluation windows every `spacing` frames."""
    length = warmup + horizon
    windows = [seq[start:start + length] for seq in sequences
               for start in range(0, seq.shape[0] - length + 1, spacing)]
    if not windows:
        raise ValueError(f'no sequence is {length} frames long')
    return np.stack(windows).astype(np.float32)


@torch.no_grad()
def evaluate_forecast(network: MotionGRU, windows: np.ndarray, warmup: int,
                      horizons: Sequence[int] = (1, 5, 10), num_samples: int = 16,
                      seed: int = 0, batch: int = 512) -> Dict[str, Dict[str, float]]:
    """Mean per-joint position error (mm) of forecasts after `warmup` observed frames.

    Returns {'gru_mm', 'zero_velocity_mm', 'gru_sample_mm', 'gru_spread_mm'}, each keyed by
    the horizon in ms at 25 fps. gru_mm: deterministic roll-out (dropout off). gru_sample_mm:
    error of single MC-dropout roll-outs. gru_spread_mm: mean distance of the MC roll-outs to
    their mean (how much the samples fan out).
    """
    network = network.eval()
    steps = max(horizons)
    if windows.shape[1] < warmup + steps:
        raise ValueError(f'windows have {windows.shape[1]} frames, need {warmup + steps}')
    generator = torch.Generator().manual_seed(seed)
    sums = {key: np.zeros(len(horizons)) for key in ('det', 'zero', 'sample', 'spread')}
    for first in range(0, len(windows), batch):
        chunk = torch.from_numpy(windows[first:first + batch])
        count = chunk.shape[0]
        truth = chunk[:, warmup:warmup + steps]
        last = chunk[:, warmup - 1]

        def roll(stochastic, repeats):
            data = chunk.repeat_interleave(repeats, 0)
            hidden = data.new_zeros(data.shape[0], network.width)
            for t in range(warmup - 1):
                _, _, hidden = network.step(data[:, t], hidden, generator, stochastic)
            pose, out = data[:, warmup - 1], []
            for _ in range(steps):
                pose, _, hidden = network.step(pose, hidden, generator, stochastic)
                out.append(pose)
            return torch.stack(out, 1).view(count, repeats, steps, NUM_JOINTS, 3)

        det = roll(False, 1)[:, 0]
        samples = roll(True, num_samples)
        index = [h - 1 for h in horizons]
        sums['det'] += _mpjpe(det, truth)[index] * count
        sums['zero'] += _mpjpe(last.unsqueeze(1).expand_as(truth), truth)[index] * count
        sums['sample'] += _mpjpe(samples, truth.unsqueeze(1))[index] * count
        spread = (samples - samples.mean(1, keepdim=True)).norm(dim=-1).mean((0, 1, 3))
        sums['spread'] += spread.numpy()[index] * count
    names = {'det': 'gru_mm', 'zero': 'zero_velocity_mm', 'sample': 'gru_sample_mm',
             'spread': 'gru_spread_mm'}
    return {names[key]: {str(int(round(h * 1000 / 25))): float(v * 1000 / len(windows))
                         for h, v in zip(horizons, values)} for key, values in sums.items()}


def _mpjpe(prediction: torch.Tensor, truth: torch.Tensor) -> np.ndarray:
    """Mean joint error per step (metres) for (..., steps, 14, 3) tensors."""
    error = (prediction - truth).norm(dim=-1)
    return error.mean(dim=tuple(d for d in range(error.dim()) if d != error.dim() - 2)).numpy()
