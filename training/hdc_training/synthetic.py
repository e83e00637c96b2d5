"""Writes datasets in the exact "hdc-dataset-v1" format (docs/training.md) from Python arrays,
and makes small synthetic ones for tests and for trying the recipe without a simulator.

    /usr/bin/python3 -m hdc_training.synthetic --out data/synthetic --episodes 40 --frames 300

Synthetic data: each episode is a set of oscillators z_t = [sin(ω t + φ), cos(ω t + φ)] with
fixed ω and a random phase φ per episode; observations and actions are fixed linear maps of
z_t. Future actions are then a linear function of the current observation, so a working
training loop drives the loss well below that of predicting the mean.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import numpy as np

from . import observation_layout as layout
from .dataset import FORMAT

ACTION_DIM = 19
# The H1's observation sizes (goal sets of 3 and 23 bodies, robots/h1/h1.json): 71 and 251.
OBS_DIMS = {"3point": layout.obs_dim(ACTION_DIM, 3), "full": layout.obs_dim(ACTION_DIM, 23)}
CONTROL_HZ = 50


def write_dataset(root: str | Path, shards: Sequence[Dict[str, np.ndarray]], stage: str = "pretrain",
                  collect: Optional[dict] = None, control_hz: int = CONTROL_HZ) -> Path:
    """Write shards {"obs_3point", "obs_full", "action", "episode_ends"} and manifest.json; a shard
    with "latency_s" (one value per episode) also gets hdc-collect's episodes.json with dr.latency_s,
    one with "executed_action" its executed_action.npy."""
    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    entries = []
    action_dim = None
    obs_dims = {}
    for i, s in enumerate(shards):
        name = f"shard-{i:05d}"
        d = root / name
        d.mkdir(exist_ok=True)
        for key in ("obs_3point", "obs_full", "action"):
            np.save(d / f"{key}.npy", np.ascontiguousarray(s[key], dtype=np.float32))
        np.save(d / "episode_ends.npy", np.asarray(s["episode_ends"], dtype=np.int64))
        if "executed_action" in s:
            np.save(d / "executed_action.npy", np.ascontiguousarray(s["executed_action"], dtype=np.float32))
        if "latency_s" in s:
            eps = [{"episode": k, "dropped": False, "dr": {"latency_s": float(v)}} for k, v in enumerate(s["latency_s"])]
            (d / "episodes.json").write_text(json.dumps({"shard": name, "episodes": eps}) + "\n")
        action_dim = int(s["action"].shape[1])
        obs_dims = {"3point": int(s["obs_3point"].shape[1]), "full": int(s["obs_full"].shape[1])}
        entries.append({"name": name, "frames": int(s["action"].shape[0]),
                        "episodes": int(len(s["episode_ends"]))})
    manifest = {"format": FORMAT, "stage": stage, "control_hz": control_hz, "action_dim": action_dim,
                "obs_dims": obs_dims, "shards": entries, "collect": collect or {}}
    (root / "manifest.json").write_text(json.dumps(manifest, indent=2) + "\n")
    return root


def synthetic_shards(episodes: int, frames: int, shards: int = 2, seed: int = 0, obs_noise: float = 0.0,
                     min_frames: Optional[int] = None) -> List[Dict[str, np.ndarray]]:
    """Episodes of length in [min_frames, frames] split round-robin over `shards` shards."""
    rng = np.random.default_rng(seed)
    maps = np.random.default_rng(1234)  # the same maps for every seed: one "robot"
    n_osc = 6
    omega = 2 * np.pi * maps.uniform(0.2, 1.5, n_osc) / CONTROL_HZ
    p3 = maps.normal(0, 1, (2 * n_osc, OBS_DIMS["3point"]))
    pf = maps.normal(0, 1, (2 * n_osc, OBS_DIMS["full"]))
    q = maps.normal(0, 0.3, (2 * n_osc, ACTION_DIM))
    bias = maps.normal(0, 0.5, ACTION_DIM)
    lo = frames if min_frames is None else min_frames
    out = [{"obs_3point": [], "obs_full": [], "action": [], "episode_ends": []} for _ in range(shards)]
    for e in range(episodes):
        n = int(rng.integers(lo, frames + 1))
        t = np.arange(n)[:, None]
        ph = omega * t + rng.uniform(0, 2 * np.pi, n_osc)
        z = np.concatenate([np.sin(ph), np.cos(ph)], axis=1)
        s = out[e % shards]
        s["obs_3point"].append(z @ p3 + obs_noise * rng.normal(size=(n, OBS_DIMS["3point"])))
        s["obs_full"].append(z @ pf + obs_noise * rng.normal(size=(n, OBS_DIMS["full"])))
        s["action"].append(z @ q + bias)
        s["episode_ends"].append(sum(len(a) for a in s["action"]))
    result = []
    for s in out:
        if not s["action"]:
            continue
        result.append({k: (np.asarray(v, dtype=np.int64) if k == "episode_ends"
                           else np.concatenate(v).astype(np.float32)) for k, v in s.items()})
    return result


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True, help="dataset directory to write")
    ap.add_argument("--episodes", type=int, default=40)
    ap.add_argument("--frames", type=int, default=300, help="max frames per episode")
    ap.add_argument("--min-frames", type=int, default=None, help="min frames per episode (default = --frames)")
    ap.add_argument("--shards", type=int, default=2)
    ap.add_argument("--stage", choices=["pretrain", "posttrain"], default="pretrain")
    ap.add_argument("--obs-noise", type=float, default=None, help="default 0 (pretrain) / 0.05 (posttrain)")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    noise = a.obs_noise if a.obs_noise is not None else (0.05 if a.stage == "posttrain" else 0.0)
    shards = synthetic_shards(a.episodes, a.frames, a.shards, a.seed, noise, a.min_frames)
    write_dataset(a.out, shards, a.stage, collect={"source": "hdc_training.synthetic", "seed": a.seed,
                                                   "obs_noise": noise})
    n = sum(len(s["action"]) for s in shards)
    print(f"wrote {a.out}: {len(shards)} shards, {a.episodes} episodes, {n} frames")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
