"""Training recipe files (training/configs/*.json).

    {"model": {docs/design.md "model" keys; obs_dim/action_dim may be left out: they come from the data},
     "schedule": {docs/design.md "schedule" keys}, "inference": {docs/design.md "inference" keys},
     "train": {TrainConfig fields}, "posttrain": {TrainConfig fields overridden for stage 2},
     "observation": {"latency": bool, "prev_action": bool}   (optional; default false)}

"observation.latency" / "observation.prev_action" append the control latency (1 value) / the
previous tick's commanded joint targets (action_dim values) to every observation frame
(dataset.py, docs/design.md "Extensions to the contract"); they become the model file's
hdc.config "observation" keys of the same names and obs_dim grows accordingly.

"model.kind" (optional): "dit" (the default) or "mlp" (the single-step baseline of issue 29,
mlp.py: keys kind, obs_horizon, hidden_dim, n_layers, dropout); an MLP recipe has no "schedule"
and its "inference" block is absent or {}. A DiT's "inference" block may name a "sampler":
"streaming" (the default, HDC) or "ddpm" / "ddim" (full-sequence sampling of the chunk; keys
sampler, steps, execute, sampling). "train.level_mode": "streaming" (the default: the linear /
independent per-action mix of levels.py) or "sequence" (one level per sample for the whole chunk,
DDPM training); the streaming-only checks (num_levels % action_horizon, linear_fraction) apply
to level_mode "streaming" only.

Unknown keys are errors, so a typo cannot silently fall back to a default.
"""
from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Tuple, Union

from .dataset import EXTRA_TERMS
from .export import KINDS as MODEL_KINDS, config_from_dict, validate_inference
from .levels import LEVEL_MODES, check_levels_config
from .mlp import MLPConfig
from .model import DiTConfig
from .schedule import NoiseSchedule, ScheduleConfig


class ConfigError(ValueError):
    """Bad recipe file; the message names the file and the key."""


@dataclass
class TrainConfig:
    batch_size: int = 256           # per process (DDP: global batch = batch_size * world size)
    steps: int = 20000              # optimizer steps of this stage
    lr: float = 1.5e-4
    betas: Tuple[float, float] = (0.95, 0.999)
    weight_decay: float = 1e-5
    warmup_steps: int = 500         # linear warm-up, then cosine decay to min_lr_ratio * lr
    min_lr_ratio: float = 0.0
    grad_clip: float = 1.0          # max global grad norm (0 = off)
    ema_decay: float = 0.999
    linear_fraction: float = 0.8    # docs/design.md level sampler mix (level_mode "streaming")
    level_mode: str = "streaming"   # "streaming" (per-action levels, HDC) | "sequence" (one per sample: DDPM)
    std_floor: float = 0.01         # normalization: std = max(std, std_floor)
    recompute_norm: bool = True     # False: keep the --init checkpoint's statistics
    val_fraction: float = 0.05      # held-out share of episodes
    val_every: int = 1000
    val_batches: int = 20
    ckpt_every: int = 1000
    log_every: int = 50
    num_workers: int = 0
    seed: int = 0
    obs_noise_fraction: float = 0.0  # share of training windows given observation noise (obs_noise.py)
    obs_noise_level: float = 1.0     # its level (1 = the paper's scales, as hdc-eval's dr_noise)
    # the terms it noises (obs_noise.SCALES' names; hdc-eval --obs-noise-terms); empty = all
    obs_noise_terms: List[str] = field(default_factory=list)
    prev_action_noise: float = 0.0   # std (rad) of Gaussian noise on the prev_action term's inputs

    def validate(self, where: str) -> None:
        pos = ("batch_size", "steps", "val_every", "val_batches", "ckpt_every", "log_every")
        for k in pos:
            if getattr(self, k) <= 0:
                raise ConfigError(f"{where}: \"{k}\" must be > 0, got {getattr(self, k)}")
        if self.warmup_steps < 0 or self.num_workers < 0:
            raise ConfigError(f"{where}: \"warmup_steps\" and \"num_workers\" must be >= 0")
        if not (self.lr > 0 and 0 <= self.weight_decay and 0 <= self.min_lr_ratio <= 1):
            raise ConfigError(f"{where}: need lr > 0, weight_decay >= 0, 0 <= min_lr_ratio <= 1")
        if len(self.betas) != 2 or not all(0 <= b < 1 for b in self.betas):
            raise ConfigError(f"{where}: \"betas\" must be two numbers in [0, 1)")
        if not 0 <= self.ema_decay < 1:
            raise ConfigError(f"{where}: \"ema_decay\" must be in [0, 1)")
        if self.level_mode not in LEVEL_MODES:
            raise ConfigError(f"{where}: \"level_mode\" must be one of {', '.join(LEVEL_MODES)}; got {self.level_mode!r}")
        if self.level_mode == "streaming" and not 0 <= self.linear_fraction <= 1:
            raise ConfigError(f"{where}: \"linear_fraction\" must be in [0, 1]")
        if not self.std_floor > 0:
            raise ConfigError(f"{where}: \"std_floor\" must be > 0")
        if not 0 <= self.val_fraction < 1:
            raise ConfigError(f"{where}: \"val_fraction\" must be in [0, 1)")
        if not 0 <= self.obs_noise_fraction <= 1:
            raise ConfigError(f"{where}: \"obs_noise_fraction\" must be in [0, 1]")
        if not self.obs_noise_level >= 0:
            raise ConfigError(f"{where}: \"obs_noise_level\" must be >= 0")
        from .obs_noise import SCALES  # the one list of term names
        if not isinstance(self.obs_noise_terms, list) or any(t not in SCALES for t in self.obs_noise_terms):
            raise ConfigError(f"{where}: \"obs_noise_terms\" must be a list of {', '.join(SCALES)}; got {self.obs_noise_terms!r}")
        if not self.prev_action_noise >= 0:
            raise ConfigError(f"{where}: \"prev_action_noise\" must be >= 0")


@dataclass
class Recipe:
    model: Dict[str, Any]
    schedule: Dict[str, Any]
    inference: Dict[str, Any]
    train: TrainConfig
    posttrain: Dict[str, Any] = field(default_factory=dict)
    path: str = "<dict>"
    observation: Dict[str, Any] = field(default_factory=dict)

    @property
    def terms(self) -> Tuple[str, ...]:
        """The extra observation terms that are on, in layout order."""
        return terms_of(self.observation)

    def for_stage(self, stage: str) -> TrainConfig:
        """The train block with the "posttrain" overrides applied for stage "posttrain"."""
        if stage != "posttrain" or not self.posttrain:
            return self.train
        t = dataclasses.replace(self.train, **_coerce(self.posttrain, f"{self.path}: posttrain"))
        t.validate(f"{self.path}: posttrain")
        return t

    def to_dict(self) -> Dict[str, Any]:
        d = {"model": dict(self.model), "schedule": dict(self.schedule), "inference": dict(self.inference),
             "train": dataclasses.asdict(self.train), "posttrain": dict(self.posttrain),
             "observation": dict(self.observation)}
        if model_kind(self.model) == "mlp":
            del d["schedule"]  # an MLP recipe has none (an empty one would be refused)
        return d


def terms_of(observation: Dict[str, Any]) -> Tuple[str, ...]:
    """The extra observation terms an "observation" block (recipe or hdc.config) turns on, in layout order."""
    return tuple(t for t in EXTRA_TERMS if observation.get(t, False) is True)


def _coerce(d: Dict[str, Any], where: str) -> Dict[str, Any]:
    names = {f.name: f for f in dataclasses.fields(TrainConfig)}
    out = {}
    for k, v in d.items():
        if k not in names:
            raise ConfigError(f"{where}: unknown key \"{k}\" (known: {', '.join(names)})")
        default = getattr(TrainConfig(), k)
        if isinstance(default, tuple):
            v = tuple(v) if isinstance(v, (list, tuple)) else v
        elif isinstance(default, bool):
            if not isinstance(v, bool):
                raise ConfigError(f"{where}: \"{k}\" must be true/false, got {v!r}")
        elif isinstance(default, int):
            if not isinstance(v, int) or isinstance(v, bool):
                raise ConfigError(f"{where}: \"{k}\" must be an integer, got {v!r}")
        elif isinstance(default, float):
            if not isinstance(v, (int, float)) or isinstance(v, bool):
                raise ConfigError(f"{where}: \"{k}\" must be a number, got {v!r}")
            v = float(v)
        out[k] = v
    return out


def model_kind(model: Dict[str, Any]) -> str:
    """A "model" block's network: "dit" (no "kind" key, or "kind": "dit") or "mlp"."""
    return model.get("kind", "dit") if isinstance(model, dict) else "dit"


def model_config(model: Dict[str, Any]) -> Union[DiTConfig, MLPConfig]:
    """DiTConfig or MLPConfig of a complete "model" block (obs_dim/action_dim filled in)."""
    return config_from_dict(model)


def _check_model_blocks(d: Dict[str, Any], path: str) -> None:
    """The model/schedule/inference blocks, by the exporter's rules, so a recipe that loads here
    also exports. obs_dim/action_dim may come from the data instead."""
    model = d.get("model")
    if not isinstance(model, dict):
        raise ConfigError(f"{path}: missing block \"model\"" if model is None else f"{path}: \"model\" must be an object")
    kind = model_kind(model)
    if kind not in MODEL_KINDS:
        raise ConfigError(f"{path}: model.kind must be one of {', '.join(MODEL_KINDS)}; got {kind!r}")
    if kind == "mlp":
        if "schedule" in d:
            raise ConfigError(f"{path}: \"schedule\": an MLP recipe (model.kind \"mlp\") has no noise schedule; remove the block")
        if d.get("inference", {}) != {}:
            raise ConfigError(f"{path}: \"inference\": an MLP recipe takes no inference settings (absent or {{}}), "
                              f"got {d['inference']!r}")
        try:
            MLPConfig.from_dict({"obs_dim": 1, "action_dim": 1, **model})
        except (ValueError, TypeError) as e:
            raise ConfigError(f"{path}: {e}") from None
        return
    for k in ("schedule", "inference"):
        if k not in d:
            raise ConfigError(f"{path}: missing block \"{k}\"")
        if not isinstance(d[k], dict):
            raise ConfigError(f"{path}: \"{k}\" must be an object")
    try:
        mc = model_config({"obs_dim": 1, "action_dim": 1, **model})
        sc = ScheduleConfig.from_dict(d["schedule"])
        NoiseSchedule(sc)
        validate_inference(d["inference"], sc, mc)  # any sampler: streaming, ddpm, ddim
    except (ValueError, TypeError) as e:
        raise ConfigError(f"{path}: {e}") from None


def check_levels(recipe: "Recipe") -> None:
    """level_mode "streaming" staggers the chunk's levels by N/T_a: N must be a multiple of T_a
    (checked for the train block and the posttrain overrides)."""
    if model_kind(recipe.model) != "dit":
        return
    for stage, where in (("pretrain", "train"), ("posttrain", "posttrain")):
        t = recipe.for_stage(stage)
        if t.level_mode == "streaming":
            try:
                check_levels_config(recipe.schedule["num_levels"], recipe.model["action_horizon"])
            except ValueError as e:
                raise ConfigError(f"{recipe.path}: {where}: level_mode \"streaming\": {e} "
                                  "(level_mode \"sequence\" has no such condition)") from None


def recipe_from_dict(d: Dict[str, Any], path: str = "<dict>") -> Recipe:
    if not isinstance(d, dict):
        raise ConfigError(f"{path}: top level must be an object")
    for k in d:
        if k not in ("model", "schedule", "inference", "train", "posttrain", "observation", "comment"):
            raise ConfigError(f"{path}: unknown top-level key \"{k}\"")
    _check_model_blocks(d, path)
    train = TrainConfig(**_coerce(d.get("train", {}), f"{path}: train"))
    train.validate(f"{path}: train")
    post = d.get("posttrain", {})
    if not isinstance(post, dict):
        raise ConfigError(f"{path}: posttrain must be an object")
    obs = d.get("observation", {})
    if not isinstance(obs, dict):
        raise ConfigError(f"{path}: \"observation\" must be an object")
    for k, v in obs.items():
        if k not in EXTRA_TERMS:
            raise ConfigError(f"{path}: observation: unknown key \"{k}\" (known: {', '.join(EXTRA_TERMS)})")
        if not isinstance(v, bool):
            raise ConfigError(f"{path}: observation: \"{k}\" must be true/false, got {v!r}")
    r = Recipe(dict(d["model"]), dict(d.get("schedule", {})), dict(d.get("inference", {})), train, dict(post),
               path, dict(obs))
    r.for_stage("posttrain")  # validate the overrides now, not hours later
    check_levels(r)
    return r


def load_recipe(path: str | Path) -> Recipe:
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{p}: file missing")
    try:
        d = json.loads(p.read_text())
    except json.JSONDecodeError as e:
        raise ConfigError(f"{p}: invalid JSON at line {e.lineno}: {e.msg}") from None
    return recipe_from_dict(d, str(p))
