"""Observation noise as a training-time augmentation: the same law as hdc::ObservationNoise
(hdc/obs_noise.h), obs[i] += U(-1, 1) * scale(term of i) * level, drawn on the fly for a
fraction of the training windows (TrainConfig.obs_noise_fraction / obs_noise_level).

Why: the paper's stage 2 (fine-tuning on observation-noise rollouts only) cost clean precision
and made the closed loop fall on this machine's models (docs/results.md, recipe ablation);
noising part of the stage-1 batches keeps clean and noisy inputs in one training distribution.
"""
from __future__ import annotations

from typing import Optional, Sequence

import torch

# hdc::ObservationNoiseScales (docs/robot.md "Observation noise"): per-term scales of one observation vector.
SCALES = {"dof_pos": 0.01, "dof_vel": 0.1, "ang_vel": 0.5, "gravity": 0.1, "goal": 0.05}


def scale_vector(obs_dim: int, num_joints: int, extra_dims: int = 0,
                 terms: Sequence[str] = ()) -> torch.Tensor:
    """Per-element scale for the docs/design.md layout [q (J), q̇ (J), ω (3), gravity (3), goal, extra];
    the last extra_dims values are the optional terms (latency, previous action): not sensor
    readings, so no noise. terms: noise only these SCALES names (empty: all)."""
    unknown = [t for t in terms if t not in SCALES]
    if unknown:
        raise ValueError(f"unknown observation noise terms {unknown} (expected {', '.join(SCALES)})")
    scale = {k: (v if not terms or k in terms else 0.0) for k, v in SCALES.items()}
    state_dim = 2 * num_joints + 6
    if num_joints <= 0 or extra_dims < 0 or obs_dim - extra_dims <= state_dim:
        raise ValueError(f"observation of {obs_dim} floats cannot hold {num_joints} joints, ω, gravity and a goal")
    s = torch.empty(obs_dim)
    s[:num_joints] = scale["dof_pos"]
    s[num_joints:2 * num_joints] = scale["dof_vel"]
    s[2 * num_joints:2 * num_joints + 3] = scale["ang_vel"]
    s[2 * num_joints + 3:state_dim] = scale["gravity"]
    s[state_dim:] = scale["goal"]
    if extra_dims:
        s[obs_dim - extra_dims:] = 0.0
    return s


class ObservationNoise:
    """Adds noise at `level` to each window [T_o, obs_dim] of a batch with probability `fraction`
    (every observation of a chosen window, independently per element, as at run time where
    each tick's observation is noised once)."""

    def __init__(self, obs_dim: int, num_joints: int, fraction: float, level: float, extra_dims: int = 0,
                 terms: Sequence[str] = ()):
        if not 0.0 <= fraction <= 1.0:
            raise ValueError(f"obs_noise_fraction must be in [0, 1], got {fraction}")
        if not level >= 0.0:
            raise ValueError(f"obs_noise_level must be >= 0, got {level}")
        self.scale = scale_vector(obs_dim, num_joints, extra_dims, terms) * level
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
         extra_dims: int = 0, terms: Sequence[str] = ()) -> Optional[ObservationNoise]:
    """None when the recipe asks for no augmentation (so the noise streams stay as before)."""
    aug = ObservationNoise(obs_dim, num_joints, fraction, level, extra_dims, terms)
    return aug if aug.enabled else None
