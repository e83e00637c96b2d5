"""Full-sequence (chunk) sampling with the PyTorch DiT: the DDPM / DDIM baselines of
docs/design.md ("Baselines"), mirroring hdc::Controller's tick rule step by step.

One plan: every action of the chunk at the same level; mem = encode(history) of the planning
tick; x_N = z ~ N(0, I) (stochastic; float64 normal rounded to float32) or 0 (deterministic).
Levels: ddpm k = N, N-1, ..., 1 (each to k-1); ddim with S steps, J = N/S: k = N, N-J, ..., J
(each to k-J). Per step: pred = decode(mem, x, [k]*T_a); x̂0 = clip(pred) (x0 prediction) or
epsilon_to_x0(x, pred, k) (epsilon prediction, clipped);
  ddpm: x <- c0·x̂0 + ct·x (+ σ·z when stochastic, s > 0, σ > 0), (c0, ct, σ) = posterior(k, s);
  ddim: ε̂ = (x − √ᾱ_k x̂0)/√(1−ᾱ_k), x <- √ᾱ_s x̂0 + √(1−ᾱ_s) ε̂ (s = 0: x <- x̂0);
float64 per element, rounded to float32, as hdc::NoiseSchedule does.

Tick rule: step(obs) appends obs to the history; when no plan is pending (after reset, or
`execute` actions of the plan used) it plans; it returns plan action [used++], denormalized.
reset(obs) fills the history and drops the plan.

The C++ runtime draws its noise from its own generator (hdc::Rng), so only the deterministic
sampling ("sampling": "deterministic") reproduces the C++ action sequence.
"""
from __future__ import annotations

import math
from typing import Optional

import torch

from .model import DiT
from .schedule import NoiseSchedule

SAMPLERS = ("ddpm", "ddim")


def level_sequence(num_levels: int, sampler: str, steps: int) -> list[tuple[int, int]]:
    """The (k, s) jumps of one plan."""
    n = num_levels
    if sampler == "ddpm":
        if steps != n:
            raise ValueError(f"steps ({steps}) must equal num_levels ({n}) for sampler 'ddpm'")
        return [(k, k - 1) for k in range(n, 0, -1)]
    if sampler == "ddim":
        if not (isinstance(steps, int) and 1 <= steps <= n and n % steps == 0):
            raise ValueError(f"steps ({steps!r}) must be in 1..{n} and divide num_levels ({n}) for sampler 'ddim'")
        j = n // steps
        return [(k, k - j) for k in range(n, 0, -j)]
    raise ValueError(f"sampler must be one of {SAMPLERS}, got {sampler!r}")


class ChunkPolicy:
    def __init__(self, model: DiT, schedule: NoiseSchedule, sampler: str = "ddpm", steps: Optional[int] = None,
                 execute: int = 1, stochastic: bool = True, generator: Optional[torch.Generator] = None) -> None:
        c = model.config
        if steps is None:
            steps = schedule.num_levels
        self.jumps = level_sequence(schedule.num_levels, sampler, steps)
        if not (isinstance(execute, int) and 1 <= execute <= c.action_horizon):
            raise ValueError(f"execute ({execute!r}) must be in 1..action_horizon ({c.action_horizon})")
        self.model, self.schedule = model.eval(), schedule
        self.sampler, self.steps, self.execute = sampler, steps, execute
        self.stochastic, self.generator = stochastic, generator
        self.history: Optional[torch.Tensor] = None  # [T_o, obs_dim], normalized
        self.plan: Optional[torch.Tensor] = None     # [T_a, action_dim], normalized
        self.used = 0
        self.denoiser_calls = 0  # total decode calls (the runtime's counter)

    @classmethod
    def from_config(cls, model: DiT, config: dict, **kw) -> "ChunkPolicy":
        inf = config["inference"]
        kw.setdefault("sampler", inf["sampler"])
        kw.setdefault("steps", inf["steps"])
        kw.setdefault("execute", inf["execute"])
        kw.setdefault("stochastic", inf.get("sampling", "stochastic") == "stochastic")
        return cls(model, NoiseSchedule(config["schedule"]), **kw)

    def _normalize(self, obs) -> torch.Tensor:
        obs = torch.as_tensor(obs, dtype=torch.float32).reshape(-1)
        if obs.numel() != self.model.config.obs_dim:
            raise ValueError(f"obs has {obs.numel()} values, expected obs_dim = {self.model.config.obs_dim}")
        return self.model.norm.normalize_obs(obs)

    def reset(self, obs) -> None:
        self.history = self._normalize(obs).expand(self.model.config.obs_horizon, -1).clone()
        self.plan, self.used = None, 0

    def _noise(self, shape) -> torch.Tensor:
        return torch.randn(shape, generator=self.generator, dtype=torch.float64)

    @torch.no_grad()
    def sample(self, history: torch.Tensor) -> torch.Tensor:
        """One plan [T_a, action_dim] (normalized) from a normalized history [T_o, obs_dim]."""
        c, sch = self.model.config, self.schedule
        shape = (c.action_horizon, c.action_dim)
        x = self._noise(shape).float() if self.stochastic else torch.zeros(shape)
        mem = self.model.encode(history[None])
        for k, s in self.jumps:
            lv = torch.full((1, c.action_horizon), k, dtype=torch.long)
            pred = self.model.decode(mem, x[None], lv)[0]
            self.denoiser_calls += 1
            x0 = sch.epsilon_to_x0(x, pred, lv[0]) if c.prediction == "epsilon" else sch.clip(pred)
            x0d, xd = x0.double(), x.double()
            if self.sampler == "ddpm":
                c0, ct, sigma = sch.posterior(k, s)
                v = c0 * x0d + ct * xd
                if self.stochastic and s > 0 and sigma > 0:
                    v = v + sigma * self._noise(shape)
                x = v.float()
            elif s == 0:
                x = x0.clone()
            else:
                ra, rb = math.sqrt(float(sch.alpha_bar[k])), math.sqrt(sch.one_minus_alpha_bar(k))
                sa, sb = math.sqrt(float(sch.alpha_bar[s])), math.sqrt(sch.one_minus_alpha_bar(s))
                eps = (xd - ra * x0d) / rb
                x = (sa * x0d + sb * eps).float()
        return x

    @torch.no_grad()
    def step(self, obs) -> torch.Tensor:
        """One tick: raw obs in, raw action [action_dim] out."""
        if self.history is None:
            raise RuntimeError("step() before reset()")
        self.history = torch.cat([self.history[1:], self._normalize(obs)[None]])
        if self.plan is None or self.used >= self.execute:
            self.plan, self.used = self.sample(self.history), 0
        a = self.plan[self.used].clone()
        self.used += 1
        return self.model.norm.denormalize_act(a)
