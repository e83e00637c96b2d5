import json
import struct

import pytest
import torch

from hdc_training import safetensors_io
from hdc_training.export import export_safetensors, load_safetensors
from hdc_training.model import DiT, DiTConfig

CFG = DiTConfig(obs_dim=6, action_dim=3, obs_horizon=2, action_horizon=4, d_model=8, n_heads=2,
                n_enc_layers=1, n_dec_layers=2, ffn_dim=12, prediction="epsilon")
SCHED = {"num_levels": 8, "beta_schedule": "linear", "beta_start": 1e-4, "beta_end": 0.02, "clip_sample": 0.0}
INF = {"evals_per_tick": 2, "primer": "zero"}


def test_roundtrip_is_exact(tmp_path):
    torch.manual_seed(3)
    m = DiT(CFG)
    m.norm.set(torch.randn(6), torch.rand(6) + 0.5, torch.randn(3), torch.rand(3) + 0.5)
    p = str(tmp_path / "m.safetensors")
    cfg = export_safetensors(m, p, SCHED, INF, {"robot": "unitree_h1", "control_hz": 50, "note": "hi"})
    m2, cfg2 = load_safetensors(p)
    assert cfg2 == cfg and cfg2["robot"] == "unitree_h1" and cfg2["model"]["prediction"] == "epsilon"
    for k, v in m.state_dict().items():
        assert torch.equal(v, m2.state_dict()[k]), k
    _, meta = safetensors_io.load(p)
    assert meta["note"] == "hi"


def test_file_layout(tmp_path):
    m = DiT(CFG)
    p = str(tmp_path / "m.safetensors")
    export_safetensors(m, p, SCHED, INF)
    raw = open(p, "rb").read()
    (n,) = struct.unpack("<Q", raw[:8])
    assert n % 8 == 0 and raw[8:9] == b"{"
    header = json.loads(raw[8:8 + n])
    entries = sorted((v["data_offsets"] for k, v in header.items() if k != "__metadata__"))
    assert entries[0][0] == 0 and entries[-1][1] == len(raw) - 8 - n
    assert all(a[1] == b[0] for a, b in zip(entries, entries[1:]))
    assert all(v["dtype"] == "F32" for k, v in header.items() if k != "__metadata__")


@pytest.mark.parametrize("dtype,tol", [(torch.float16, 1e-3), (torch.bfloat16, 1e-2)])
def test_half_precision_export(tmp_path, dtype, tol):
    m = DiT(CFG)
    p = str(tmp_path / "h.safetensors")
    export_safetensors(m, p, SCHED, INF, dtype=dtype)
    m2, _ = load_safetensors(p)
    for k, v in m.state_dict().items():
        assert torch.allclose(v, m2.state_dict()[k], rtol=tol, atol=tol), k


def test_export_rejects_bad_config(tmp_path):
    m = DiT(CFG)
    p = str(tmp_path / "x.safetensors")
    with pytest.raises(ValueError, match="evals_per_tick"):
        export_safetensors(m, p, SCHED, {"evals_per_tick": 3, "primer": "zero"})
    with pytest.raises(ValueError, match="unknown key"):
        export_safetensors(m, p, SCHED, {"evals_per_tick": 1, "primer": "zero", "x": 1})
    with pytest.raises(ValueError, match="multiple"):
        export_safetensors(m, p, {**SCHED, "num_levels": 6}, INF)
    with torch.no_grad():
        m.head.bias[0] = float("nan")
    with pytest.raises(ValueError, match="head.bias"):
        export_safetensors(m, p, SCHED, INF)


def test_sampling_is_optional_and_checked(tmp_path):
    m = DiT(CFG)
    p = str(tmp_path / "s.safetensors")
    assert "sampling" not in export_safetensors(m, p, SCHED, INF)["inference"]  # absent = stochastic
    cfg = export_safetensors(m, p, SCHED, {**INF, "sampling": "deterministic"})
    assert load_safetensors(p)[1]["inference"] == cfg["inference"] == {**INF, "sampling": "deterministic"}
    with pytest.raises(ValueError, match="inference.sampling must be one of"):
        export_safetensors(m, p, SCHED, {**INF, "sampling": "greedy"})
