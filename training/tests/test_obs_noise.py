"""Observation-noise augmentation: hdc::ObservationNoise's law and scales, per window, wired into training."""
import copy
import json

import pytest
import torch

from hdc_training import train as T
from hdc_training.config import ConfigError, recipe_from_dict
from hdc_training.obs_noise import SCALES, ObservationNoise, make, scale_vector
from hdc_training.synthetic import synthetic_shards, write_dataset

from test_train import TINY

J = 19


def test_scale_vector_follows_the_observation_layout():
    s = scale_vector(251, J)  # full goal: 44 state floats + 9 * 23
    assert torch.all(s[:J] == SCALES["dof_pos"])
    assert torch.all(s[J:2 * J] == SCALES["dof_vel"])
    assert torch.all(s[2 * J:2 * J + 3] == SCALES["ang_vel"])
    assert torch.all(s[2 * J + 3:2 * J + 6] == SCALES["gravity"])
    assert torch.all(s[2 * J + 6:] == SCALES["goal"]) and s[2 * J + 6:].numel() == 9 * 23
    with pytest.raises(ValueError, match="cannot hold"):
        scale_vector(44, J)  # no goal block


def test_scale_vector_keeps_only_the_named_terms():
    s = scale_vector(71, J, terms=("goal", "ang_vel"))
    assert torch.all(s[:2 * J] == 0) and torch.all(s[2 * J + 3:2 * J + 6] == 0)
    assert torch.all(s[2 * J:2 * J + 3] == SCALES["ang_vel"]) and torch.all(s[2 * J + 6:] == SCALES["goal"])
    assert torch.equal(scale_vector(71, J, terms=()), scale_vector(71, J))
    with pytest.raises(ValueError, match="imu"):
        scale_vector(71, J, terms=("imu",))
    with pytest.raises(ConfigError, match="obs_noise_terms"):
        _recipe(obs_noise_terms=["goal", "imu"])
    with pytest.raises(ConfigError, match="obs_noise_terms"):
        _recipe(obs_noise_terms="goal")
    assert _recipe(obs_noise_terms=["goal"]).train.obs_noise_terms == ["goal"]


def test_noise_is_uniform_within_the_scales_and_per_window():
    aug = ObservationNoise(71, J, fraction=1.0, level=2.0)
    obs = torch.randn(4000, 4, 71)
    d = aug(obs, torch.Generator().manual_seed(3)) - obs
    bound = scale_vector(71, J) * 2.0
    assert torch.all(d.abs() <= bound * (1 + 1e-5))
    # U(-b, b): mean |d| = b/2, every element drawn (no zero columns)
    assert torch.allclose(d.abs().mean(dim=(0, 1)), bound / 2, rtol=0.05)
    half = ObservationNoise(71, J, fraction=0.5, level=1.0)
    d = half(obs, torch.Generator().manual_seed(4)) - obs
    touched = (d.abs().amax(dim=(1, 2)) > 0).float().mean().item()
    assert 0.45 < touched < 0.55
    # a chosen window is noised in every observation of its history
    rows = d[d.abs().amax(dim=(1, 2)) > 0]
    assert torch.all(rows.abs().amax(dim=2) > 0)
    again = half(obs, torch.Generator().manual_seed(4)) - obs
    assert torch.equal(d, again)


def test_no_augmentation_draws_nothing():
    assert make(71, J, 0.0, 1.0) is None
    assert make(71, J, 0.7, 0.0) is None
    with pytest.raises(ValueError, match="obs_noise_fraction"):
        ObservationNoise(71, J, 1.5, 1.0)


def _recipe(**train):
    d = copy.deepcopy(TINY)
    d["train"].update(train)
    return recipe_from_dict(d, "tiny")


def test_recipe_checks_the_fields():
    with pytest.raises(ConfigError, match="obs_noise_fraction"):
        _recipe(obs_noise_fraction=-0.1)
    with pytest.raises(ConfigError, match="obs_noise_level"):
        _recipe(obs_noise_level=-1.0)


def test_training_sees_the_noise_and_resumes_exactly(tmp_path):
    data = write_dataset(tmp_path / "pre", synthetic_shards(episodes=16, frames=100, shards=2, seed=0))

    def run(out, until=None, resume=False, **train):
        tr = T.Trainer(_recipe(steps=40, **train), str(data), str(out), "3point", T.DistInfo("cpu"),
                       progress=False, resume=resume)
        tr.run(until=until)
        return [json.loads(x)["loss"] for x in (out / "metrics.jsonl").read_text().splitlines()]

    clean = run(tmp_path / "clean")
    noisy = run(tmp_path / "noisy", obs_noise_fraction=0.5, obs_noise_level=3.0)
    assert clean != noisy
    run(tmp_path / "part", until=20, obs_noise_fraction=0.5, obs_noise_level=3.0)
    resumed = run(tmp_path / "part", resume=True)
    assert resumed == noisy


def test_latency_term_gets_no_noise():
    s = scale_vector(72, 19, optional=("latency",))
    assert s[-1] == 0 and torch.equal(s[:71], scale_vector(71, 19))
    aug = ObservationNoise(72, 19, 1.0, 1.0, optional=("latency",))
    obs = torch.full((4, 2, 72), 0.05)
    out = aug(obs, torch.Generator().manual_seed(0))
    assert torch.all(out[..., 71] == 0.05) and not torch.equal(out[..., :71], obs[..., :71])


def test_noise_all_noises_every_row_within_the_scales():
    aug = ObservationNoise(72, 19, 0.0, 0.5, optional=("latency",))  # the fraction does not apply here
    rows = torch.zeros(300, 72)
    out = aug.noise_all(rows, torch.Generator().manual_seed(0))
    s = scale_vector(72, 19, optional=("latency",)) * 0.5
    assert torch.all(out.abs() <= s + 1e-7) and torch.all(out[:, -1] == 0)
    assert torch.all(out[:, :71].abs().amax(0) > 0.9 * s[:71])  # every row drawn, the whole range used
    assert not torch.equal(out[0], out[1])


def test_prev_action_term_gets_no_noise():
    s = scale_vector(271, J, optional=("latency", "prev_action"))
    assert torch.all(s[251:] == 0) and torch.equal(s[:251], scale_vector(251, J))
    with pytest.raises(ValueError, match="cannot hold"):
        scale_vector(252, J, optional=("latency", "prev_action"))


def test_scales_are_the_paper_values_in_layout_order():
    """SCALES comes from the library's generated layout (observation_layout.json; the ctest
    "observation: layout JSON is the library's" keeps it equal to the C++ table): these are
    the paper's values, in the order of the observation."""
    assert list(SCALES.items()) == [("dof_pos", 0.01), ("dof_vel", 0.1), ("ang_vel", 0.5),
                                    ("gravity", 0.1), ("goal", 0.05)]
