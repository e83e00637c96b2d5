"""Train the HDC denoiser on a collected dataset (docs/training.md).

    /usr/bin/python3 -m hdc_training.train --config training/configs/cpu.json \\
        --data data/pretrain --out runs/h1-3point-pre --goal 3point
    /usr/bin/python3 -m hdc_training.train --config training/configs/cpu.json \\
        --data data/posttrain --out runs/h1-3point --goal 3point --init runs/h1-3point-pre/last.pt
    torchrun --nproc_per_node 4 -m hdc_training.train ...   (DistributedDataParallel)

The stage ("pretrain" | "posttrain") is the dataset manifest's; for "posttrain" the recipe's
"posttrain" block overrides the "train" block. Writes under --out: config.json (the resolved
run settings), metrics.jsonl, last.pt (resume point), best.pt (lowest EMA validation loss) and, at
the end, training.png (the loss curves, hdc_training.plot_training; needs matplotlib).
"""
from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import math
import os
import random
import sys
import time
from dataclasses import asdict
from itertools import islice
from pathlib import Path
from typing import Dict, Iterator, List, Optional, Sequence, Tuple, Union

import numpy as np
import torch
import torch.distributed as dist
import torch.nn.functional as F
from torch import nn
from tqdm import tqdm

from . import plot_training
from .config import (ConfigError, Recipe, TrainConfig, load_recipe, model_config, model_kind, recipe_from_dict,
                     terms_of)
from .dataset import (DatasetError, HdcDataset, NormStats, WindowDataset, compute_norm_stats, split_episodes,
                      term_dims)
from .ema import EMA
from .levels import sample_levels, sequence_levels
from .mlp import MLP, MLPConfig
from .model import DiT, DiTConfig, num_params
from . import obs_noise
from .schedule import NoiseSchedule, ScheduleConfig

CKPT_FORMAT = "hdc-train-ckpt-v1"


class TrainError(RuntimeError):
    """A run that cannot start or continue; the message says why."""


# ----------------------------------------------------------------------------- pieces

class NoiseTables:
    """√ᾱ_k and √(1−ᾱ_k) for k = 0..N as device tensors, taken from NoiseSchedule (no second
    implementation of the formulas), so noising a batch is one gather instead of a Python loop."""

    def __init__(self, schedule: NoiseSchedule, device: torch.device):
        ks = torch.arange(schedule.num_levels + 1)
        self.sqrt_ab = schedule.sqrt_alpha_bar(ks).float().to(device)
        self.sqrt_1mab = schedule.sqrt_one_minus_alpha_bar(ks).float().to(device)

    def add_noise(self, x0: torch.Tensor, eps: torch.Tensor, levels: torch.Tensor) -> torch.Tensor:
        """x_k = √ᾱ_k x0 + √(1−ᾱ_k) ε, levels [B, T_a] broadcast over the action dimension."""
        return self.sqrt_ab[levels].unsqueeze(-1) * x0 + self.sqrt_1mab[levels].unsqueeze(-1) * eps


def diffusion_loss(model: nn.Module, norm: nn.Module, tables: NoiseTables, obs: torch.Tensor,
                   act: torch.Tensor, levels: torch.Tensor, eps: torch.Tensor, prediction: str) -> torch.Tensor:
    """MSE of the network output to x_0 (prediction "x0") or to ε ("epsilon"), normalized space."""
    obs_n = norm.normalize_obs(obs)
    x0 = norm.normalize_act(act)
    xk = tables.add_noise(x0, eps, levels)
    pred = model(obs_n, xk, levels)
    return F.mse_loss(pred, x0 if prediction == "x0" else eps)


def mlp_loss(model: nn.Module, norm: nn.Module, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
    """MSE of the MLP's output to the next action (the window's first, a_t of the history ending
    at o_t: what the DiT's chunk starts with), normalized space."""
    return F.mse_loss(model(norm.normalize_obs(obs)), norm.normalize_act(act[:, 0]))


def lr_lambda_factory(warmup: int, total: int, min_ratio: float):
    """Linear warm-up over `warmup` steps, then cosine decay from 1 to `min_ratio` at `total`."""
    def f(step: int) -> float:
        if warmup > 0 and step < warmup:
            return (step + 1) / warmup
        progress = min(1.0, (step - warmup) / max(1, total - warmup))
        return min_ratio + (1.0 - min_ratio) * 0.5 * (1.0 + math.cos(math.pi * progress))
    return f


class LevelNoiseSampler:
    """Levels and ε for each training batch from one dedicated generator (saved in checkpoints).
    level_mode "streaming": levels.sample_levels (per-action, HDC); "sequence": one level per
    sample for the whole chunk (DDPM). The MLP draws no levels; its observation noise uses `gen`."""

    def __init__(self, seed: int, num_levels: int, action_horizon: int, action_dim: int, linear_fraction: float,
                 level_mode: str = "streaming"):
        self.gen = torch.Generator().manual_seed(seed)
        self.n, self.ta, self.ad, self.lf = num_levels, action_horizon, action_dim, linear_fraction
        self.mode = level_mode

    def __call__(self, batch: int, device: torch.device) -> Tuple[torch.Tensor, torch.Tensor]:
        if self.mode == "sequence":
            levels = sequence_levels(batch, self.ta, self.n, self.gen)
        else:
            levels = sample_levels(batch, self.ta, self.n, self.lf, self.gen)
        eps = torch.randn((batch, self.ta, self.ad), generator=self.gen)
        return levels.to(device), eps.to(device)


class DropoutRng:
    """The RNG stream of the MLP's dropout masks, kept apart from torch's global one (which data
    loading and anything else in the process draw from): each training forward runs inside
    active(), with torch's CPU (and this device's CUDA) generator swapped to this stream's state.
    The state is checkpointed, so a resumed run draws the same masks as an uninterrupted one."""

    def __init__(self, seed: int, device: torch.device):
        self.devices = [device] if device.type == "cuda" else []
        # fresh generators' states: seeding torch's own would touch every CUDA device's
        self.state = [torch.Generator(device=d).manual_seed(seed).get_state() for d in ["cpu", *self.devices]]

    def _get(self) -> list:
        return [torch.get_rng_state()] + [torch.cuda.get_rng_state(d) for d in self.devices]

    def _set(self, state: list) -> None:
        torch.set_rng_state(state[0])
        for d, s in zip(self.devices, state[1:]):
            torch.cuda.set_rng_state(s, d)

    @contextlib.contextmanager
    def active(self):
        with torch.random.fork_rng(devices=self.devices):
            self._set(self.state)
            yield
            self.state = self._get()


# ----------------------------------------------------------------------------- distributed

class DistInfo:
    def __init__(self, device_arg: Optional[str]):
        self.world = int(os.environ.get("WORLD_SIZE", "1"))
        self.rank = int(os.environ.get("RANK", "0"))
        self.local_rank = int(os.environ.get("LOCAL_RANK", "0"))
        auto = device_arg in (None, "auto")
        use_cuda = torch.cuda.is_available() if auto else device_arg.startswith("cuda")
        if use_cuda and not torch.cuda.is_available():
            raise TrainError(f"--device {device_arg}: CUDA is not available")
        if use_cuda:
            index = 0 if auto else (torch.device(device_arg).index or 0)
            self.device = torch.device("cuda", self.local_rank if self.world > 1 else index)
            torch.cuda.set_device(self.device)
        else:
            self.device = torch.device("cpu")
        if self.world > 1:
            dist.init_process_group("nccl" if use_cuda else "gloo")

    @property
    def is_main(self) -> bool:
        return self.rank == 0

    def barrier(self) -> None:
        if self.world > 1:
            dist.barrier()

    def gather(self, obj):
        if self.world == 1:
            return [obj]
        out = [None] * self.world
        dist.all_gather_object(out, obj)
        return out

    def close(self) -> None:
        if self.world > 1 and dist.is_initialized():
            dist.destroy_process_group()


# ----------------------------------------------------------------------------- checkpoints

def _rng_state() -> dict:
    s = {"torch": torch.get_rng_state(), "numpy": np.random.get_state(), "python": random.getstate()}
    if torch.cuda.is_available():
        s["cuda"] = torch.cuda.get_rng_state_all()
    return s


def _set_rng_state(s: dict) -> None:
    torch.set_rng_state(s["torch"])
    np.random.set_state(s["numpy"])
    random.setstate(s["python"])
    if "cuda" in s and torch.cuda.is_available() and len(s["cuda"]) == torch.cuda.device_count():
        torch.cuda.set_rng_state_all(s["cuda"])


def save_atomic(obj, path: Path) -> None:
    tmp = path.with_name(path.name + ".tmp")
    torch.save(obj, tmp)
    os.replace(tmp, path)  # a crash mid-write never leaves a truncated checkpoint behind


def load_checkpoint(path: str | Path) -> dict:
    p = Path(path)
    if not p.is_file():
        raise TrainError(f"{p}: checkpoint file missing")
    try:
        ck = torch.load(p, map_location="cpu")
    except Exception as e:  # torch raises several types for corrupt pickles/zips
        raise TrainError(f"{p}: not a readable checkpoint ({e})") from None
    if not isinstance(ck, dict) or ck.get("format") != CKPT_FORMAT:
        raise TrainError(f"{p}: not an hdc training checkpoint (format != {CKPT_FORMAT!r})")
    return ck


def make_model(cfg: Union[DiTConfig, MLPConfig]) -> nn.Module:
    return MLP(cfg) if isinstance(cfg, MLPConfig) else DiT(cfg)


def model_from_checkpoint(ck: dict, use_ema: bool = True) -> Union[DiT, MLP]:
    """The checkpoint's network (DiT or MLP, by its model_config's kind) in eval mode."""
    model = make_model(model_config(ck["model_config"]))
    model.load_state_dict(ck["ema"]["model"] if use_ema else ck["model"])
    return model.eval()


# ----------------------------------------------------------------------------- the run

class Trainer:
    def __init__(self, recipe: Recipe, data_dir: Union[str, Sequence[str]], out_dir: str, goal: str, dist_info: DistInfo,
                 steps: Optional[int] = None, init: Optional[str] = None, resume: bool = False,
                 progress: bool = True, mixed_stages: bool = False):
        self.di = dist_info
        self.device = dist_info.device
        self.out = Path(out_dir)
        self.goal = goal
        self.progress = progress and dist_info.is_main
        resume_ck = None
        if resume:
            resume_ck = load_checkpoint(self.out / "last.pt")
            if resume_ck["goal"] != goal:
                raise TrainError(f"{self.out / 'last.pt'}: run trains goal {resume_ck['goal']!r}, --goal is {goal!r}")
            stored = recipe_from_dict(resume_ck["recipe"], str(self.out / "last.pt"))
            for block in ("model", "schedule", "inference", "observation"):
                if getattr(stored, block) != getattr(recipe, block):
                    raise TrainError(f"--resume: the recipe's \"{block}\" block differs from the run's "
                                     f"({self.out / 'last.pt'}); resume with the run's recipe")
            recipe = stored
        elif (self.out / "last.pt").exists():
            raise TrainError(f"{self.out}: already holds a run (last.pt); pass --resume or pick another --out")

        self.data = HdcDataset(data_dir, goal, terms=recipe.terms, mixed_stages=mixed_stages)
        self.stage = self.data.stage
        self.recipe = recipe
        tc: TrainConfig = recipe.for_stage(self.stage)
        if resume_ck is not None:  # the run's own settings, not the recipe file's
            tc = TrainConfig(**{**resume_ck["train"], "betas": tuple(resume_ck["train"]["betas"])})
        if steps is not None:
            if steps <= 0:
                raise TrainError(f"--steps must be > 0, got {steps}")
            tc.steps = steps
        self.tc = tc

        model_d = dict(recipe.model)
        for k, v in (("obs_dim", self.data.obs_dim), ("action_dim", self.data.action_dim)):
            if model_d.get(k, v) != v:
                raise TrainError(f"{recipe.path}: model.{k} = {model_d[k]} but {self.data.source} has {k} {v} for goal {goal}")
            model_d[k] = v
        self.kind = model_kind(model_d)
        self.model_cfg = model_config(model_d)
        self.is_mlp = self.kind == "mlp"
        if self.is_mlp:  # no diffusion: one action per window, no levels
            self.schedule = self.tables = None
            num_levels, horizon = 0, 1
        else:
            self.schedule = NoiseSchedule(ScheduleConfig.from_dict(recipe.schedule))
            self.tables = NoiseTables(self.schedule, self.device)
            num_levels, horizon = self.schedule.num_levels, self.model_cfg.action_horizon

        # Held-out validation episodes; normalization statistics from the training split only.
        # The MLP's windows are the DiT's with T_a = 1: the same T_o frames o_{t-T_o+1} .. o_t, and
        # a_t, the action the DiT's chunk starts with (and every frame of an episode is a target).
        train_eps, val_eps = split_episodes(self.data.num_episodes, tc.val_fraction, tc.seed)
        c = self.model_cfg
        self.train_set = WindowDataset(self.data, train_eps, c.obs_horizon, horizon)
        self.val_set = WindowDataset(self.data, val_eps, c.obs_horizon, horizon)
        if len(self.train_set) < tc.batch_size * dist_info.world:
            raise TrainError(f"{self.data.source}: {len(self.train_set)} training windows, fewer than one global batch "
                             f"({tc.batch_size} x {dist_info.world}); collect more data or lower batch_size")

        torch.manual_seed(tc.seed)  # same initial weights on every rank
        self.model = make_model(self.model_cfg).to(self.device)
        self.init_info = None
        if init is not None and resume_ck is None:
            self._init_from(init)
        if resume_ck is None and (init is None or tc.recompute_norm):
            stats = compute_norm_stats(self.data, train_eps, tc.std_floor)
            self.model.norm.set(**stats.to_torch())
        # else: --init with recompute_norm false keeps the initial model's statistics (post-train
        # then sees its noisy observations in the same normalized coordinates as pre-training)
        self.ema = EMA(self.model, tc.ema_decay)
        self.opt = torch.optim.AdamW(self.model.parameters(), lr=tc.lr, betas=tuple(tc.betas),
                                     weight_decay=tc.weight_decay)
        self.sched = torch.optim.lr_scheduler.LambdaLR(
            self.opt, lr_lambda_factory(tc.warmup_steps, tc.steps, tc.min_lr_ratio))
        self.noise = LevelNoiseSampler(tc.seed * 1000 + dist_info.rank, num_levels, horizon, c.action_dim,
                                       tc.linear_fraction, tc.level_mode)
        self.dropout = DropoutRng(tc.seed * 1000 + 500 + dist_info.rank, self.device) if self.is_mlp else None
        # Drawn from the level sampler's generator (checkpointed), so resume stays exact.
        self.obs_noise = obs_noise.make(c.obs_dim, c.action_dim, tc.obs_noise_fraction, tc.obs_noise_level,
                                        optional=recipe.terms, terms=tc.obs_noise_terms)
        # The prev_action term is the last action_dim values when on (dataset.EXTRA_TERMS order).
        if tc.prev_action_noise > 0 and "prev_action" not in recipe.terms:
            raise TrainError(f"{recipe.path}: prev_action_noise needs the \"prev_action\" observation term")
        self.sampler = torch.utils.data.DistributedSampler(
            self.train_set, num_replicas=dist_info.world, rank=dist_info.rank, shuffle=True,
            seed=tc.seed, drop_last=True)
        self.batches_per_epoch = len(self.sampler) // tc.batch_size
        self.step = 0
        self.best_val = float("inf")
        if resume_ck is not None:
            self._restore(resume_ck)
        self.ddp = self.model
        if dist_info.world > 1:
            self.ddp = nn.parallel.DistributedDataParallel(
                self.model, device_ids=[self.device.index] if self.device.type == "cuda" else None,
                broadcast_buffers=False)  # the norm buffers are identical on every rank

    # -- setup helpers
    def _init_from(self, path: str) -> None:
        if str(path).endswith(".safetensors"):
            from .export import load_safetensors
            src, cfg = load_safetensors(path)
            src_terms = terms_of(cfg.get("observation", {}))
        else:
            ck = load_checkpoint(path)
            src, src_terms = model_from_checkpoint(ck, use_ema=True), terms_of(ck["recipe"].get("observation", {}))
        if type(src.config) is not type(self.model_cfg):
            raise TrainError(f"--init {path}: a {type(src).__name__} model, this run trains a {type(self.model).__name__}")
        if self.is_mlp:  # no widening for the MLP: the same network or an error
            if src.config != self.model_cfg:
                raise TrainError(f"--init {path}: its model config {src.config.to_dict()} differs from this run's "
                                 f"{self.model_cfg.to_dict()}")
            self.model.load_state_dict(src.state_dict())
            self.init_info = str(path)
            return
        # A model whose observation lacks some trailing extra terms of this run's (the same
        # network otherwise) is widened: its obs_emb gets zero columns for them, so step 0
        # computes exactly its function, and training learns to use the new inputs.
        terms = self.recipe.terms
        extra = self.model_cfg.obs_dim - src.config.obs_dim
        widen = (extra > 0 and terms[:len(src_terms)] == src_terms
                 and extra == term_dims(terms[len(src_terms):], self.model_cfg.action_dim)
                 and src.config == dataclasses.replace(self.model_cfg, obs_dim=src.config.obs_dim))
        if src.config != self.model_cfg and not widen:
            raise TrainError(f"--init {path}: its model config {src.config.to_dict()} (observation terms "
                             f"{list(src_terms)}) differs from this run's {self.model_cfg.to_dict()} (terms {list(terms)})")
        state = src.state_dict()
        if widen:
            state = {k: v.clone() for k, v in state.items()}
            w = state["obs_emb.weight"]
            state["obs_emb.weight"] = torch.cat([w, torch.zeros(w.shape[0], extra, dtype=w.dtype)], dim=1)
            for k, fill in (("norm.obs_mean", 0.0), ("norm.obs_std", 1.0)):
                state[k] = torch.cat([state[k], torch.full((extra,), fill, dtype=state[k].dtype)])
        self.model.load_state_dict(state)
        self.init_info = str(path)

    def _restore(self, ck: dict) -> None:
        self.model.load_state_dict(ck["model"])
        self.ema.load_state_dict(ck["ema"])
        self.opt.load_state_dict(ck["optimizer"])
        self.sched.load_state_dict(ck["scheduler"])
        self.sched.lr_lambdas[0] = lr_lambda_factory(self.tc.warmup_steps, self.tc.steps, self.tc.min_lr_ratio)
        self.step = int(ck["step"])
        self.best_val = float(ck["best_val"])
        self.init_info = ck.get("init")
        _set_rng_state(ck["rng"])
        gens = ck["noise_rng"]
        drop = ck.get("dropout_rng")
        if len(gens) == self.di.world:
            self.noise.gen.set_state(gens[self.di.rank])
            if self.dropout is not None and drop:
                self.dropout.state = drop[self.di.rank]
        else:  # a different world size cannot continue the exact noise streams
            print(f"hdc-train: resuming with {self.di.world} processes, checkpoint had {len(gens)}: "
                  "noise streams reseeded", file=sys.stderr)
            self.noise.gen.manual_seed(self.tc.seed * 1000 + self.di.rank + 7919 * self.step)
            if self.dropout is not None:
                self.dropout = DropoutRng(self.tc.seed * 1000 + 500 + self.di.rank + 7919 * self.step, self.device)
        if ck["world_size"] != self.di.world:
            print("hdc-train: world size changed: data order after resume differs from an uninterrupted run",
                  file=sys.stderr)

    def checkpoint(self) -> dict:
        noise_states = self.di.gather(self.noise.gen.get_state())
        extra = {"dropout_rng": self.di.gather(self.dropout.state)} if self.dropout is not None else {}
        return {**extra, "format": CKPT_FORMAT, "step": self.step, "goal": self.goal, "stage": self.stage,
                "data": self.data.source, "recipe": self.recipe.to_dict(), "train": asdict(self.tc),
                "model_config": self.model_cfg.to_dict(), "model": self.model.state_dict(),
                "ema": self.ema.state_dict(), "optimizer": self.opt.state_dict(),
                "scheduler": self.sched.state_dict(), "rng": _rng_state(), "noise_rng": noise_states,
                "world_size": self.di.world, "best_val": self.best_val, "init": self.init_info,
                "control_hz": self.data.control_hz, "num_params": num_params(self.model)}

    def _save(self, name: str, ck: Optional[dict] = None) -> None:
        ck = ck if ck is not None else self.checkpoint()  # every rank joins the gather
        if self.di.is_main:
            save_atomic(ck, self.out / name)

    # -- data
    def _batches(self) -> Iterator[Tuple[torch.Tensor, torch.Tensor]]:
        """Endless batches; the order is a function of (seed, epoch), so a resumed run skips
        exactly the batches already seen in the current epoch and continues identically."""
        bs = self.tc.batch_size
        epoch, skip = divmod(self.step, self.batches_per_epoch)
        while True:
            self.sampler.set_epoch(epoch)
            bsampler = torch.utils.data.BatchSampler(self.sampler, bs, drop_last=True)
            loader = torch.utils.data.DataLoader(
                self.train_set, sampler=list(islice(iter(bsampler), skip, None)), batch_size=None,
                num_workers=self.tc.num_workers, pin_memory=self.device.type == "cuda",
                persistent_workers=False)
            yield from loader
            epoch, skip = epoch + 1, 0

    def loss(self, model: nn.Module, norm: nn.Module, obs: torch.Tensor, act: torch.Tensor,
             levels: Optional[torch.Tensor], eps: Optional[torch.Tensor]) -> torch.Tensor:
        """The run's training loss: the MLP's next-action MSE, or the DiT's diffusion loss."""
        if self.is_mlp:
            return mlp_loss(model, norm, obs, act)
        return diffusion_loss(model, norm, self.tables, obs, act, levels, eps, self.model_cfg.prediction)

    @torch.no_grad()
    def validate(self) -> Dict[str, float]:
        """EMA and raw-weight validation loss on the held-out episodes with a fixed noise draw
        (the same every time, so the numbers are comparable across a run), plus, for level_mode
        "streaming", the EMA loss at the inference levels [N/T_a, 2N/T_a, ..., N] (the buffer at
        the start of a tick). level_mode "sequence" draws one uniform level per sample (as it
        trains) and has no staircase; the MLP has no levels (both losses in eval mode, no dropout)."""
        if len(self.val_set) == 0:
            return {}
        c, tc = self.model_cfg, self.tc
        perm = torch.randperm(len(self.val_set), generator=torch.Generator().manual_seed(12345))
        n = min(len(perm), tc.val_batches * tc.batch_size)
        stair = None
        if self.is_mlp:
            sampler = None
            sums = {"val_loss": 0.0, "val_loss_raw": 0.0}
        else:
            sampler = LevelNoiseSampler(777, self.schedule.num_levels, c.action_horizon, c.action_dim,
                                        tc.linear_fraction, tc.level_mode)
            sums = {"val_loss": 0.0, "val_loss_raw": 0.0}
            if tc.level_mode == "streaming":
                stair = (torch.arange(1, c.action_horizon + 1)
                         * (self.schedule.num_levels // c.action_horizon)).to(self.device)
                sums["val_loss_stair"] = 0.0
        count = 0
        self.model.eval()
        for i in range(0, n, tc.batch_size):
            obs, act = self.val_set[perm[i:i + tc.batch_size].numpy()]
            obs, act = obs.to(self.device), act.to(self.device)
            b = obs.shape[0]
            levels, eps = sampler(b, self.device) if sampler is not None else (None, None)
            runs = [("val_loss", self.ema.model, levels), ("val_loss_raw", self.model, levels)]
            if stair is not None:
                runs.append(("val_loss_stair", self.ema.model, stair.expand(b, -1)))
            for key, m, lv in runs:
                sums[key] += b * self.loss(m, m.norm, obs, act, lv, eps).item()
            count += b
        self.model.train()
        return {k: v / count for k, v in sums.items()}

    def _log(self, rec: dict) -> None:
        if self.di.is_main:
            with open(self.out / "metrics.jsonl", "a") as f:
                f.write(json.dumps(rec) + "\n")

    def run(self, until: Optional[int] = None) -> dict:
        """Train to the stage's step count, or stop early after step `until` (saving last.pt),
        e.g. for a job with a wall-time limit; --resume continues exactly."""
        tc, c = self.tc, self.model_cfg
        stop = tc.steps if until is None else min(until, tc.steps)
        if self.di.is_main:
            self.out.mkdir(parents=True, exist_ok=True)
            info = {"recipe": self.recipe.to_dict(), "train": asdict(tc), "model": c.to_dict(), "goal": self.goal,
                    "stage": self.stage, "data": self.data.source, "frames": self.data.frames,
                    "episodes": self.data.num_episodes, "train_windows": len(self.train_set),
                    "val_windows": len(self.val_set), "num_params": num_params(self.model),
                    "world_size": self.di.world, "device": str(self.device), "init": self.init_info}
            (self.out / "config.json").write_text(json.dumps(info, indent=2) + "\n")
        self.model.train()
        bar = tqdm(total=tc.steps, initial=self.step, disable=not self.progress, dynamic_ncols=True,
                   desc=f"{self.stage} {self.goal}", unit="step")
        batches = self._batches()
        t0, steps0, loss_acc, n_acc = time.perf_counter(), self.step, 0.0, 0
        step_time = 0.0  # time in training steps only (data, forward, backward, update, EMA)
        cpu0 = time.process_time()  # CPU seconds of this process: a load-independent cost measure
        last = {}
        while self.step < stop:
            ts = time.perf_counter()
            obs, act = next(batches)
            if self.obs_noise is not None:
                obs = self.obs_noise(obs, self.noise.gen)
            if tc.prev_action_noise > 0:  # a history that cannot simply be continued (copycat)
                pa = obs[..., -c.action_dim:]
                obs = torch.cat([obs[..., :-c.action_dim],
                                 pa + tc.prev_action_noise * torch.randn(pa.shape, generator=self.noise.gen)], dim=-1)
            obs = obs.to(self.device, non_blocking=True)
            act = act.to(self.device, non_blocking=True)
            levels, eps = (None, None) if self.is_mlp else self.noise(obs.shape[0], self.device)
            with self.dropout.active() if self.dropout is not None else contextlib.nullcontext():
                loss = self.loss(self.ddp, self.model.norm, obs, act, levels, eps)
            self.opt.zero_grad(set_to_none=True)
            loss.backward()
            grad_norm = (nn.utils.clip_grad_norm_(self.model.parameters(), tc.grad_clip)
                         if tc.grad_clip > 0 else torch.tensor(0.0))
            if not torch.isfinite(loss):
                raise TrainError(f"non-finite training loss at step {self.step}; lower lr or check the data")
            self.opt.step()
            self.sched.step()
            self.ema.update(self.model)
            self.step += 1
            loss_acc += loss.item()
            n_acc += 1
            step_time += time.perf_counter() - ts
            bar.update(1)
            is_val = self.step % tc.val_every == 0 or self.step == tc.steps
            if is_val or self.step % tc.log_every == 0:
                dt = time.perf_counter() - t0
                sps = (self.step - steps0) / max(step_time, 1e-9)
                last = {"step": self.step, "loss": loss_acc / n_acc, "lr": self.sched.get_last_lr()[0],
                        "grad_norm": float(grad_norm), "steps_per_s": sps,
                        "samples_per_s": sps * tc.batch_size * self.di.world, "wall_s": dt,
                        "cpu_s_per_step": (time.process_time() - cpu0) / (self.step - steps0)}
                loss_acc, n_acc = 0.0, 0
                if is_val and self.di.is_main:
                    last.update(self.validate())
                self._log(last)
                bar.set_postfix({k: f"{last[k]:.4g}" for k in ("loss", "val_loss", "lr") if k in last})
            is_ckpt = self.step % tc.ckpt_every == 0 or self.step in (tc.steps, stop)
            ck = None
            if is_val:  # rank 0 decides "best"; every rank joins the checkpoint's gather
                v = last.get("val_loss", float("inf")) if self.di.is_main else float("inf")
                if self.di.gather(v < self.best_val)[0]:
                    self.best_val = v if self.di.is_main else self.best_val
                    ck = self.checkpoint()
                    self._save("best.pt", ck)
            if is_ckpt:
                self._save("last.pt", ck)
        bar.close()
        if self.di.is_main:
            plot_training.write_run_plot(self.out, f"{self.out.name}: {self.stage} {self.goal}, step {self.step}")
        self.di.barrier()
        return last


# ----------------------------------------------------------------------------- CLI

def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="hdc_training.train", description="Train the HDC denoiser (docs/training.md).")
    ap.add_argument("--config", help="recipe JSON (training/configs/*.json); with --resume the run's own is used")
    ap.add_argument("--data", required=True, nargs="+",
                    help="dataset directory (manifest.json, shard-*/); several are read as one dataset")
    ap.add_argument("--out", required=True, help="run directory (checkpoints, metrics.jsonl)")
    ap.add_argument("--goal", choices=["3point", "full"], default="3point")
    ap.add_argument("--steps", type=int, help="override the stage's step count")
    ap.add_argument("--init", help="initial weights: a training checkpoint (.pt, EMA weights) or .safetensors")
    ap.add_argument("--resume", action="store_true", help="continue --out/last.pt exactly")
    ap.add_argument("--mix-stages", action="store_true",
                    help="read pretrain and posttrain datasets together; the run's stage is the first --data folder's")
    ap.add_argument("--until", type=int, help="stop after this step, saving last.pt (continue with --resume)")
    ap.add_argument("--device", default="auto", help="auto | cpu | cuda | cuda:N (torchrun: LOCAL_RANK)")
    ap.add_argument("--threads", type=int, help="torch intra-op CPU threads (default: torch's choice)")
    ap.add_argument("--no-progress", action="store_true")
    a = ap.parse_args(argv)
    if a.threads is not None:
        if a.threads < 1:
            print("hdc-train: error: --threads must be >= 1", file=sys.stderr)
            return 2
        torch.set_num_threads(a.threads)
    di = None
    try:
        if a.resume and a.init:
            raise TrainError("--resume and --init exclude each other (a resumed run keeps its weights)")
        if a.config is None and not a.resume:
            raise TrainError("--config is required (except with --resume)")
        if a.config is not None:
            recipe = load_recipe(a.config)
        else:
            recipe = recipe_from_dict(load_checkpoint(Path(a.out) / "last.pt")["recipe"], "last.pt")
        di = DistInfo(a.device)
        tr = Trainer(recipe, a.data, a.out, a.goal, di, steps=a.steps, init=a.init, resume=a.resume,
                     progress=not a.no_progress, mixed_stages=a.mix_stages)
        if di.is_main:
            if tr.stage == "posttrain" and a.init is None and not a.resume:
                print("hdc-train: warning: post-training without --init (the recipe is pre-train, then post-train)",
                      file=sys.stderr)
            print(f"hdc-train: {tr.stage} goal={a.goal} params={num_params(tr.model)} "
                  f"windows train={len(tr.train_set)} val={len(tr.val_set)} device={di.device} world={di.world}",
                  file=sys.stderr)
        last = tr.run(until=a.until)
        if di.is_main:
            print(json.dumps(last))
        return 0
    except (TrainError, ConfigError, DatasetError) as e:
        print(f"hdc-train: error: {e}", file=sys.stderr)
        return 2
    finally:
        if di is not None:
            di.close()


if __name__ == "__main__":
    raise SystemExit(main())
