"""The PyTorch DiT against docs/design.md, written out with plain tensor ops (no nn.Transformer)."""
import math

import pytest
import torch
import torch.nn.functional as F

from hdc_training.model import DiT, DiTConfig, sinusoidal_embedding
from hdc_training.schedule import NoiseSchedule, ScheduleConfig

TINY = DiTConfig(obs_dim=5, action_dim=3, obs_horizon=3, action_horizon=4, d_model=16, n_heads=2,
                 n_enc_layers=2, n_dec_layers=2, ffn_dim=24, prediction="x0")


def _ln(x, sd, p):
    return F.layer_norm(x, (x.shape[-1],), sd[p + ".weight"], sd[p + ".bias"], eps=1e-5)


def _attn(q_in, kv_in, sd, p, h, causal):
    d = q_in.shape[-1]
    w, b = sd[p + ".in_proj_weight"], sd[p + ".in_proj_bias"]
    q = q_in @ w[:d].T + b[:d]
    k = kv_in @ w[d:2 * d].T + b[d:2 * d]
    v = kv_in @ w[2 * d:].T + b[2 * d:]
    dh = d // h
    outs = []
    for i in range(h):
        sl = slice(i * dh, (i + 1) * dh)
        s = q[..., sl] @ k[..., sl].transpose(-1, -2) / math.sqrt(dh)
        if causal:
            n = s.shape[-1]
            s = s + torch.triu(torch.full((n, n), float("-inf")), 1)
        outs.append(torch.softmax(s, -1) @ v[..., sl])
    o = torch.cat(outs, -1)
    return o @ sd[p + ".out_proj.weight"].T + sd[p + ".out_proj.bias"]


def _ff(x, sd, p):
    h = x @ sd[p + ".linear1.weight"].T + sd[p + ".linear1.bias"]
    h = 0.5 * h * (1 + torch.erf(h / math.sqrt(2)))
    return h @ sd[p + ".linear2.weight"].T + sd[p + ".linear2.bias"]


def manual_forward(model: DiT, obs, noisy, levels):
    c, sd = model.config, {k: v.double() for k, v in model.state_dict().items()}
    obs, noisy = obs.double(), noisy.double()
    mem = obs @ sd["obs_emb.weight"].T + sd["obs_emb.bias"] + sd["obs_pos_emb"]
    for i in range(c.n_enc_layers):
        p = f"encoder.layers.{i}"
        a = _ln(mem, sd, p + ".norm1")
        mem = mem + _attn(a, a, sd, p + ".self_attn", c.n_heads, False)
        mem = mem + _ff(_ln(mem, sd, p + ".norm2"), sd, p)
    mem = _ln(mem, sd, "enc_norm")
    half = c.d_model // 2
    f = torch.exp(-math.log(10000.0) * torch.arange(half, dtype=torch.float64) / (half - 1))
    arg = levels.double()[..., None] * f
    emb = torch.cat([torch.sin(arg), torch.cos(arg)], -1)
    t = emb @ sd["time_mlp.0.weight"].T + sd["time_mlp.0.bias"]
    t = t * torch.tanh(F.softplus(t))
    t = t @ sd["time_mlp.2.weight"].T + sd["time_mlp.2.bias"]
    x = noisy @ sd["act_emb.weight"].T + sd["act_emb.bias"] + sd["act_pos_emb"] + t
    for i in range(c.n_dec_layers):
        p = f"decoder.layers.{i}"
        a = _ln(x, sd, p + ".norm1")
        x = x + _attn(a, a, sd, p + ".self_attn", c.n_heads, True)
        x = x + _attn(_ln(x, sd, p + ".norm2"), mem, sd, p + ".multihead_attn", c.n_heads, False)
        x = x + _ff(_ln(x, sd, p + ".norm3"), sd, p)
    return _ln(x, sd, "ln_f") @ sd["head.weight"].T + sd["head.bias"]


def randomize(model: DiT, seed: int) -> DiT:
    g = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for p in model.parameters():
            p.copy_(torch.randn(p.shape, generator=g) * 0.3)
    return model


@pytest.mark.parametrize("training", [False, True])
def test_forward_matches_design_formulas(training):
    torch.manual_seed(0)
    model = randomize(DiT(TINY), 1)
    model.train(training)
    obs = torch.randn(3, TINY.obs_horizon, TINY.obs_dim)
    noisy = torch.randn(3, TINY.action_horizon, TINY.action_dim)
    levels = torch.randint(0, 17, (3, TINY.action_horizon))
    with torch.no_grad():
        out = model(obs, noisy, levels)
    ref = manual_forward(model, obs, noisy, levels)
    assert out.shape == (3, TINY.action_horizon, TINY.action_dim)
    assert (out.double() - ref).abs().max().item() < 1e-5


def test_decoder_is_causal():
    model = randomize(DiT(TINY), 2).eval()
    obs = torch.randn(1, TINY.obs_horizon, TINY.obs_dim)
    noisy = torch.randn(1, TINY.action_horizon, TINY.action_dim)
    levels = torch.tensor([[4, 8, 12, 16]])
    with torch.no_grad():
        a = model(obs, noisy, levels)
        noisy2 = noisy.clone()
        noisy2[0, 2] += 1.0
        levels2 = levels.clone()
        levels2[0, 3] = 1
        b = model(obs, noisy2, levels2)
    assert torch.equal(a[0, :2], b[0, :2])  # earlier actions never see later ones
    assert not torch.allclose(a[0, 2:], b[0, 2:])


def test_state_dict_names_are_design_names():
    c = DiTConfig(obs_dim=7, action_dim=3, obs_horizon=2, action_horizon=4, d_model=8, n_heads=2,
                  n_enc_layers=1, n_dec_layers=1, ffn_dim=12)
    sd = DiT(c).state_dict()
    d = c.d_model
    expect = {
        "obs_emb.weight": (d, 7), "obs_emb.bias": (d,), "obs_pos_emb": (2, d), "enc_norm.weight": (d,),
        "enc_norm.bias": (d,), "act_emb.weight": (d, 3), "act_emb.bias": (d,), "act_pos_emb": (4, d),
        "time_mlp.0.weight": (4 * d, d), "time_mlp.0.bias": (4 * d,), "time_mlp.2.weight": (d, 4 * d),
        "time_mlp.2.bias": (d,), "ln_f.weight": (d,), "ln_f.bias": (d,), "head.weight": (3, d), "head.bias": (3,),
        "norm.obs_mean": (7,), "norm.obs_std": (7,), "norm.act_mean": (3,), "norm.act_std": (3,),
    }
    def attn(p):
        return {p + ".in_proj_weight": (3 * d, d), p + ".in_proj_bias": (3 * d,),
                p + ".out_proj.weight": (d, d), p + ".out_proj.bias": (d,)}
    def ffn(p):
        return {p + ".linear1.weight": (12, d), p + ".linear1.bias": (12,), p + ".linear2.weight": (d, 12),
                p + ".linear2.bias": (d,)}
    def norms(p, n):
        return {f"{p}.norm{j}.{w}": (d,) for j in range(1, n + 1) for w in ("weight", "bias")}
    expect.update(attn("encoder.layers.0.self_attn")); expect.update(ffn("encoder.layers.0"))
    expect.update(norms("encoder.layers.0", 2))
    expect.update(attn("decoder.layers.0.self_attn")); expect.update(attn("decoder.layers.0.multihead_attn"))
    expect.update(ffn("decoder.layers.0")); expect.update(norms("decoder.layers.0", 3))
    assert {k: tuple(v.shape) for k, v in sd.items()} == expect


def test_paper_size_param_count():
    from hdc_training.model import num_params
    n = num_params(DiT(DiTConfig()))
    assert 7.5e6 < n < 8.3e6  # docs/design.md: about 7.9 M


def test_sinusoidal_layout():
    e = sinusoidal_embedding(torch.tensor([0, 3]), 8)
    assert torch.equal(e[0], torch.tensor([0, 0, 0, 0, 1, 1, 1, 1], dtype=torch.float32))
    f = [math.exp(-math.log(10000) * j / 3) for j in range(4)]
    want = [math.sin(3 * x) for x in f] + [math.cos(3 * x) for x in f]
    assert torch.allclose(e[1], torch.tensor(want, dtype=torch.float32), atol=1e-7)


def test_config_validation():
    with pytest.raises(ValueError, match="n_heads"):
        DiTConfig(d_model=10, n_heads=3)
    with pytest.raises(ValueError, match="prediction"):
        DiTConfig(prediction="v")
    with pytest.raises(ValueError, match="unknown key"):
        DiTConfig.from_dict({**DiTConfig().to_dict(), "dropout": 0.1})
    with pytest.raises(ValueError, match="missing key"):
        d = DiTConfig().to_dict(); d.pop("ffn_dim"); DiTConfig.from_dict(d)


def test_schedule_matches_reference_table():
    """Same values as tests/data/schedule_reference.txt (exact-arithmetic reference)."""
    import os
    path = os.path.join(os.path.dirname(__file__), "..", "..", "tests", "data", "schedule_reference.txt")
    checked = 0
    with open(path) as f:
        for line in f:
            parts = line.split()
            if not parts or parts[0] not in ("alpha_bar", "posterior"):
                continue
            sched, n, b0, b1 = parts[1], int(parts[2]), float(parts[3]), float(parts[4])
            s = NoiseSchedule(ScheduleConfig(n, sched, b0, b1, 0.0))
            if parts[0] == "alpha_bar":
                k = int(parts[5])
                assert abs(float(s.alpha_bar[k]) - float(parts[6])) <= 1e-13
            else:
                k, t = int(parts[5]), int(parts[6])
                got = s.posterior(k, t)
                for g, w in zip(got, map(float, parts[7:10])):
                    assert abs(g - w) <= 1e-12 * max(1.0, abs(w))
            checked += 1
    assert checked > 100
