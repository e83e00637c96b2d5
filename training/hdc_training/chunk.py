"""Full-sequence (chunk) sampling with the PyTorch DiT: the DDPM / DDIM baselines of
docs/design.md ("Baselines"), mirroring hdc::Controller's tick rule step by step.

One plan: every action of the chunk at the same level; mem = encode(history) of the planning
tick; x_N = z ~ N(0, I) (stochastic; float64 normal rounded to float32) or 0 (deterministic).
Levels (both samplers) with S steps, J = N/S: k = N, N-J, ..., J
(each to k-J). Per step: pred = decode(mem, x, [k]*T_a); x̂0 = clip(pred) (x0 prediction) or
epsilon_to_x0(x, pred, k) (epsilon prediction, clipped);
  ddpm: x <- c0·x̂0 + ct·x (+ σ·z when stochastic, s > 0, σ > 0), (c0, ct, σ) = posterior(k, s);
  ddim: ε̂ = (x − √ᾱ_k x̂0)/√(1−ᾱ_k), x <- √ᾱ_s x̂0 + √(1−ᾱ_s) ε̂ (s = 0: x <- x̂0);
float64 per element, rounded to float32, as hdc::NoiseSchedule does.

Tick rule: step(obs) appends obs to the history; when no plan is pending (after reset, or
`execute` actions of the plan used) it plans; it returns plan action [used++], denormalized.
reset(obs) fills the history and drops the plan.

Noise: a torch.Generator (any stream), or hdc_seed=S: HdcRng, the C++ runtime's own generator
(include/hdc/rng.h: xoshiro256** seeded through splitmix64, Marsaglia's polar method) re-seeded
with S at every reset, drawn in the runtime's order (x_N row-major, then each DDPM step's σ·z
row-major) — so stochastic sampling reproduces hdc::Controller with ControllerParams.seed = S.
"""
from __future__ import annotations

import math
from typing import Optional

import torch

from .model import DiT
from .schedule import NoiseSchedule

SAMPLERS = ("ddpm", "ddim")
_M64 = (1 << 64) - 1


class HdcRng:
    """hdc::Rng (include/hdc/rng.h) bit for bit: the same seed gives the same doubles."""

    def __init__(self, seed: int = 0) -> None:
        self.reseed(seed)

    def reseed(self, seed: int) -> None:
        x = seed & _M64
        s = []
        for _ in range(4):  # splitmix64
            x = (x + 0x9E3779B97F4A7C15) & _M64
            z = x
            z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _M64
            z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _M64
            s.append(z ^ (z >> 31))
        self.s = s
        self.spare: Optional[float] = None

    @staticmethod
    def _rotl(x: int, k: int) -> int:
        return ((x << k) | (x >> (64 - k))) & _M64

    def next_u64(self) -> int:
        s = self.s
        result = (self._rotl((s[1] * 5) & _M64, 7) * 9) & _M64
        t = (s[1] << 17) & _M64
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = self._rotl(s[3], 45)
        return result

    def uniform(self) -> float:
        return (self.next_u64() >> 11) * 2.0 ** -53

    def normal(self) -> float:
        if self.spare is not None:
            v, self.spare = self.spare, None
            return v
        while True:
            u = 2.0 * self.uniform() - 1.0
            v = 2.0 * self.uniform() - 1.0
            s = u * u + v * v
            if 0.0 < s < 1.0:
                break
        m = math.sqrt(-2.0 * math.log(s) / s)
        self.spare = v * m
        return u * m

    def normals(self, shape) -> torch.Tensor:
        n = math.prod(shape)
        return torch.tensor([self.normal() for _ in range(n)], dtype=torch.float64).reshape(shape)


def level_sequence(num_levels: int, sampler: str, steps: int) -> list[tuple[int, int]]:
    """The (k, s) jumps of one plan."""
    n = num_levels
    if sampler in ("ddpm", "ddim"):  # both stride the N levels by J = N / steps
        if not (isinstance(steps, int) and 1 <= steps <= n and n % steps == 0):
            raise ValueError(f"steps ({steps!r}) must be in 1..{n} and divide num_levels ({n}) for sampler {sampler!r}")
        j = n // steps
        return [(k, k - j) for k in range(n, 0, -j)]
    raise ValueError(f"sampler must be one of {SAMPLERS}, got {sampler!r}")


class ChunkPolicy:
    def __init__(self, model: DiT, schedule: NoiseSchedule, sampler: str = "ddpm", steps: Optional[int] = None,
                 execute: int = 1, stochastic: bool = True, generator: Optional[torch.Generator] = None,
                 hdc_seed: Optional[int] = None) -> None:
        c = model.config
        if steps is None:
            steps = schedule.num_levels
        self.jumps = level_sequence(schedule.num_levels, sampler, steps)
        if not (isinstance(execute, int) and 1 <= execute <= c.action_horizon):
            raise ValueError(f"execute ({execute!r}) must be in 1..action_horizon ({c.action_horizon})")
        self.model, self.schedule = model.eval(), schedule
        self.sampler, self.steps, self.execute = sampler, steps, execute
        self.stochastic, self.generator = stochastic, generator
        self.hdc_seed = hdc_seed
        self.rng = HdcRng(hdc_seed) if hdc_seed is not None else None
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
        return self.model.norm.normalize_frame(obs)

    def reset(self, obs) -> None:
        self.history = self._normalize(obs).expand(self.model.config.obs_horizon, -1).clone()
        self.plan, self.used = None, 0
        if self.rng is not None:  # the runtime re-seeds at every reset
            self.rng.reseed(self.hdc_seed)

    def _noise(self, shape) -> torch.Tensor:
        if self.rng is not None:
            return self.rng.normals(shape)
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
