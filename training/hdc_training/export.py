"""Export a DiT to .safetensors with hdc.config (docs/design.md) and load it back."""
from __future__ import annotations

import json
from typing import Dict, Optional, Tuple

import torch

from . import safetensors_io
from .model import DiT, DiTConfig
from .schedule import NoiseSchedule, ScheduleConfig

INFERENCE_KEYS = ("evals_per_tick", "primer")
OPTIONAL_INFERENCE_KEYS = ("sampling",)  # absent = "stochastic" (docs/design.md's streaming)
PRIMERS = ("zero", "noise")
SAMPLINGS = ("stochastic", "deterministic")


def validate_inference(inference_cfg: dict, schedule_cfg: ScheduleConfig, model_cfg: DiTConfig) -> dict:
    unknown = sorted(set(inference_cfg) - set(INFERENCE_KEYS) - set(OPTIONAL_INFERENCE_KEYS))
    missing = sorted(set(INFERENCE_KEYS) - set(inference_cfg))
    if unknown:
        raise ValueError(f"hdc.config inference: unknown key(s) {unknown}")
    if missing:
        raise ValueError(f"hdc.config inference: missing key(s) {missing}")
    e = inference_cfg["evals_per_tick"]
    n, ta = schedule_cfg.num_levels, model_cfg.action_horizon
    if n % ta != 0:
        raise ValueError(f"schedule.num_levels ({n}) must be a multiple of model.action_horizon ({ta})")
    if not isinstance(e, int) or e < 1 or (n // ta) % e != 0:
        raise ValueError(f"inference.evals_per_tick ({e!r}) must be >= 1 and divide N/T_a = {n // ta}")
    if inference_cfg["primer"] not in PRIMERS:
        raise ValueError(f"inference.primer must be one of {PRIMERS}, got {inference_cfg['primer']!r}")
    if inference_cfg.get("sampling", "stochastic") not in SAMPLINGS:
        raise ValueError(f"inference.sampling must be one of {SAMPLINGS}, got {inference_cfg['sampling']!r}")
    return dict(inference_cfg)


def make_config(model: DiT, schedule_cfg: dict | ScheduleConfig, inference_cfg: dict,
                extra: Optional[dict] = None) -> dict:
    sc = schedule_cfg if isinstance(schedule_cfg, ScheduleConfig) else ScheduleConfig.from_dict(schedule_cfg)
    NoiseSchedule(sc)  # validates
    cfg = {"model": model.config.to_dict(), "schedule": sc.to_dict(),
           "inference": validate_inference(inference_cfg, sc, model.config)}
    for k, v in (extra or {}).items():
        if k in cfg:
            raise ValueError(f"extra hdc.config key {k!r} would override a required section")
        cfg[k] = v
    return cfg


def export_safetensors(model: DiT, path: str, schedule_cfg: dict | ScheduleConfig, inference_cfg: dict,
                       extra_metadata: Optional[dict] = None, dtype: torch.dtype = torch.float32) -> dict:
    """Writes model.state_dict() (float32 unless dtype says F16/BF16) with __metadata__["hdc.config"].

    extra_metadata: its "observation", "robot" and "control_hz" entries go into hdc.config
    (the optional sections of docs/design.md); any other key becomes its own __metadata__ string.
    Returns the hdc.config dict written."""
    extra_metadata = dict(extra_metadata or {})
    config_extra = {k: extra_metadata.pop(k) for k in ("observation", "robot", "control_hz") if k in extra_metadata}
    cfg = make_config(model, schedule_cfg, inference_cfg, config_extra)
    meta = {"hdc.config": json.dumps(cfg)}
    for k, v in extra_metadata.items():
        meta[str(k)] = v if isinstance(v, str) else json.dumps(v)
    state = {k: v.detach().to(dtype) for k, v in model.state_dict().items()}
    for k, v in state.items():
        if not torch.isfinite(v).all():
            raise ValueError(f"tensor {k} has non-finite values; refusing to export")
    safetensors_io.save(state, path, meta)
    return cfg


def load_safetensors(path: str) -> Tuple[DiT, Dict]:
    """Loads a file written by export_safetensors: (DiT in eval mode, hdc.config dict)."""
    tensors, meta = safetensors_io.load(path)
    if "hdc.config" not in meta:
        raise ValueError(f"{path}: __metadata__ has no hdc.config")
    cfg = json.loads(meta["hdc.config"])
    for section in ("model", "schedule", "inference"):
        if section not in cfg:
            raise ValueError(f"{path}: hdc.config has no {section!r} section")
    model = DiT(DiTConfig.from_dict(cfg["model"]))
    sc = ScheduleConfig.from_dict(cfg["schedule"])
    validate_inference(cfg["inference"], sc, model.config)
    model.load_state_dict({k: v.to(torch.float32) for k, v in tensors.items()}, strict=True)
    model.eval()
    return model, cfg
