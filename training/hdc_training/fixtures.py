"""Writes parity fixtures for the C++ runtime: random models + inputs + PyTorch outputs.

For each model NAME it writes DIR/NAME.safetensors (the model, via export_safetensors) and
DIR/NAME.cases.safetensors with F32 tensors
  obs [B, T_o, obs_dim], noisy [B, T_a, action_dim], levels [B, T_a]  (normalized network inputs,
  random per-action levels in [0, N]), out [B, T_a, action_dim] (the PyTorch forward),
  stream_obs [ticks + 1, obs_dim] (raw; the first resets), stream_actions [ticks, action_dim]
  (raw actions of StreamingPolicy with stochastic=False and the model's evals_per_tick).

Set "baselines" writes the tiny models of the other kinds (docs/design.md, "Baselines"): an
MLP (cases obs [B, T_o, obs_dim], out [B, action_dim], stream_obs, stream_actions of MLPPolicy)
and DiTs with inference.sampler ddpm (x0 and epsilon prediction) and ddim (cases as for the
DiT, stream_actions of ChunkPolicy with stochastic=False; the C++ runtime draws its noise from
its own generator, hdc::Rng; ChunkPolicy(hdc_seed=7) reproduces it, so the ddpm / ddim cases
also hold stream_actions_stochastic, the stochastic stream of a controller with seed 7).

Set "h1" instead writes small random models shaped for the H1 (hdc.config "observation" from
robots/h1/h1.json, action statistics = the home pose) and no cases:
tests/data/h1_tiny_3point.safetensors (3-point goals, obs 71), the model the C and Python
examples run on, and tests/data/h1_tiny_full_terms.safetensors (full goals with the optional
latency and prev_action terms, obs 271) for the observation-builder tests.

Usage: python3 -m hdc_training.fixtures --out DIR [--set tiny|baselines|paper|h1|all]
"""
from __future__ import annotations

import argparse
import json
import os
from typing import Dict, List

import torch

from . import safetensors_io
from .chunk import ChunkPolicy
from .export import export_safetensors, load_safetensors
from .mlp import MLP, MLPConfig, MLPPolicy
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
    "baselines": [
        dict(name="tiny_mlp", seed=41,
             model=MLPConfig(obs_dim=7, action_dim=3, obs_horizon=3, hidden_dim=20, n_layers=2, dropout=0.1),
             schedule=None, inference={}),
        # N = 10 with T_a = 4: the streaming-only N % T_a rule does not apply.
        dict(name="tiny_ddpm_x0", seed=42,
             model=DiTConfig(obs_dim=5, action_dim=3, obs_horizon=2, action_horizon=4, d_model=16, n_heads=2,
                             n_enc_layers=1, n_dec_layers=2, ffn_dim=20, prediction="x0"),
             schedule=dict(num_levels=10, beta_schedule="linear", beta_start=1e-4, beta_end=0.02, clip_sample=0.0),
             inference=dict(sampler="ddpm", steps=10, execute=2)),
        dict(name="tiny_ddpm_eps", seed=43,
             model=DiTConfig(obs_dim=6, action_dim=4, obs_horizon=3, action_horizon=3, d_model=16, n_heads=4,
                             n_enc_layers=2, n_dec_layers=1, ffn_dim=24, prediction="epsilon"),
             # Linear up to β = 0.2 (ᾱ_12 ≈ 0.27): with squaredcos_cap_v2 ε → x̂0 divides by √ᾱ_N ≈ 0.02,
             # which amplifies float32 rounding past 1e-5 over 12 chained steps; the clip still acts.
             schedule=dict(num_levels=12, beta_schedule="linear", beta_start=1e-4, beta_end=0.2, clip_sample=1.5),
             inference=dict(sampler="ddpm", steps=12, execute=3)),
        dict(name="tiny_ddim", seed=44,
             model=DiTConfig(obs_dim=5, action_dim=3, obs_horizon=2, action_horizon=4, d_model=16, n_heads=2,
                             n_enc_layers=1, n_dec_layers=2, ffn_dim=20, prediction="epsilon"),
             schedule=dict(num_levels=20, beta_schedule="linear", beta_start=1e-4, beta_end=0.02, clip_sample=0.0),
             inference=dict(sampler="ddim", steps=5, execute=1, sampling="deterministic")),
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
        # paper_x0's network as INT8 weight-only: the cases come from its dequantized weights,
        # which the runtime's INT8 kernels must reproduce (docs/performance.md).
        dict(name="paper_x0_int8", seed=21, dtype="int8", model=DiTConfig(prediction="x0"),
             schedule=dict(num_levels=16, beta_schedule="squaredcos_cap_v2", beta_start=1e-4, beta_end=0.02,
                           clip_sample=0.0),
             inference=dict(evals_per_tick=1, primer="zero")),
    ],
    "h1": [
        dict(name="h1_tiny_3point", seed=31, cases=False, h1_goal="3point",
             model=DiTConfig(obs_dim=71, action_dim=19, obs_horizon=2, action_horizon=4, d_model=16, n_heads=2,
                             n_enc_layers=1, n_dec_layers=1, ffn_dim=32, prediction="x0"),
             schedule=dict(num_levels=8, beta_schedule="squaredcos_cap_v2", beta_start=1e-4, beta_end=0.02,
                           clip_sample=0.0),
             inference=dict(evals_per_tick=1, primer="zero")),
        # Full goal with both optional observation terms (latency, prev_action): 251 + 1 + 19.
        dict(name="h1_tiny_full_terms", seed=32, cases=False, h1_goal="full", h1_terms=("latency", "prev_action"),
             model=DiTConfig(obs_dim=271, action_dim=19, obs_horizon=2, action_horizon=4, d_model=16, n_heads=2,
                             n_enc_layers=1, n_dec_layers=1, ffn_dim=32, prediction="x0"),
             schedule=dict(num_levels=8, beta_schedule="squaredcos_cap_v2", beta_start=1e-4, beta_end=0.02,
                           clip_sample=0.0),
             inference=dict(evals_per_tick=1, primer="zero")),
    ],
}

# The controller seed of the baselines' stochastic streams (stream_actions_stochastic).
STOCHASTIC_SEED = 7

H1_SPEC = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "robots", "h1", "h1.json")


def h1_metadata(goal: str) -> dict:
    """hdc.config's optional sections for an H1 model, taken from the robot spec."""
    with open(H1_SPEC) as f:
        spec = json.load(f)
    return {"observation": {"goal": goal, "joints": [j["name"] for j in spec["joints"]],
                            "bodies": spec["body_sets"][goal], "imu_body": spec["imu_body"]},
            "robot": spec["robot"], "control_hz": round(1.0 / spec["control_dt"])}


def h1_home() -> torch.Tensor:
    """The 19 home joint angles of the robot spec."""
    with open(H1_SPEC) as f:
        return torch.tensor([j["home"] for j in json.load(f)["joints"]])


def random_mlp(config: MLPConfig, seed: int) -> MLP:
    """An MLP with random weights (biases 0.1 N(0, 1)) and random statistics."""
    torch.manual_seed(seed)
    m = MLP(config)
    with torch.no_grad():
        for name, p in m.named_parameters():
            if name.endswith("bias"):
                p.copy_(0.1 * torch.randn(p.shape))
        c = config
        m.norm.set(torch.randn(c.obs_dim), 0.5 + 1.5 * torch.rand(c.obs_dim),
                   torch.randn(c.action_dim), 0.5 + 1.5 * torch.rand(c.action_dim))
    return m.eval()


def random_model(config: DiTConfig, seed: int) -> DiT:
    """A DiT with every parameter random (LayerNorm gains and biases too) and random statistics,
    so that parity exercises every weight."""
    if isinstance(config, MLPConfig):
        return random_mlp(config, seed)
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
    cfg = spec["model"]
    if isinstance(cfg, MLPConfig):
        return write_mlp_fixture(spec, out_dir, batch, ticks)
    m = random_model(cfg, spec["seed"])
    path = os.path.join(out_dir, spec["name"] + ".safetensors")
    extra = None
    if "h1_goal" in spec:  # actions near the home pose, so that its targets look like a robot's
        m.norm.act_mean.copy_(h1_home())
        m.norm.act_std.fill_(0.05)
        extra = h1_metadata(spec["h1_goal"])
        extra["observation"].update({t: True for t in spec.get("h1_terms", ())})
    int8 = spec.get("dtype") == "int8"
    hdc_config = export_safetensors(m, path, spec["schedule"], spec["inference"], extra,
                                    dtype=torch.int8 if int8 else torch.float32)
    if int8:
        m, _ = load_safetensors(path)  # the dequantized weights
    if not spec.get("cases", True):
        return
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
    sampler = spec["inference"].get("sampler", "streaming")
    if sampler == "streaming":
        pol = StreamingPolicy.from_config(m, hdc_config, stochastic=False)
    else:
        pol = ChunkPolicy.from_config(m, hdc_config, stochastic=False)
    pol.reset(stream_obs[0])
    actions = torch.stack([pol.step(stream_obs[i + 1]) for i in range(ticks)])

    cases = {"obs": obs, "noisy": noisy, "levels": levels.float(), "out": out,
             "stream_obs": stream_obs, "stream_actions": actions}
    if sampler != "streaming":  # stochastic too: ChunkPolicy draws from hdc::Rng's stream
        pol = ChunkPolicy.from_config(m, hdc_config, stochastic=True, hdc_seed=STOCHASTIC_SEED)
        pol.reset(stream_obs[0])
        cases["stream_actions_stochastic"] = torch.stack([pol.step(stream_obs[i + 1]) for i in range(ticks)])
    safetensors_io.save(cases, os.path.join(out_dir, spec["name"] + ".cases.safetensors"),
                        {"ticks": str(ticks), "source": "hdc_training.fixtures"})


def stream_of(m, ticks: int, g: torch.Generator) -> torch.Tensor:
    """A slowly varying raw observation stream around the statistics, [ticks + 1, obs_dim]."""
    t = torch.arange(ticks + 1, dtype=torch.float32)[:, None]
    phase = torch.rand(m.config.obs_dim, generator=g) * 6.28
    return m.norm.obs_mean + m.norm.obs_std * torch.sin(0.2 * t + phase)


@torch.no_grad()
def write_mlp_fixture(spec: dict, out_dir: str, batch: int = 6, ticks: int = 50) -> None:
    cfg: MLPConfig = spec["model"]
    m = random_mlp(cfg, spec["seed"])
    path = os.path.join(out_dir, spec["name"] + ".safetensors")
    export_safetensors(m, path, None, {})
    g = torch.Generator().manual_seed(spec["seed"] + 1000)
    obs = torch.randn(batch, cfg.obs_horizon, cfg.obs_dim, generator=g)
    out = m(obs)
    stream_obs = stream_of(m, ticks, g)
    pol = MLPPolicy(m)
    pol.reset(stream_obs[0])
    actions = torch.stack([pol.step(stream_obs[i + 1]) for i in range(ticks)])
    cases = {"obs": obs, "out": out, "stream_obs": stream_obs, "stream_actions": actions}
    safetensors_io.save(cases, os.path.join(out_dir, spec["name"] + ".cases.safetensors"),
                        {"ticks": str(ticks), "source": "hdc_training.fixtures"})


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("--set", choices=["tiny", "baselines", "paper", "h1", "all"], default="all")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    torch.set_num_threads(1)
    specs = SETS["tiny"] + SETS["baselines"] + SETS["paper"] if args.set == "all" else SETS[args.set]
    for spec in specs:
        write_fixture(spec, args.out)
        print(f"wrote {spec['name']} to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
