"""Observation noise as a training-time augmentation: the same law as hdc::ObservationNoise
(sim/obs_noise.h), obs[i] += U(-1, 1) * scale(term of i) * level, drawn on the fly for a
fraction of the training windows (TrainConfig.obs_noise_fraction / obs_noise_level). The terms,
their sizes and scales are the library's (observation_layout.py, read from its generated JSON).

Why: the paper's stage 2 (fine-tuning on observation-noise rollouts only) cost clean precision
and made the closed loop fall on this machine's models (docs/results.md, recipe ablation);
noising part of the stage-1 batches keeps clean and noisy inputs in one training distribution.
"""
from __future__ import annotations

from typing import Optional, Sequence

import torch

from . import observation_layout as layout

# The noise groups and their scales (hdc::kObservationNoiseGroups), in layout order.
SCALES = layout.NOISE_SCALES


def scale_vector(obs_dim: int, num_joints: int, optional: Sequence[str] = (),
                 terms: Sequence[str] = ()) -> torch.Tensor:
    """Per-element scale for an observation of obs_dim floats in the library's layout (the goal
    set's size follows from obs_dim); the optional terms present (latency, previous action) are
    not sensor readings, so no noise. terms: noise only these SCALES names (empty: all)."""
    nb = layout.goal_bodies(obs_dim, num_joints, optional)
    return torch.tensor(layout.noise_scales(num_joints, nb, optional, terms), dtype=torch.float32)


class ObservationNoise:
    """Adds noise at `level` to each window [T_o, obs_dim] of a batch with probability `fraction`
    (every observation of a chosen window, independently per element, as at run time where
    each tick's observation is noised once)."""

    def __init__(self, obs_dim: int, num_joints: int, fraction: float, level: float, optional: Sequence[str] = (),
                 terms: Sequence[str] = ()):
        if not 0.0 <= fraction <= 1.0:
            raise ValueError(f"obs_noise_fraction must be in [0, 1], got {fraction}")
        if not level >= 0.0:
            raise ValueError(f"obs_noise_level must be >= 0, got {level}")
        self.scale = scale_vector(obs_dim, num_joints, optional, terms) * level
        self.fraction = fraction

    @property
    def enabled(self) -> bool:
        return self.fraction > 0.0 and bool(self.scale.max() > 0)

    def _offsets(self, obs: torch.Tensor, gen: torch.Generator) -> torch.Tensor:
        """U(-1, 1) · scale · level for every value of obs [..., obs_dim]."""
        u = torch.rand(obs.shape, generator=gen, dtype=obs.dtype) * 2.0 - 1.0
        return u * self.scale.to(obs.dtype)

    def noise_all(self, obs: torch.Tensor, gen: torch.Generator) -> torch.Tensor:
        """obs [..., obs_dim] -> a new tensor with every observation noised (no fraction drawn),
        e.g. a replayed episode, one row per tick."""
        return obs + self._offsets(obs, gen)

    def __call__(self, obs: torch.Tensor, gen: torch.Generator) -> torch.Tensor:
        """obs [B, T_o, obs_dim] (CPU) -> a new tensor; draws from `gen` only when enabled."""
        if not self.enabled:
            return obs
        b = obs.shape[0]
        chosen = (torch.rand(b, generator=gen) < self.fraction).to(obs.dtype)
        return obs + self._offsets(obs, gen) * chosen.view(b, 1, 1)


def make(obs_dim: int, num_joints: int, fraction: float, level: float,
         optional: Sequence[str] = (), terms: Sequence[str] = ()) -> Optional[ObservationNoise]:
    """None when the recipe asks for no augmentation (so the noise streams stay as before).
    optional: the optional observation terms the observations end with (dataset.EXTRA_TERMS)."""
    aug = ObservationNoise(obs_dim, num_joints, fraction, level, optional, terms)
    return aug if aug.enabled else None
