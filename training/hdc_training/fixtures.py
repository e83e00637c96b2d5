"""Writes parity fixtures for the C++ runtime: random models + inputs + PyTorch outputs.

For each model NAME it writes DIR/NAME.safetensors (the model, via export_safetensors) and
DIR/NAME.cases.safetensors with F32 tensors
  obs [B, T_o, obs_dim], noisy [B, T_a, action_dim], levels [B, T_a]  (normalized network inputs,
  random per-action levels in [0, N]), out [B, T_a, action_dim] (the PyTorch forward),
  stream_obs [ticks + 1, obs_dim] (raw; the first resets), stream_actions [ticks, action_dim]
  (raw actions of StreamingPolicy with stochastic=False and the model's evals_per_tick).

Usage: python3 -m hdc_training.fixtures --out DIR [--set tiny|paper|all]
"""
from __future__ import annotations

import argparse
import os
from typing import Dict, List

import torch

from . import safetensors_io
from .export import export_safetensors
from .model import DiT, DiTConfig
from .schedule import NoiseSchedule
from .streaming import StreamingPolicy

SETS: Dict[str, List[dict]] = {
    # Odd sizes on purpose: they exercise the runtime's row padding and T_o != T_a.
    "tiny": [
        dict(name="tiny_x0", seed=11,
             model=DiTConfig(obs_dim=7, action_dim=3, obs_horizon=2, action_horizon=4, d_model=16, n_heads=2,
                             n_enc_layers=2, n_dec_layers=2, ffn_dim=24, prediction="x0"),
             schedule=dict(num_levels=8, beta_schedule="linear", beta_start=1e-4, beta_end=0.02, clip_sample=0.0),
             inference=dict(evals_per_tick=1, primer="zero")),
        dict(name="tiny_eps", seed=12,
             model=DiTConfig(obs_dim=5, action_dim=4, obs_horizon=3, action_horizon=2, d_model=16, n_heads=4,
                             n_enc_layers=1, n_dec_layers=2, ffn_dim=20, prediction="epsilon"),
             schedule=dict(num_levels=8, beta_schedule="squaredcos_cap_v2", beta_start=1e-4, beta_end=0.02,
                           clip_sample=3.0),
             inference=dict(evals_per_tick=2, primer="zero")),
    ],
    "paper": [
        dict(name="paper_x0", seed=21, model=DiTConfig(prediction="x0"),
             schedule=dict(num_levels=16, beta_schedule="squaredcos_cap_v2", beta_start=1e-4, beta_end=0.02,
                           clip_sample=0.0),
             inference=dict(evals_per_tick=1, primer="zero")),
        # Linear betas here: with squaredcos_cap_v2, ᾱ_16 ≈ 1e-5 and ε → x̂_0 divides by √ᾱ_16 ≈ 3e-3,
        # amplifying float32 rounding ~300× (streaming differs by ~4e-4 at paper size, purely from
        # conditioning). The tiny epsilon fixture covers squaredcos_cap_v2 with clipping.
        dict(name="paper_eps", seed=22, model=DiTConfig(prediction="epsilon"),
             schedule=dict(num_levels=16, beta_schedule="linear", beta_start=1e-4, beta_end=0.02,
                           clip_sample=0.0),
             inference=dict(evals_per_tick=2, primer="zero")),
    ],
}


def random_model(config: DiTConfig, seed: int) -> DiT:
    """A DiT with every parameter random (LayerNorm gains and biases too) and random statistics,
    so that parity exercises every weight."""
    torch.manual_seed(seed)
    m = DiT(config)
    with torch.no_grad():
        for name, p in m.named_parameters():
            if "norm" in name or name.startswith("ln_f"):
                p.copy_((1.0 if name.endswith("weight") else 0.0) + 0.2 * torch.randn(p.shape))
            elif name.endswith("pos_emb"):
                p.copy_(0.5 * torch.randn(p.shape))
            elif name.endswith("bias"):
                p.copy_(0.1 * torch.randn(p.shape))
        c = config
        m.norm.set(torch.randn(c.obs_dim), 0.5 + 1.5 * torch.rand(c.obs_dim),
                   torch.randn(c.action_dim), 0.5 + 1.5 * torch.rand(c.action_dim))
    return m.eval()


@torch.no_grad()
def write_fixture(spec: dict, out_dir: str, batch: int = 6, ticks: int = 50) -> None:
    cfg: DiTConfig = spec["model"]
    m = random_model(cfg, spec["seed"])
    path = os.path.join(out_dir, spec["name"] + ".safetensors")
    hdc_config = export_safetensors(m, path, spec["schedule"], spec["inference"])
    g = torch.Generator().manual_seed(spec["seed"] + 1000)
    n = spec["schedule"]["num_levels"]
    obs = torch.randn(batch, cfg.obs_horizon, cfg.obs_dim, generator=g)
    noisy = torch.randn(batch, cfg.action_horizon, cfg.action_dim, generator=g)
    levels = torch.randint(0, n + 1, (batch, cfg.action_horizon), generator=g)
    levels[0] = torch.arange(cfg.action_horizon) % (n + 1)  # include level 0
    levels[1] = n
    out = m(obs, noisy, levels)

    # A slowly varying raw observation stream around the statistics.
    t = torch.arange(ticks + 1, dtype=torch.float32)[:, None]
    phase = torch.rand(cfg.obs_dim, generator=g) * 6.28
    stream_obs = m.norm.obs_mean + m.norm.obs_std * torch.sin(0.2 * t + phase)
    pol = StreamingPolicy.from_config(m, hdc_config, stochastic=False)
    pol.reset(stream_obs[0])
    actions = torch.stack([pol.step(stream_obs[i + 1]) for i in range(ticks)])

    cases = {"obs": obs, "noisy": noisy, "levels": levels.float(), "out": out,
             "stream_obs": stream_obs, "stream_actions": actions}
    safetensors_io.save(cases, os.path.join(out_dir, spec["name"] + ".cases.safetensors"),
                        {"ticks": str(ticks), "source": "hdc_training.fixtures"})


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("--set", choices=["tiny", "paper", "all"], default="all")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    torch.set_num_threads(1)
    specs = SETS["tiny"] + SETS["paper"] if args.set == "all" else SETS[args.set]
    for spec in specs:
        write_fixture(spec, args.out)
        print(f"wrote {spec['name']} to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
