"""Open-loop check of a trained model: replay recorded episodes through the streaming controller
(Algorithm 1, hdc_training.streaming) and compare its actions with the oracle's labels.

    /usr/bin/python3 -m hdc_training.evaluate --run runs/h1-3point-post --data data/posttrain

The policy is reset with an episode's first observation and then fed the recorded observation of
every tick, exactly as the runtime would be; its emitted action for tick t is compared with the
oracle's clean action a_t. This is no substitute for closed-loop tracking (hdc-eval), since the
recorded states do not react to the model's actions, but it measures what training optimises in
deployable form (joint-target error in rad) and catches normalization or windowing mistakes.
Baseline: the dataset's mean action (what an untrained model predicts).
`--obs-noise-level L` noises each tick's observation once, as `hdc-eval --env dr_noise` does
(hdc_training.obs_noise, the law of hdc::ObservationNoise), before it enters the history.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Optional, Sequence

import numpy as np
import torch
from tqdm import tqdm

from . import obs_noise as obs_noise_mod
from .config import terms_of
from .dataset import DatasetError, HdcDataset, split_episodes
from .model import DiT
from .streaming import StreamingPolicy
from .train import TrainError, load_checkpoint, model_from_checkpoint


def evaluate_open_loop(model: DiT, config: dict, data: HdcDataset, episode_ids: Sequence[int],
                       max_frames: int = 5000, stochastic: bool = True, seed: int = 0,
                       progress: bool = False, obs_noise: Optional[obs_noise_mod.ObservationNoise] = None) -> dict:
    """Action RMSE (rad) of the streaming controller over the given episodes (at most max_frames ticks).
    obs_noise: noise every tick's observation once (its fraction is not used), from its own seeded
    stream."""
    gen = torch.Generator().manual_seed(seed)
    noise_gen = torch.Generator().manual_seed(seed + 1)
    policy = StreamingPolicy.from_config(model, config, stochastic=stochastic, generator=gen)
    act_mean = model.norm.act_mean.numpy().astype(np.float64)
    eps = data.episodes()[np.asarray(episode_ids, dtype=np.int64)]
    sq = np.zeros(data.action_dim)
    sq_base = np.zeros(data.action_dim)
    n = 0
    bar = tqdm(total=min(max_frames, int((eps[:, 2] - eps[:, 1]).sum()) if len(eps) else 0),
               disable=not progress, desc="open-loop", unit="tick")
    for si, a, b in eps:
        if n >= max_frames:
            break
        shard = data.shards[si]
        b = min(int(b), int(a) + max_frames - n)
        obs = shard.obs_rows(np.arange(a, b))  # a writable copy of the memory-mapped rows
        labels = np.asarray(shard.action[a:b], dtype=np.float64)
        if obs_noise is not None:
            obs = obs_noise.noise_all(torch.as_tensor(obs), noise_gen).numpy()
        policy.reset(obs[0])
        pred = np.stack([policy.step(o).numpy() for o in obs]).astype(np.float64)
        sq += np.square(pred - labels).sum(0)
        sq_base += np.square(act_mean - labels).sum(0)
        n += b - int(a)
        bar.update(b - int(a))
    bar.close()
    if n == 0:
        raise TrainError("no frames to evaluate")
    rmse = np.sqrt(sq / n)
    return {"frames": n, "episodes": int(len(eps)), "action_rmse_rad": float(np.sqrt(sq.sum() / (n * data.action_dim))),
            "mean_action_rmse_rad": float(np.sqrt(sq_base.sum() / (n * data.action_dim))),
            "per_joint_rmse_rad": [float(x) for x in rmse], "stochastic": stochastic,
            "obs_noise_scale_max": float(obs_noise.scale.max()) if obs_noise is not None else 0.0}


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="hdc_training.evaluate", description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", required=True, help="run directory (or use --ckpt PATH)")
    ap.add_argument("--ckpt", default="best", help="best | last | a checkpoint path")
    ap.add_argument("--data", required=True, nargs="+", help="dataset directory (several are read as one dataset)")
    ap.add_argument("--episodes", choices=["val", "all"], default="val",
                    help="val: the run's held-out episodes (same data as training); all: every episode")
    ap.add_argument("--max-frames", type=int, default=5000)
    ap.add_argument("--deterministic", action="store_true", help="σ = 0 and zero primer (no sampling noise)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--obs-noise-level", type=float, default=0.0,
                    help="observation noise at this level per tick (1 = hdc-eval's dr_noise); 0: none")
    ap.add_argument("--obs-noise-terms", default="all",
                    help="all, or a comma list of the terms to noise (dof_pos,dof_vel,ang_vel,gravity,goal), "
                         "as hdc-eval --obs-noise-terms")
    ap.add_argument("--json", help="write the result here")
    a = ap.parse_args(argv)
    try:
        run = Path(a.run)
        path = run / f"{a.ckpt}.pt" if a.ckpt in ("best", "last") else Path(a.ckpt)
        if a.ckpt == "best" and not path.is_file():
            path = run / "last.pt"
        ck = load_checkpoint(path)
        model = model_from_checkpoint(ck)
        data = HdcDataset(a.data, ck["goal"], terms=terms_of(ck["recipe"].get("observation", {})))
        if a.episodes == "val":
            _, ids = split_episodes(data.num_episodes, ck["train"]["val_fraction"], ck["train"]["seed"])
            if len(ids) == 0:
                raise TrainError(f"{path}: the run has no held-out episodes; use --episodes all")
        else:
            ids = np.arange(data.num_episodes)
        terms = [] if a.obs_noise_terms == "all" else a.obs_noise_terms.split(",")
        try:
            noise = obs_noise_mod.make(data.obs_dim, data.action_dim, 1.0, a.obs_noise_level,
                                       optional=data.terms, terms=terms)
        except ValueError as e:
            raise ValueError(f"--obs-noise-terms / --obs-noise-level: {e}") from None
        res = evaluate_open_loop(model, ck["recipe"], data, ids, a.max_frames, not a.deterministic, a.seed,
                                 progress=True, obs_noise=noise)
    except (TrainError, DatasetError, ValueError) as e:
        print(f"hdc-evaluate: error: {e}", file=sys.stderr)
        return 2
    res.update({"checkpoint": str(path), "data": data.source, "episodes_set": a.episodes,
                "obs_noise_level": a.obs_noise_level})
    if a.obs_noise_terms != "all":  # as hdc-eval --json writes it
        res["obs_noise_terms"] = a.obs_noise_terms
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=2) + "\n")
    print(json.dumps({k: v for k, v in res.items() if k != "per_joint_rmse_rad"}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
