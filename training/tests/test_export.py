import json
import struct

import pytest
import torch

from hdc_training import export_run, safetensors_io
from hdc_training.export import (convert_file, dequantize_int8, export_safetensors, is_linear_weight,
                                  load_safetensors, quantize_int8)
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


def test_int8_quantize_dequantize_round_trip():
    torch.manual_seed(5)
    m = DiT(CFG)
    state = {k: v.clone() for k, v in m.state_dict().items()}
    state["head.weight"].zero_()  # an all-zero row keeps a positive scale
    q = quantize_int8(state)
    for k, v in state.items():
        if not is_linear_weight(k, v):
            assert q[k].dtype == torch.float32 and torch.equal(q[k], v) and k + ".scale" not in q, k
            continue
        s = q[k + ".scale"]
        assert q[k].dtype == torch.int8 and q[k].shape == v.shape, k
        assert s.dtype == torch.float32 and s.shape == (v.shape[0],) and (s > 0).all(), k
        assert q[k].abs().max() <= 127
        if k != "head.weight":
            assert (q[k].abs().amax(dim=1) == 127).all(), k  # symmetric: each row's peak maps to ±127
        back = dequantize_int8(q)[k]
        assert ((back - v).abs() <= 0.5 * s[:, None] * (1 + 1e-6)).all(), k
    assert torch.equal(q["head.weight.scale"], torch.ones(3))
    assert set(dequantize_int8(q)) == set(state)  # the scales are folded in, not kept


def test_int8_export_layout_and_load(tmp_path):
    torch.manual_seed(6)
    m = DiT(CFG)
    p = str(tmp_path / "q.safetensors")
    export_safetensors(m, p, SCHED, INF, dtype=torch.int8)
    raw = open(p, "rb").read()
    (n,) = struct.unpack("<Q", raw[:8])
    header = json.loads(raw[8:8 + n])
    state = m.state_dict()
    for k, v in state.items():
        want = "I8" if is_linear_weight(k, v) else "F32"
        assert header[k]["dtype"] == want, k
        if want == "I8":
            assert header[k + ".scale"] == {**header[k + ".scale"], "dtype": "F32", "shape": [v.shape[0]]}
    assert len(header) - 1 == len(state) + sum(is_linear_weight(k, v) for k, v in state.items())
    m2, _ = load_safetensors(p)
    q = dequantize_int8(quantize_int8(state))
    for k, v in m2.state_dict().items():
        assert torch.equal(v, q[k]), k


def test_int8_file_errors_name_the_tensor(tmp_path):
    q = quantize_int8(DiT(CFG).state_dict())
    del q["head.weight.scale"]
    with pytest.raises(ValueError, match="head.weight is I8 but head.weight.scale is missing"):
        dequantize_int8(q)
    q = quantize_int8(DiT(CFG).state_dict())
    q["act_emb.weight.scale"][1] = 0.0
    with pytest.raises(ValueError, match="act_emb.weight.scale must be finite and > 0"):
        dequantize_int8(q)
    q["act_emb.weight.scale"] = torch.ones(2)
    with pytest.raises(ValueError, match=r"act_emb.weight.scale must be F32 \[8\]"):
        dequantize_int8(q)


def test_convert_file_to_int8(tmp_path):
    torch.manual_seed(7)
    m = DiT(CFG)
    src, dst = str(tmp_path / "f.safetensors"), str(tmp_path / "q.safetensors")
    export_safetensors(m, src, SCHED, INF, {"robot": "unitree_h1", "note": "hi"})
    err = convert_file(src, dst, "int8")
    assert 0 < err < 0.05
    t, meta = safetensors_io.load(dst)
    assert meta == safetensors_io.load(src)[1]
    assert t["obs_emb.weight"].dtype == torch.int8 and t["obs_pos_emb"].dtype == torch.float32
    assert convert_file(dst, str(tmp_path / "again.safetensors"), "int8") == 0.0  # idempotent


def test_export_cli_converts_a_file(tmp_path, capsys):
    m = DiT(CFG)
    src, dst = str(tmp_path / "f.safetensors"), str(tmp_path / "q.safetensors")
    export_safetensors(m, src, SCHED, INF)
    assert export_run.main(["--from-file", src, "--dtype", "int8", "--out", dst]) == 0
    assert "int8" in capsys.readouterr().out
    assert safetensors_io.load(dst)[0]["head.weight"].dtype == torch.int8
    with pytest.raises(SystemExit):
        export_run.main(["--from-file", src, "--dtype", "int8", "--out", dst, "--bare"])
    assert export_run.main(["--from-file", str(tmp_path / "none.safetensors"), "--dtype", "int8", "--out", dst]) == 2
    assert "none.safetensors" in capsys.readouterr().err


# ---- Baselines (docs/design.md "Baselines"): MLP files, ddpm / ddim inference blocks ----

from hdc_training.export import config_from_dict, model_kind, validate_inference  # noqa: E402
from hdc_training.mlp import MLP, MLPConfig  # noqa: E402
from hdc_training.schedule import ScheduleConfig  # noqa: E402

MLP_CFG = MLPConfig(obs_dim=6, action_dim=3, obs_horizon=2, hidden_dim=10, n_layers=2, dropout=0.1)


def test_mlp_roundtrip_has_no_schedule(tmp_path):
    torch.manual_seed(8)
    m = MLP(MLP_CFG)
    m.norm.set(torch.randn(6), torch.rand(6) + 0.5, torch.randn(3), torch.rand(3) + 0.5)
    p = str(tmp_path / "mlp.safetensors")
    cfg = export_safetensors(m, p, None, {}, {"robot": "unitree_h1"})
    assert "schedule" not in cfg and cfg["inference"] == {} and cfg["model"]["kind"] == "mlp"
    m2, cfg2 = load_safetensors(p)
    assert isinstance(m2, MLP) and not m2.training and cfg2 == cfg and model_kind(cfg2) == "mlp"
    assert set(m2.state_dict()) == {f"layers.{i}.{w}" for i in range(3) for w in ("weight", "bias")} | {
        "norm.obs_mean", "norm.obs_std", "norm.act_mean", "norm.act_std"}
    for k, v in m.state_dict().items():
        assert torch.equal(v, m2.state_dict()[k]), k
    assert export_safetensors(m, p, None, None)["inference"] == {}


def test_mlp_export_errors(tmp_path):
    m = MLP(MLP_CFG)
    p = str(tmp_path / "mlp.safetensors")
    with pytest.raises(ValueError, match="schedule"):
        export_safetensors(m, p, SCHED, {})
    with pytest.raises(ValueError, match="inference"):
        export_safetensors(m, p, None, {"sampler": "ddpm"})
    # A schedule written into an MLP file by hand is refused on load, naming the field.
    export_safetensors(m, p, None, {})
    tensors, meta = safetensors_io.load(p)
    cfg = json.loads(meta["hdc.config"])
    safetensors_io.save(tensors, p, {"hdc.config": json.dumps({**cfg, "schedule": SCHED})})
    with pytest.raises(ValueError, match="schedule"):
        load_safetensors(p)
    with pytest.raises(ValueError, match="model.kind"):
        config_from_dict({**MLP_CFG.to_dict(), "kind": "foo"})


def test_mlp_int8_and_convert(tmp_path):
    torch.manual_seed(9)
    m = MLP(MLP_CFG)
    src, dst = str(tmp_path / "f.safetensors"), str(tmp_path / "q.safetensors")
    export_safetensors(m, src, None, {})
    assert 0 <= convert_file(src, dst, "int8") < 0.05
    t, _ = safetensors_io.load(dst)
    assert t["layers.0.weight"].dtype == torch.int8 and t["norm.obs_std"].dtype == torch.float32
    assert isinstance(load_safetensors(dst)[0], MLP)


def test_dit_kind_key_is_accepted(tmp_path):
    m = DiT(CFG)
    p = str(tmp_path / "k.safetensors")
    export_safetensors(m, p, SCHED, INF)
    tensors, meta = safetensors_io.load(p)
    cfg = json.loads(meta["hdc.config"])
    cfg["model"]["kind"] = "dit"
    safetensors_io.save(tensors, p, {"hdc.config": json.dumps(cfg)})
    assert isinstance(load_safetensors(p)[0], DiT)


DDPM_SCHED = {**SCHED, "num_levels": 10}  # N % T_a != 0 is fine outside streaming


@pytest.mark.parametrize("inf", [
    {"sampler": "ddpm", "steps": 10, "execute": 4},
    {"sampler": "ddpm", "steps": 10, "execute": 1, "sampling": "deterministic"},
    {"sampler": "ddim", "steps": 5, "execute": 2},
    {"sampler": "ddim", "steps": 1, "execute": 4, "sampling": "stochastic"},
    {"sampler": "ddim", "steps": 10, "execute": 3},
])
def test_sequence_samplers_export(tmp_path, inf):
    m = DiT(CFG)
    p = str(tmp_path / "d.safetensors")
    cfg = export_safetensors(m, p, DDPM_SCHED, inf)
    assert cfg["inference"] == inf and load_safetensors(p)[1]["inference"] == inf


@pytest.mark.parametrize("inf,match", [
    ({"sampler": "ddpm", "steps": 3, "execute": 4}, "inference.steps"),
    ({"sampler": "ddim", "steps": 3, "execute": 4}, "inference.steps"),
    ({"sampler": "ddim", "steps": 0, "execute": 4}, "inference.steps"),
    ({"sampler": "ddim", "steps": 20, "execute": 4}, "inference.steps"),
    ({"sampler": "ddpm", "steps": 10, "execute": 0}, "inference.execute"),
    ({"sampler": "ddpm", "steps": 10, "execute": 5}, "inference.execute"),
    ({"sampler": "ddpm", "steps": 10, "execute": True}, "inference.execute"),
    ({"sampler": "ddpm", "steps": 10}, "missing key"),
    ({"sampler": "ddpm", "steps": 10, "execute": 4, "evals_per_tick": 1}, "unknown key.*evals_per_tick"),
    ({"sampler": "ddim", "steps": 5, "execute": 4, "primer": "zero"}, "unknown key.*primer"),
    ({"sampler": "ddim", "steps": 5, "execute": 4, "sampling": "greedy"}, "inference.sampling"),
    ({"sampler": "foo", "steps": 5, "execute": 4}, "inference.sampler"),
])
def test_sequence_samplers_errors(inf, match):
    with pytest.raises(ValueError, match=match):
        validate_inference(inf, ScheduleConfig(**DDPM_SCHED), CFG)


def test_streaming_sampler_key_and_rule():
    sc = ScheduleConfig(**SCHED)
    assert validate_inference({**INF, "sampler": "streaming"}, sc, CFG) == {**INF, "sampler": "streaming"}
    with pytest.raises(ValueError, match="multiple"):
        validate_inference({**INF, "sampler": "streaming"}, ScheduleConfig(**DDPM_SCHED), CFG)
    with pytest.raises(ValueError, match="unknown key.*steps"):
        validate_inference({**INF, "steps": 8}, sc, CFG)
