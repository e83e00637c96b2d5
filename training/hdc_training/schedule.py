"""The noise schedule of docs/design.md ("Noise schedule"), same formulas as include/hdc/schedule.h.

ᾱ is kept in float64; the element-wise operations accept float32 tensors and combine in float64
before rounding back, as the C++ runtime does.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

import torch

BETA_SCHEDULES = ("linear", "squaredcos_cap_v2")


@dataclass
class ScheduleConfig:
    """The "schedule" object of hdc.config."""

    num_levels: int = 16
    beta_schedule: str = "squaredcos_cap_v2"
    beta_start: float = 0.0001
    beta_end: float = 0.02
    clip_sample: float = 0.0

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "ScheduleConfig":
        names = {f.name for f in fields(cls)}
        unknown, missing = sorted(set(d) - names), sorted(names - set(d))
        if unknown:
            raise ValueError(f"hdc.config schedule: unknown key(s) {unknown}")
        if missing:
            raise ValueError(f"hdc.config schedule: missing key(s) {missing}")
        return cls(**d)


class NoiseSchedule:
    def __init__(self, config: ScheduleConfig | dict) -> None:
        if isinstance(config, dict):
            config = ScheduleConfig.from_dict(config)
        self.config = config
        n = config.num_levels
        if not isinstance(n, int) or n < 1:
            raise ValueError(f"schedule.num_levels must be a positive integer, got {n!r}")
        if config.beta_schedule == "linear":
            b0, b1 = config.beta_start, config.beta_end
            if not (0 < b0 <= b1 < 1):
                raise ValueError(f"schedule: need 0 < beta_start <= beta_end < 1, got {b0}, {b1}")
            betas = [b0] if n == 1 else [b0 + (i - 1) * (b1 - b0) / (n - 1) for i in range(1, n + 1)]
        elif config.beta_schedule == "squaredcos_cap_v2":
            def abar(t: float) -> float:
                return math.cos((t + 0.008) / 1.008 * math.pi / 2) ** 2

            betas = [min(1.0 - abar(i / n) / abar((i - 1) / n), 0.999) for i in range(1, n + 1)]
        else:
            raise ValueError(f"schedule.beta_schedule must be one of {BETA_SCHEDULES}, got {config.beta_schedule!r}")
        if not (config.clip_sample >= 0 and math.isfinite(config.clip_sample)):
            raise ValueError(f"schedule.clip_sample must be finite and >= 0, got {config.clip_sample}")
        self.betas = [0.0] + betas  # betas[i] = β_i, β_0 = 0
        log_ab = [0.0]
        for b in betas:
            log_ab.append(log_ab[-1] + math.log1p(-b))
        self.log_alpha_bar = log_ab
        ab = [1.0]  # ᾱ as the running product, exactly as schedule.h forms it
        for b in betas:
            ab.append(ab[-1] * (1.0 - b))
        self.alpha_bar = torch.tensor(ab, dtype=torch.float64)

    @property
    def num_levels(self) -> int:
        return self.config.num_levels

    def one_minus_alpha_bar(self, k: int) -> float:
        return -math.expm1(self.log_alpha_bar[k])

    def posterior(self, k: int, s: int) -> tuple[float, float, float]:
        """(c0, ct, σ) of the jump k -> s, 0 <= s < k <= N (ratios via Σ log1p(-β), as in C++)."""
        if not (0 <= s < k <= self.num_levels):
            raise ValueError(f"posterior needs 0 <= to < from <= {self.num_levels}, got from {k} to {s}")
        log_ratio = sum(math.log1p(-self.betas[i]) for i in range(s + 1, k + 1))
        ratio, one_minus_ratio = math.exp(log_ratio), -math.expm1(log_ratio)
        a_s = float(self.alpha_bar[s])
        om_k, om_s = self.one_minus_alpha_bar(k), self.one_minus_alpha_bar(s)
        c0 = math.sqrt(a_s) * one_minus_ratio / om_k
        ct = math.sqrt(ratio) * om_s / om_k
        var = om_s / om_k * one_minus_ratio
        return c0, ct, (math.sqrt(var) if var > 0 else 0.0)

    def _coef(self, levels: torch.Tensor, fn) -> torch.Tensor:
        return torch.tensor([fn(int(k)) for k in levels.reshape(-1)], dtype=torch.float64).reshape(levels.shape)

    def sqrt_alpha_bar(self, levels: torch.Tensor) -> torch.Tensor:
        return self._coef(levels, lambda k: math.sqrt(float(self.alpha_bar[k])))

    def sqrt_one_minus_alpha_bar(self, levels: torch.Tensor) -> torch.Tensor:
        return self._coef(levels, lambda k: math.sqrt(self.one_minus_alpha_bar(k)))

    def add_noise(self, x0: torch.Tensor, eps: torch.Tensor, levels: torch.Tensor) -> torch.Tensor:
        """x_k = √ᾱ_k x0 + √(1-ᾱ_k) ε; levels broadcast over the trailing feature dimension."""
        a = self.sqrt_alpha_bar(levels).to(x0.device)[..., None]
        b = self.sqrt_one_minus_alpha_bar(levels).to(x0.device)[..., None]
        return (a * x0.double() + b * eps.double()).to(x0.dtype)

    def epsilon_to_x0(self, xk: torch.Tensor, eps: torch.Tensor, levels: torch.Tensor) -> torch.Tensor:
        a = self.sqrt_alpha_bar(levels).to(xk.device)[..., None]
        b = self.sqrt_one_minus_alpha_bar(levels).to(xk.device)[..., None]
        return self.clip(((xk.double() - b * eps.double()) / a).to(xk.dtype))

    def x0_to_epsilon(self, xk: torch.Tensor, x0: torch.Tensor, levels: torch.Tensor) -> torch.Tensor:
        a = self.sqrt_alpha_bar(levels).to(xk.device)[..., None]
        b = self.sqrt_one_minus_alpha_bar(levels).to(xk.device)[..., None]
        return ((xk.double() - a * x0.double()) / b).to(xk.dtype)

    def clip(self, x: torch.Tensor) -> torch.Tensor:
        c = self.config.clip_sample
        return x if c <= 0 else x.clamp(-c, c)
