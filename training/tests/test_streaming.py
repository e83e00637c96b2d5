import math

import pytest
import torch

from hdc_training.fixtures import random_model
from hdc_training.model import DiTConfig
from hdc_training.schedule import NoiseSchedule, ScheduleConfig
from hdc_training.streaming import StreamingPolicy

CFG = DiTConfig(obs_dim=5, action_dim=3, obs_horizon=2, action_horizon=4, d_model=16, n_heads=2,
                n_enc_layers=1, n_dec_layers=1, ffn_dim=16, prediction="x0")
SCHED = NoiseSchedule(ScheduleConfig(num_levels=8, beta_schedule="squaredcos_cap_v2"))


def test_constant_x0_prediction_is_returned_exactly():
    """Head weights 0, bias c: x̂_0 = c at every level, so the popped (level 0) action is c."""
    m = random_model(CFG, 1)
    with torch.no_grad():
        m.head.weight.zero_()
        m.head.bias.copy_(torch.tensor([0.5, -1.0, 2.0]))
    for e in (1, 2):
        pol = StreamingPolicy(m, SCHED, evals_per_tick=e, stochastic=True, generator=torch.Generator().manual_seed(0))
        pol.reset(torch.zeros(5))
        for _ in range(6):
            a = pol.step(torch.randn(5))
            want = m.norm.denormalize_act(torch.tensor([0.5, -1.0, 2.0]))
            assert torch.allclose(a, want, atol=1e-6)
            assert pol.levels == [2, 4, 6, 8]


def test_levels_and_history():
    m = random_model(CFG, 2)
    pol = StreamingPolicy(m, SCHED, evals_per_tick=2, stochastic=False)
    assert pol.jump == 1
    obs0 = torch.randn(5)
    pol.reset(obs0)
    assert torch.equal(pol.history[0], pol.history[1])
    assert torch.equal(pol.x, torch.zeros(4, 3))  # deterministic mode primes with zeros
    obs1 = torch.randn(5)
    pol.step(obs1)
    assert torch.allclose(pol.history[1], m.norm.normalize_obs(obs1))
    assert pol.levels == [2, 4, 6, 8]


def test_primer_zero_scales_noise_by_level():
    m = random_model(CFG, 3)
    pol = StreamingPolicy(m, SCHED, stochastic=True, generator=torch.Generator().manual_seed(1))
    xs = []
    for _ in range(300):
        pol.reset(torch.zeros(5))
        xs.append(pol.x.clone())
    std = torch.stack(xs).std(dim=(0, 2))
    for i, k in enumerate([2, 4, 6, 8]):
        assert abs(std[i].item() - math.sqrt(SCHED.one_minus_alpha_bar(k))) < 0.1


def test_invalid_settings_rejected():
    m = random_model(CFG, 4)
    with pytest.raises(ValueError, match="evals_per_tick"):
        StreamingPolicy(m, SCHED, evals_per_tick=3)
    with pytest.raises(ValueError, match="multiple"):
        StreamingPolicy(m, NoiseSchedule(ScheduleConfig(num_levels=6)))
    pol = StreamingPolicy(m, SCHED)
    with pytest.raises(RuntimeError, match="reset"):
        pol.step(torch.zeros(5))
    with pytest.raises(ValueError, match="obs_dim"):
        pol.reset(torch.zeros(4))


def test_from_config_follows_inference_sampling():
    m = random_model(CFG, 5)
    base = {"schedule": SCHED.config.to_dict(), "inference": {"evals_per_tick": 1, "primer": "zero"}}
    assert StreamingPolicy.from_config(m, base).stochastic  # absent: docs/design.md's stochastic streaming
    det = {**base, "inference": {**base["inference"], "sampling": "deterministic"}}
    assert not StreamingPolicy.from_config(m, det).stochastic
    assert StreamingPolicy.from_config(m, det, stochastic=True).stochastic  # an explicit choice wins
