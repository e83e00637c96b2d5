"""Export a model (a DiT, model.kind "dit", or an MLP, model.kind "mlp") to .safetensors with
hdc.config (docs/design.md, "Baselines") and load it back; convert a model file to another dtype
(export_run --from-file)."""
from __future__ import annotations

import json
from typing import Dict, Optional, Tuple, Union

import torch

from . import safetensors_io
from .mlp import MLP, MLPConfig
from .model import DiT, DiTConfig
from .schedule import NoiseSchedule, ScheduleConfig

KINDS = ("dit", "mlp")
SAMPLERS = ("streaming", "ddpm", "ddim")  # inference.sampler; absent = "streaming" (HDC)
INFERENCE_KEYS = ("evals_per_tick", "primer")  # the streaming sampler's required keys
OPTIONAL_INFERENCE_KEYS = ("sampling", "sampler")  # sampling absent = "stochastic"
SEQUENCE_INFERENCE_KEYS = ("sampler", "steps", "execute")  # ddpm / ddim: required
PRIMERS = ("zero", "noise")
SAMPLINGS = ("stochastic", "deterministic")

Model = Union[DiT, MLP]


def _positive_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= 1


def validate_inference(inference_cfg: Optional[dict], schedule_cfg: Optional[ScheduleConfig],
                       model_cfg: Union[DiTConfig, MLPConfig]) -> dict:
    """Checks an "inference" section against the model and schedule (docs/design.md): an MLP's
    is absent / {} (returned as {}); a DiT's is the streaming sampler's (evals_per_tick, primer,
    sampling; N % T_a == 0) or ddpm / ddim's (sampler, steps, execute, sampling)."""
    if isinstance(model_cfg, MLPConfig):
        if inference_cfg:
            raise ValueError(f"hdc.config inference: an MLP model (model.kind 'mlp') takes no inference keys, "
                             f"got {sorted(inference_cfg)}")
        return {}
    if not isinstance(inference_cfg, dict):
        raise ValueError("hdc.config inference: must be an object")
    sampler = inference_cfg.get("sampler", "streaming")
    if sampler not in SAMPLERS:
        raise ValueError(f"inference.sampler must be one of {SAMPLERS}, got {sampler!r}")
    if inference_cfg.get("sampling", "stochastic") not in SAMPLINGS:
        raise ValueError(f"inference.sampling must be one of {SAMPLINGS}, got {inference_cfg['sampling']!r}")
    n, ta = schedule_cfg.num_levels, model_cfg.action_horizon
    if sampler != "streaming":
        unknown = sorted(set(inference_cfg) - set(SEQUENCE_INFERENCE_KEYS) - {"sampling"})
        missing = sorted(set(SEQUENCE_INFERENCE_KEYS) - set(inference_cfg))
        if unknown:
            raise ValueError(f"hdc.config inference: unknown key(s) {unknown} for sampler {sampler!r}")
        if missing:
            raise ValueError(f"hdc.config inference: missing key(s) {missing} for sampler {sampler!r}")
        steps, execute = inference_cfg["steps"], inference_cfg["execute"]
        # ddpm and ddim both stride the N training levels by J = N / steps.
        if not (_positive_int(steps) and steps <= n and n % steps == 0):
            raise ValueError(f"inference.steps ({steps!r}) must be in 1..{n} and divide schedule.num_levels "
                             f"({n}) for sampler {sampler!r}")
        if not (_positive_int(execute) and execute <= ta):
            raise ValueError(f"inference.execute ({execute!r}) must be in 1..model.action_horizon ({ta})")
        return dict(inference_cfg)
    unknown = sorted(set(inference_cfg) - set(INFERENCE_KEYS) - set(OPTIONAL_INFERENCE_KEYS))
    missing = sorted(set(INFERENCE_KEYS) - set(inference_cfg))
    if unknown:
        raise ValueError(f"hdc.config inference: unknown key(s) {unknown}")
    if missing:
        raise ValueError(f"hdc.config inference: missing key(s) {missing}")
    e = inference_cfg["evals_per_tick"]
    if n % ta != 0:
        raise ValueError(f"schedule.num_levels ({n}) must be a multiple of model.action_horizon ({ta})")
    if not isinstance(e, int) or e < 1 or (n // ta) % e != 0:
        raise ValueError(f"inference.evals_per_tick ({e!r}) must be >= 1 and divide N/T_a = {n // ta}")
    if inference_cfg["primer"] not in PRIMERS:
        raise ValueError(f"inference.primer must be one of {PRIMERS}, got {inference_cfg['primer']!r}")
    return dict(inference_cfg)


def make_config(model: Model, schedule_cfg: dict | ScheduleConfig | None, inference_cfg: Optional[dict],
                extra: Optional[dict] = None) -> dict:
    """hdc.config for model. An MLP: schedule_cfg None and inference_cfg None / {} (the file has no
    "schedule" and an empty "inference"); a DiT: both required."""
    if isinstance(model, MLP):
        if schedule_cfg is not None:
            raise ValueError("hdc.config schedule: an MLP model (model.kind 'mlp') has no schedule")
        cfg = {"model": model.config.to_dict(), "inference": validate_inference(inference_cfg, None, model.config)}
    else:
        if schedule_cfg is None:
            raise ValueError("hdc.config schedule: a DiT model needs a schedule")
        sc = schedule_cfg if isinstance(schedule_cfg, ScheduleConfig) else ScheduleConfig.from_dict(schedule_cfg)
        NoiseSchedule(sc)  # validates
        cfg = {"model": model.config.to_dict(), "schedule": sc.to_dict(),
               "inference": validate_inference(inference_cfg, sc, model.config)}
    for k, v in (extra or {}).items():
        if k in cfg:
            raise ValueError(f"extra hdc.config key {k!r} would override a required section")
        cfg[k] = v
    return cfg


def is_linear_weight(name: str, t: torch.Tensor) -> bool:
    """A linear layer's weight matrix: what INT8 weight-only quantizes (the C++ is_linear_weight).
    The *_pos_emb tables are 2-D too but are added, not multiplied: they stay float like every vector."""
    return t.dim() == 2 and not name.endswith("_pos_emb")


def quantize_int8(state: Dict[str, torch.Tensor]) -> Dict[str, torch.Tensor]:
    """INT8 weight-only (docs/design.md): every linear weight matrix W [rows, cols] becomes I8
    q = round(W / scale) in [-127, 127] with NAME.scale = max_i |W[r, i]| / 127 (float32, [rows];
    1 for an all-zero row, the runtime wants scales > 0); every other tensor float32."""
    out: Dict[str, torch.Tensor] = {}
    for k, v in state.items():
        v = v.detach().to(torch.float32)
        if not is_linear_weight(k, v):
            out[k] = v
            continue
        amax = v.abs().amax(dim=1)
        scale = torch.where(amax > 0, amax / 127.0, torch.ones_like(amax))
        out[k] = torch.round(v / scale[:, None]).clamp(-127, 127).to(torch.int8)
        out[k + ".scale"] = scale
    return out


def dequantize_int8(tensors: Dict[str, torch.Tensor], source: str = "") -> Dict[str, torch.Tensor]:
    """The float32 tensors of a file: each I8 matrix times its NAME.scale (which is dropped)."""
    out: Dict[str, torch.Tensor] = {}
    where = f"{source}: " if source else ""
    for k, v in tensors.items():
        if v.dtype != torch.int8:
            if not (k.endswith(".scale") and tensors.get(k[:-len(".scale")], torch.empty(0)).dtype == torch.int8):
                out[k] = v.to(torch.float32)
            continue
        s = tensors.get(k + ".scale")
        if s is None:
            raise ValueError(f"{where}tensor {k} is I8 but {k}.scale is missing")
        if v.dim() != 2 or s.shape != (v.shape[0],) or s.dtype != torch.float32:
            raise ValueError(f"{where}tensor {k}.scale must be F32 [{v.shape[0] if v.dim() else '?'}], "
                             f"got {str(s.dtype).removeprefix('torch.')} {list(s.shape)}")
        if not (torch.isfinite(s).all() and (s > 0).all()):
            raise ValueError(f"{where}tensor {k}.scale must be finite and > 0")
        out[k] = v.to(torch.float32) * s[:, None]
    return out


def export_safetensors(model: Model, path: str, schedule_cfg: dict | ScheduleConfig | None,
                       inference_cfg: Optional[dict],
                       extra_metadata: Optional[dict] = None, dtype: torch.dtype = torch.float32) -> dict:
    """Writes model.state_dict() (float32 unless dtype says F16/BF16) with __metadata__["hdc.config"].
    dtype torch.int8: INT8 weight-only (quantize_int8), the linear weight matrices I8 with
    their NAME.scale, everything else float32.

    extra_metadata: its "observation", "robot" and "control_hz" entries go into hdc.config
    (the optional sections of docs/design.md); any other key becomes its own __metadata__ string.
    An MLP (model.kind "mlp"): schedule_cfg None, inference_cfg None or {}.
    Returns the hdc.config dict written."""
    extra_metadata = dict(extra_metadata or {})
    config_extra = {k: extra_metadata.pop(k) for k in ("observation", "robot", "control_hz") if k in extra_metadata}
    cfg = make_config(model, schedule_cfg, inference_cfg, config_extra)
    meta = {"hdc.config": json.dumps(cfg)}
    for k, v in extra_metadata.items():
        meta[str(k)] = v if isinstance(v, str) else json.dumps(v)
    state = {k: v.detach().to(torch.float32 if dtype == torch.int8 else dtype) for k, v in model.state_dict().items()}
    for k, v in state.items():
        if not torch.isfinite(v).all():
            raise ValueError(f"tensor {k} has non-finite values; refusing to export")
    if dtype == torch.int8:
        state = quantize_int8(state)
    safetensors_io.save(state, path, meta)
    return cfg


def model_kind(cfg: dict) -> str:
    """hdc.config's model.kind ("dit" when absent), checked."""
    kind = cfg.get("model", {}).get("kind", "dit")
    if kind not in KINDS:
        raise ValueError(f"model.kind must be one of {KINDS}, got {kind!r}")
    return kind


def config_from_dict(model_cfg: dict) -> Union[DiTConfig, MLPConfig]:
    """The model section as a DiTConfig or MLPConfig, by model.kind."""
    kind = model_kind({"model": model_cfg})
    if kind == "mlp":
        return MLPConfig.from_dict(model_cfg)
    return DiTConfig.from_dict({k: v for k, v in model_cfg.items() if k != "kind"})


def load_safetensors(path: str) -> Tuple[Model, Dict]:
    """Loads a file written by export_safetensors: (the DiT or MLP, by model.kind, in eval mode,
    hdc.config dict). An INT8 file loads as its dequantized float32 weights (what the C++
    runtime's result is checked against)."""
    tensors, meta = safetensors_io.load(path)
    if "hdc.config" not in meta:
        raise ValueError(f"{path}: __metadata__ has no hdc.config")
    cfg = json.loads(meta["hdc.config"])
    if "model" not in cfg:
        raise ValueError(f"{path}: hdc.config has no 'model' section")
    try:
        mc = config_from_dict(cfg["model"])
    except ValueError as e:
        raise ValueError(f"{path}: {e}") from None
    if isinstance(mc, MLPConfig):
        if "schedule" in cfg:
            raise ValueError(f"{path}: hdc.config schedule: an MLP model (model.kind 'mlp') has no schedule")
        model = MLP(mc)
        validate_inference(cfg.get("inference"), None, mc)
    else:
        for section in ("schedule", "inference"):
            if section not in cfg:
                raise ValueError(f"{path}: hdc.config has no {section!r} section")
        model = DiT(mc)
        sc = ScheduleConfig.from_dict(cfg["schedule"])
        validate_inference(cfg["inference"], sc, model.config)
    model.load_state_dict(dequantize_int8(tensors, path), strict=True)
    model.eval()
    return model, cfg


DTYPES = {"f32": torch.float32, "f16": torch.float16, "bf16": torch.bfloat16, "int8": torch.int8}


def convert_file(src: str, dst: str, dtype: str) -> float:
    """Writes src's tensors as dtype (DTYPES) with src's metadata to dst, then loads dst and returns
    the largest difference of its outputs from src's on random inputs."""
    if dtype not in DTYPES:
        raise ValueError(f"dtype must be one of {sorted(DTYPES)}, got {dtype!r}")
    tensors, meta = safetensors_io.load(src)
    f32 = dequantize_int8(tensors, src)
    for k, v in f32.items():
        if not torch.isfinite(v).all():
            raise ValueError(f"{src}: tensor {k} has non-finite values; refusing to convert")
    state = quantize_int8(f32) if dtype == "int8" else {k: v.to(DTYPES[dtype]) for k, v in f32.items()}
    safetensors_io.save(state, dst, meta)
    a, cfg = load_safetensors(src)
    b, _ = load_safetensors(dst)
    c = a.config
    g = torch.Generator().manual_seed(0)
    obs = torch.randn(2, c.obs_horizon, c.obs_dim, generator=g)
    if isinstance(a, MLP):
        with torch.no_grad():
            return (a(obs) - b(obs)).abs().max().item()
    noisy = torch.randn(2, c.action_horizon, c.action_dim, generator=g)
    levels = torch.randint(1, cfg["schedule"]["num_levels"] + 1, (2, c.action_horizon), generator=g)
    with torch.no_grad():
        return (a(obs, noisy, levels) - b(obs, noisy, levels)).abs().max().item()

