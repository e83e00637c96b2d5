import math

import pytest
import torch

from hdc_training.chunk import ChunkPolicy, level_sequence
from hdc_training.fixtures import random_model
from hdc_training.model import DiTConfig
from hdc_training.schedule import NoiseSchedule, ScheduleConfig

CFG = DiTConfig(obs_dim=5, action_dim=3, obs_horizon=2, action_horizon=4, d_model=16, n_heads=2,
                n_enc_layers=1, n_dec_layers=1, ffn_dim=16, prediction="x0")
SCHED = NoiseSchedule(ScheduleConfig(num_levels=10, beta_schedule="linear"))


def test_level_sequences():
    assert level_sequence(4, "ddpm", 4) == [(4, 3), (3, 2), (2, 1), (1, 0)]
    assert level_sequence(10, "ddim", 5) == [(10, 8), (8, 6), (6, 4), (4, 2), (2, 0)]
    assert level_sequence(10, "ddim", 1) == [(10, 0)]
    assert level_sequence(10, "ddpm", 5) == [(10, 8), (8, 6), (6, 4), (4, 2), (2, 0)]  # strided posterior
    with pytest.raises(ValueError, match="divide"):
        level_sequence(10, "ddpm", 3)
    with pytest.raises(ValueError, match="divide"):
        level_sequence(10, "ddim", 3)
    with pytest.raises(ValueError, match="sampler"):
        level_sequence(10, "streaming", 10)


class Recorder:
    """Wraps the model's decode to count calls and record their levels."""

    def __init__(self, model):
        self.calls, self.levels = 0, []
        self.inner = model.decode
        model.decode = self

    def __call__(self, mem, x, lv):
        self.calls += 1
        self.levels.append(lv[0].tolist())
        return self.inner(mem, x, lv)


@pytest.mark.parametrize("sampler,steps", [("ddpm", 10), ("ddim", 5), ("ddim", 2)])
@pytest.mark.parametrize("execute", [1, 2, 4])
def test_tick_rule(sampler, steps, execute):
    m = random_model(CFG, 2)
    rec = Recorder(m)
    pol = ChunkPolicy(m, SCHED, sampler, steps, execute, stochastic=False)
    pol.reset(torch.zeros(5))
    per_tick = []
    for t in range(8):
        before = rec.calls
        pol.step(torch.randn(5))
        per_tick.append(rec.calls - before)
    want = [steps if t % execute == 0 else 0 for t in range(8)]
    assert per_tick == want and pol.denoiser_calls == rec.calls
    j = SCHED.num_levels // steps
    assert [lv[0] for lv in rec.levels[:steps]] == list(range(SCHED.num_levels, 0, -j))
    assert all(len(set(lv)) == 1 for lv in rec.levels)  # the whole chunk at one level
    # reset drops the plan: the next step plans again
    pol.step(torch.randn(5))
    before = rec.calls
    pol.reset(torch.zeros(5))
    pol.step(torch.randn(5))
    assert rec.calls - before == steps


def test_executes_the_plan_in_order():
    m = random_model(CFG, 3)
    pol = ChunkPolicy(m, SCHED, "ddim", 5, 4, stochastic=False)
    pol.reset(torch.zeros(5))
    acts = [pol.step(torch.randn(5)) for _ in range(4)]
    plan = pol.plan
    for i in range(4):
        assert torch.equal(acts[i], m.norm.denormalize_act(plan[i]))


def _const_x0_model(c):
    m = random_model(CFG, 4)
    with torch.no_grad():
        m.head.weight.zero_()
        m.head.bias.copy_(torch.tensor(c))
    return m


@pytest.mark.parametrize("sampler,steps", [("ddpm", 10), ("ddim", 5), ("ddim", 1)])
@pytest.mark.parametrize("stochastic", [False, True])
def test_constant_x0_prediction_ends_at_it(sampler, steps, stochastic):
    """x̂0 = c at every level: the last jump (to s = 0) gives exactly c (c0 = 1, ct = 0 / DDIM x̂0)."""
    c = [0.5, -1.0, 2.0]
    m = _const_x0_model(c)
    pol = ChunkPolicy(m, SCHED, sampler, steps, 4, stochastic=stochastic,
                      generator=torch.Generator().manual_seed(0))
    pol.reset(torch.zeros(5))
    a = pol.step(torch.randn(5))
    assert torch.allclose(a, m.norm.denormalize_act(torch.tensor(c)), atol=1e-5)


def test_ddim_formula_one_step_by_hand():
    """DDIM with 2 steps on a constant-x0 model: x_5 = √ᾱ_5 c + √(1−ᾱ_5) ε̂ with ε̂ = (x_10 − √ᾱ_10 c)/√(1−ᾱ_10)."""
    c = torch.tensor([0.5, -1.0, 2.0])
    m = _const_x0_model(c.tolist())
    pol = ChunkPolicy(m, SCHED, "ddim", 2, 4, stochastic=True, generator=torch.Generator().manual_seed(5))
    xs = []
    inner = m.decode

    def spy(mem, x, lv):
        xs.append(x[0].clone())
        return inner(mem, x, lv)

    m.decode = spy
    pol.reset(torch.zeros(5))
    pol.step(torch.zeros(5))
    x10 = xs[0].double()
    ab = SCHED.alpha_bar
    eps = (x10 - math.sqrt(ab[10]) * c.double()) / math.sqrt(SCHED.one_minus_alpha_bar(10))
    x5 = (math.sqrt(ab[5]) * c.double() + math.sqrt(SCHED.one_minus_alpha_bar(5)) * eps).float()
    assert torch.equal(xs[1], x5)


def test_ddpm_deterministic_formula_by_hand():
    m = random_model(CFG, 5)
    pol = ChunkPolicy(m, SCHED, "ddpm", 10, 1, stochastic=False)
    hist = torch.randn(2, 5)
    got = pol.sample(hist)
    x = torch.zeros(4, 3)
    with torch.no_grad():
        mem = m.encode(hist[None])
        for k in range(10, 0, -1):
            pred = m.decode(mem, x[None], torch.full((1, 4), k))[0]
            c0, ct, _ = SCHED.posterior(k, k - 1)
            x = (c0 * pred.double() + ct * x.double()).float()
    assert torch.equal(got, x)


def test_from_config_and_errors():
    m = random_model(CFG, 6)
    cfg = {"schedule": SCHED.config.to_dict(),
           "inference": {"sampler": "ddim", "steps": 5, "execute": 2, "sampling": "deterministic"}}
    pol = ChunkPolicy.from_config(m, cfg)
    assert (pol.sampler, pol.steps, pol.execute, pol.stochastic) == ("ddim", 5, 2, False)
    with pytest.raises(ValueError, match="execute"):
        ChunkPolicy(m, SCHED, "ddpm", 10, 5)
    with pytest.raises(ValueError, match="execute"):
        ChunkPolicy(m, SCHED, "ddpm", 10, 0)
    with pytest.raises(RuntimeError):
        ChunkPolicy(m, SCHED, "ddpm", 10, 1).step(torch.zeros(5))


def test_committed_baseline_fixtures_regenerate_bit_identically(tmp_path):
    """tests/data/parity/tiny_{mlp,ddpm_x0,ddpm_eps,ddim} are what fixtures --set baselines writes."""
    import os

    from hdc_training.fixtures import SETS, write_fixture

    data = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tests", "data", "parity")
    for spec in SETS["baselines"]:
        write_fixture(spec, str(tmp_path))
        for suffix in (".safetensors", ".cases.safetensors"):
            name = spec["name"] + suffix
            with open(tmp_path / name, "rb") as a, open(os.path.join(data, name), "rb") as b:
                assert a.read() == b.read(), f"{name} is stale: python3 -m hdc_training.fixtures --set baselines"


def test_baseline_fixture_actions_follow_the_tick_rule():
    """The committed ddpm / ddim streams are ChunkPolicy's: re-run them from the committed model."""
    import os

    from hdc_training import safetensors_io
    from hdc_training.export import load_safetensors

    data = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tests", "data", "parity")
    for name in ("tiny_ddpm_x0", "tiny_ddpm_eps", "tiny_ddim"):
        m, cfg = load_safetensors(os.path.join(data, name + ".safetensors"))
        cases, _ = safetensors_io.load(os.path.join(data, name + ".cases.safetensors"))
        pol = ChunkPolicy.from_config(m, cfg, stochastic=False)
        pol.reset(cases["stream_obs"][0])
        got = torch.stack([pol.step(o) for o in cases["stream_obs"][1:]])
        assert torch.equal(got, cases["stream_actions"]), name
        inf = cfg["inference"]
        assert pol.denoiser_calls == -(-50 // inf["execute"]) * inf["steps"]


def test_hdc_rng_is_seeded_and_normal():
    """HdcRng mirrors hdc::Rng (the C++ parity test tiny_ddpm_* stream_actions_stochastic checks
    it bit for bit); here: seeding, re-seeding, the spare of the polar method, the moments."""
    from hdc_training.chunk import HdcRng

    a, b = HdcRng(3), HdcRng(3)
    xs = [a.normal() for _ in range(4001)]
    assert xs == [b.normal() for _ in range(4001)]
    a.reseed(3)
    assert a.normal() == xs[0] and a.normal() == xs[1]
    assert HdcRng(4).normal() != xs[0]
    t = torch.tensor(xs)
    assert abs(t.mean().item()) < 0.06 and abs(t.std().item() - 1) < 0.05
    assert all(0 <= HdcRng(9).uniform() < 1 for _ in range(10))


def test_stochastic_chunk_policy_with_hdc_seed_repeats_after_reset():
    m = random_model(CFG, 7)
    pol = ChunkPolicy(m, SCHED, "ddpm", 10, 2, stochastic=True, hdc_seed=5)
    pol.reset(torch.zeros(5))
    obs = [torch.randn(5) for _ in range(5)]
    first = [pol.step(o) for o in obs]
    pol.reset(torch.zeros(5))
    assert all(torch.equal(x, pol.step(o)) for x, o in zip(first, obs))
    det = ChunkPolicy(m, SCHED, "ddpm", 10, 2, stochastic=False)
    det.reset(torch.zeros(5))
    assert not torch.equal(first[0], det.step(obs[0]))
