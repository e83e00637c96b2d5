"""Per-action noise levels for training (docs/design.md, "Streaming inference").

At inference the rolling buffer holds actions at increasing levels [N/T_a, 2N/T_a, ..., N] and
moves down between ticks, so training mostly shows the model that staircase ("linear"), with a
random phase j, plus fully independent levels so that every level combination is seen.

The full-sequence baselines (DDPM / DDIM, issue 29) denoise the whole chunk at one level, so
they train with one k ~ U{1 … N} per sample (train.level_mode "sequence", sequence_levels).
"""
from __future__ import annotations

from typing import Optional

import torch

LINEAR_FRACTION = 0.8  # docs/design.md: 80 % linear, 20 % independent
LEVEL_MODES = ("streaming", "sequence")  # train.level_mode: sample_levels | sequence_levels


def check_levels_config(num_levels: int, action_horizon: int) -> None:
    if action_horizon < 1 or num_levels < 1 or num_levels % action_horizon != 0:
        raise ValueError(
            f"num_levels ({num_levels}) must be a positive multiple of action_horizon ({action_horizon})")


def linear_levels(batch: int, action_horizon: int, num_levels: int,
                  generator: Optional[torch.Generator] = None) -> torch.Tensor:
    """k_i = (i+1)·N/T_a − j, one j ~ U{0 … N/T_a − 1} per sample. [B, T_a] int64, values in 1..N."""
    check_levels_config(num_levels, action_horizon)
    step = num_levels // action_horizon
    j = torch.randint(0, step, (batch, 1), generator=generator)
    i = torch.arange(action_horizon).unsqueeze(0)
    return (i + 1) * step - j


def independent_levels(batch: int, action_horizon: int, num_levels: int,
                       generator: Optional[torch.Generator] = None) -> torch.Tensor:
    """k_i ~ U{1 … N} independently per action. [B, T_a] int64."""
    check_levels_config(num_levels, action_horizon)
    return torch.randint(1, num_levels + 1, (batch, action_horizon), generator=generator)


def sample_levels(batch: int, action_horizon: int, num_levels: int,
                  linear_fraction: float = LINEAR_FRACTION,
                  generator: Optional[torch.Generator] = None) -> torch.Tensor:
    """Mix of the two schemes: each sample is "linear" with probability `linear_fraction`."""
    if not 0.0 <= linear_fraction <= 1.0:
        raise ValueError(f"linear_fraction must be in [0, 1], got {linear_fraction}")
    lin = linear_levels(batch, action_horizon, num_levels, generator)
    ind = independent_levels(batch, action_horizon, num_levels, generator)
    use_lin = torch.rand((batch, 1), generator=generator) < linear_fraction
    return torch.where(use_lin, lin, ind)


def sequence_levels(batch: int, action_horizon: int, num_levels: int,
                    generator: Optional[torch.Generator] = None) -> torch.Tensor:
    """One k ~ U{1 … N} per sample for every action of the chunk (DDPM training). [B, T_a] int64.
    No N % T_a condition: full-sequence sampling never staggers the levels."""
    if action_horizon < 1 or num_levels < 1:
        raise ValueError(f"need num_levels >= 1 and action_horizon >= 1, got {num_levels}, {action_horizon}")
    k = torch.randint(1, num_levels + 1, (batch, 1), generator=generator)
    return k.expand(batch, action_horizon).contiguous()
