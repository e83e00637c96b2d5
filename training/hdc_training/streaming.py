"""Streaming inference (Algorithm 1, docs/design.md "Streaming inference") with the PyTorch DiT.

Mirrors hdc::Controller step by step — float32 network, float64 schedule arithmetic rounded to
float32 per element — so that with stochastic=False (σ = 0, zero primed/appended actions: the
"deterministic" inference.sampling) the C++ runtime reproduces its action sequence.
from_config follows the file's inference.sampling unless told otherwise.
"""
from __future__ import annotations

import math
from typing import Optional

import torch

from .model import DiT
from .schedule import NoiseSchedule


class StreamingPolicy:
    def __init__(self, model: DiT, schedule: NoiseSchedule, evals_per_tick: int = 1, primer: str = "zero",
                 stochastic: bool = True, generator: Optional[torch.Generator] = None) -> None:
        c = model.config
        n, ta = schedule.num_levels, c.action_horizon
        if n % ta != 0:
            raise ValueError(f"num_levels N = {n} is not a multiple of action_horizon T_a = {ta}")
        if evals_per_tick < 1 or (n // ta) % evals_per_tick != 0:
            raise ValueError(f"evals_per_tick E = {evals_per_tick} must be >= 1 and divide N/T_a = {n // ta}")
        if primer not in ("zero", "noise"):
            raise ValueError(f"primer must be 'zero' or 'noise', got {primer!r}")
        self.model, self.schedule = model.eval(), schedule
        self.evals_per_tick, self.primer, self.stochastic = evals_per_tick, primer, stochastic
        self.generator = generator
        self.jump = n // (ta * evals_per_tick)
        self.history: Optional[torch.Tensor] = None  # [T_o, obs_dim], normalized
        self.x = torch.zeros(ta, c.action_dim)
        self.levels = [(i + 1) * (n // ta) for i in range(ta)]

    @classmethod
    def from_config(cls, model: DiT, config: dict, **kw) -> "StreamingPolicy":
        inf = config["inference"]
        kw.setdefault("evals_per_tick", inf["evals_per_tick"])
        kw.setdefault("primer", inf["primer"])
        kw.setdefault("stochastic", inf.get("sampling", "stochastic") == "stochastic")
        return cls(model, NoiseSchedule(config["schedule"]), **kw)

    def _fresh(self, level: int) -> torch.Tensor:
        ad = self.model.config.action_dim
        if not self.stochastic:
            return torch.zeros(ad)
        scale = 1.0 if self.primer == "noise" else math.sqrt(self.schedule.one_minus_alpha_bar(level))
        z = torch.randn(ad, generator=self.generator, dtype=torch.float64)
        return (scale * z).float()

    def _normalize(self, obs) -> torch.Tensor:
        return self.model.norm.normalize_frame(obs)

    def reset(self, obs) -> None:
        frame = self._normalize(obs)
        c = self.model.config
        self.history = frame.expand(c.obs_horizon, -1).clone()
        n, ta = self.schedule.num_levels, c.action_horizon
        self.levels = [(i + 1) * (n // ta) for i in range(ta)]
        self.x = torch.stack([self._fresh(k) for k in self.levels])

    @torch.no_grad()
    def step(self, obs) -> torch.Tensor:
        """One tick: raw obs in, raw action [action_dim] out."""
        if self.history is None:
            raise RuntimeError("step() before reset()")
        frame = self._normalize(obs)
        self.history = torch.cat([self.history[1:], frame[None]])
        mem = self.model.encode(self.history[None])  # once per tick
        sch, pred_eps = self.schedule, self.model.config.prediction == "epsilon"
        for _ in range(self.evals_per_tick):
            lv = torch.tensor(self.levels, dtype=torch.long)
            pred = self.model.decode(mem, self.x[None], lv[None])[0]
            x0 = sch.epsilon_to_x0(self.x, pred, lv) if pred_eps else sch.clip(pred)
            new = torch.empty_like(self.x)
            for i, k in enumerate(self.levels):
                s = k - self.jump
                c0, ct, sigma = sch.posterior(k, s)
                v = c0 * x0[i].double() + ct * self.x[i].double()
                if self.stochastic and s > 0 and sigma > 0:
                    v = v + sigma * torch.randn(v.shape, generator=self.generator, dtype=torch.float64)
                new[i] = v.float()
                self.levels[i] = s
            self.x = new
        action_n = self.x[0].clone()
        self.x = torch.cat([self.x[1:], self._fresh(sch.num_levels)[None]])
        self.levels = self.levels[1:] + [sch.num_levels]
        return self.model.norm.denormalize_act(action_n)
