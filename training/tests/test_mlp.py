import pytest
import torch

from hdc_training.mlp import MLP, MLPConfig, MLPPolicy

CFG = MLPConfig(obs_dim=5, action_dim=3, obs_horizon=3, hidden_dim=8, n_layers=2, dropout=0.1)


def test_config_checks_and_round_trip():
    assert MLPConfig.from_dict(CFG.to_dict()) == CFG
    d = CFG.to_dict()
    del d["dropout"]
    assert MLPConfig.from_dict(d).dropout == 0.1  # optional
    with pytest.raises(ValueError, match="unknown"):
        MLPConfig.from_dict({**CFG.to_dict(), "d_model": 4})
    with pytest.raises(ValueError, match="missing"):
        MLPConfig.from_dict({k: v for k, v in CFG.to_dict().items() if k != "hidden_dim"})
    with pytest.raises(ValueError, match="model.kind"):
        MLPConfig(kind="dit")
    with pytest.raises(ValueError, match="model.dropout"):
        MLPConfig(dropout=1.0)
    with pytest.raises(ValueError, match="model.n_layers"):
        MLPConfig(n_layers=0)


def test_forward_is_the_formula():
    torch.manual_seed(0)
    m = MLP(CFG).eval()
    obs = torch.randn(2, 3, 5)
    h = obs.reshape(2, 15)  # oldest frame first
    for i in range(2):
        h = torch.relu(h @ m.layers[i].weight.T + m.layers[i].bias)
    want = h @ m.layers[2].weight.T + m.layers[2].bias
    assert torch.allclose(m(obs), want, atol=1e-6)
    assert len(m.layers) == 3 and m.layers[0].in_features == 15 and m.layers[2].out_features == 3


def test_policy_history_and_normalization():
    torch.manual_seed(1)
    m = MLP(CFG)
    m.norm.set(torch.randn(5), torch.rand(5) + 0.5, torch.randn(3), torch.rand(3) + 0.5)
    pol = MLPPolicy(m)
    with pytest.raises(RuntimeError):
        pol.step(torch.zeros(5))
    frames = [torch.randn(5) for _ in range(4)]
    pol.reset(frames[0])
    for f in frames[1:]:
        a = pol.step(f)
    hist = torch.stack([m.norm.normalize_obs(f) for f in frames[1:]])
    with torch.no_grad():
        assert torch.allclose(a, m.norm.denormalize_act(m(hist[None])[0]), atol=1e-6)
