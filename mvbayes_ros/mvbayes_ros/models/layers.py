# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""Small building blocks shared by the learned models."""
from typing import Optional

import torch


def mc_dropout(x: torch.Tensor, p: float, generator: Optional[torch.Generator] = None,
               active: bool = True) -> torch.Tensor:
    """Inverted dropout that stays on at inference (Monte-Carlo dropout).

    Unlike torch.nn.functional.dropout it draws its mask from `generator`, so a tracker seed
    reproduces the samples. active=False gives the deterministic mean-field output.
    """
    if not active or p <= 0.0:
        return x
    if p >= 1.0:
        raise ValueError(f'dropout probability must be below 1, got {p}')
    keep = torch.rand(x.shape, generator=generator, device=x.device, dtype=x.dtype) >= p
    return x * keep / (1.0 - p)
