"""Issue 29's baselines in training: the MLP (model.kind "mlp"), DDPM training (level_mode
"sequence", epsilon prediction), their recipes, and export_run's MLP files and sampler relabels."""
import copy
import json
from pathlib import Path

import numpy as np
import pytest
import torch

from hdc_training import train as T
from hdc_training.config import ConfigError, load_recipe, recipe_from_dict
from hdc_training.export import load_safetensors
from hdc_training.export_run import export_run, main as export_main
from hdc_training.levels import sample_levels
from hdc_training.mlp import MLP, MLPPolicy
from hdc_training.synthetic import synthetic_shards, write_dataset

TRAINING_DIR = Path(__file__).resolve().parents[1]

TRAIN = {"batch_size": 64, "steps": 30, "lr": 2e-3, "warmup_steps": 5, "ema_decay": 0.9,
         "val_every": 15, "val_batches": 2, "ckpt_every": 10, "log_every": 5, "seed": 1}
MLP_RECIPE = {"model": {"kind": "mlp", "obs_horizon": 3, "hidden_dim": 32, "n_layers": 2, "dropout": 0.1},
              "train": TRAIN, "observation": {"latency": True}}
DDPM_RECIPE = {
    "model": {"obs_horizon": 2, "action_horizon": 4, "d_model": 32, "n_heads": 2, "n_enc_layers": 1,
              "n_dec_layers": 1, "ffn_dim": 64, "prediction": "epsilon"},
    "schedule": {"num_levels": 10, "beta_schedule": "linear", "beta_start": 0.0001, "beta_end": 0.02,
                 "clip_sample": 0.0},
    "inference": {"sampler": "ddpm", "steps": 10, "execute": 4},
    "train": {**TRAIN, "level_mode": "sequence"},
}
ROBOT = {"robot": "unitree_h1", "imu_body": "torso_link", "control_dt": 0.02,
         "joints": [{"name": f"j{i}"} for i in range(19)],
         "body_sets": {"3point": ["left_hand", "right_hand", "head"], "full": [f"b{i}" for i in range(23)]}}


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    """12 episodes x 60 frames with the latency term's records (the baselines use it)."""
    root = tmp_path_factory.mktemp("bdata")
    shards = synthetic_shards(episodes=12, frames=60, shards=1, seed=0)
    rng = np.random.default_rng(0)
    for s in shards:
        s["latency_s"] = rng.uniform(0.0, 0.09, len(s["episode_ends"]))
    return write_dataset(root / "pre", shards)


@pytest.fixture(scope="module")
def robot(tmp_path_factory):
    p = tmp_path_factory.mktemp("robot") / "robot.json"
    p.write_text(json.dumps(ROBOT))
    return p


def trainer(d, data, out, **kw):
    return T.Trainer(recipe_from_dict(copy.deepcopy(d), "r"), str(data), str(out), "3point", T.DistInfo("cpu"),
                     progress=False, **kw)


def test_mlp_trains_resumes_exactly_and_exports(data, robot, tmp_path):
    full = trainer(MLP_RECIPE, data, tmp_path / "full")
    assert isinstance(full.model, MLP) and full.model_cfg.obs_dim == 72  # 71 + the latency term
    # the MLP's sample is the DiT's window with its first action: o_{t-T_o+1..t} -> a_t
    dit = dict(copy.deepcopy(DDPM_RECIPE), observation={"latency": True})
    dit["model"]["obs_horizon"] = 3
    d = trainer(dit, data, tmp_path / "dit")
    ds_m, ds_d = full.train_set, d.train_set
    assert len(ds_m) == len(ds_d) + 3 * 11  # T_a - 1 more anchors per training episode
    i_d = 17
    i_m = int(np.nonzero(ds_m.anchor == ds_d.anchor[i_d])[0][0])
    (om, am), (od, ad) = ds_m[[i_m]], ds_d[[i_d]]
    assert torch.equal(om, od) and am.shape == (1, 1, 19) and torch.equal(am[:, 0], ad[:, 0])
    before = full.validate()
    assert set(before) == {"val_loss", "val_loss_raw"}
    last = full.run()
    assert last["val_loss"] < 0.85 * before["val_loss"]
    from hdc_training.plot_training import loss_label
    assert loss_label(tmp_path / "full") == "next-action MSE (normalized)"
    # dropout is on in training: two forward passes in train mode differ, eval ones do not
    x = torch.randn(4, 3, 72)
    full.model.train()
    assert not torch.equal(full.model(x), full.model(x))
    full.model.eval()
    assert torch.equal(full.model(x), full.model(x))
    # interrupted mid-epoch and resumed: the same weights, optimizer and dropout stream
    part = trainer(MLP_RECIPE, data, tmp_path / "part")
    part.run(until=13)
    resumed = trainer(MLP_RECIPE, data, tmp_path / "part", resume=True)
    assert resumed.step == 13
    resumed.run()
    a, b = T.load_checkpoint(tmp_path / "full" / "last.pt"), T.load_checkpoint(tmp_path / "part" / "last.pt")
    for key in ("model", "ema"):
        for k, v in (a[key] if key == "model" else a[key]["model"]).items():
            w = (b[key] if key == "model" else b[key]["model"])[k]
            assert torch.equal(v, w), (key, k)
    assert a["best_val"] == b["best_val"]
    # export: an MLP file (kind mlp, no schedule, inference {}) whose MLP reproduces the checkpoint's
    out = tmp_path / "mlp.safetensors"
    cfg = export_run(tmp_path / "full", out, robot_spec=robot)
    assert cfg["model"]["kind"] == "mlp" and "schedule" not in cfg and cfg["inference"] == {}
    assert cfg["observation"]["latency"] is True and cfg["model"]["obs_dim"] == 72
    back, cfg2 = load_safetensors(str(out))
    assert isinstance(back, MLP) and cfg2 == cfg
    ref = T.model_from_checkpoint(T.load_checkpoint(tmp_path / "full" / "best.pt"))
    obs = torch.randn(5, 72) * 0.3
    p_ref, p_back = MLPPolicy(ref), MLPPolicy(back)
    p_ref.reset(obs[0])
    p_back.reset(obs[0])
    for o in obs:
        assert torch.equal(p_ref.step(o), p_back.step(o))
    with pytest.raises(T.TrainError, match="no sampler"):
        export_run(tmp_path / "full", tmp_path / "x.safetensors", robot_spec=robot, sampler="ddim", steps=5)
    # the model card describes the MLP file
    from hdc_training.model_card import write_card
    card = write_card(out, [tmp_path / "full"], tmp_path / "card.md")
    assert "**MLP**" in card and "2 hidden layer(s) of 32" in card and "schedule: none" in card
    # --init from an MLP checkpoint (same network) works; a DiT checkpoint is refused
    init = trainer(MLP_RECIPE, data, tmp_path / "init", init=str(tmp_path / "full" / "last.pt"))
    assert torch.equal(init.model.layers[0].weight, ref.layers[0].weight)
    with pytest.raises(T.TrainError, match="MLP"):
        trainer(dit, data, tmp_path / "init2", init=str(tmp_path / "full" / "last.pt"))


def test_sequence_levels_one_per_sample_and_streaming_unchanged():
    s = T.LevelNoiseSampler(3, 25, 4, 19, 0.8, "sequence")
    levels, eps = s(512, torch.device("cpu"))
    assert levels.shape == (512, 4) and eps.shape == (512, 4, 19)
    assert torch.all(levels == levels[:, :1]) and levels.min() == 1 and levels.max() == 25
    assert len(levels[:, 0].unique()) == 25
    # streaming (the default) draws exactly what it drew before level_mode existed
    a = T.LevelNoiseSampler(3, 16, 4, 19, 0.8)
    g = torch.Generator().manual_seed(3)
    la, ea = a(64, torch.device("cpu"))
    assert torch.equal(la, sample_levels(64, 4, 16, 0.8, g)) and torch.equal(ea, torch.randn((64, 4, 19), generator=g))


def test_ddpm_run_trains_epsilon_with_sequence_levels_and_relabels(data, robot, tmp_path, monkeypatch):
    d = dict(copy.deepcopy(DDPM_RECIPE), observation={"latency": True})
    tr = trainer(d, data, tmp_path / "run")
    seen = []
    orig = T.diffusion_loss

    def spy(model, norm, tables, obs, act, levels, eps, prediction):
        seen.append((levels.clone(), prediction))
        return orig(model, norm, tables, obs, act, levels, eps, prediction)

    monkeypatch.setattr(T, "diffusion_loss", spy)
    before = tr.validate()
    assert set(before) == {"val_loss", "val_loss_raw"}  # no staircase in sequence mode
    seen.clear()
    last = tr.run()
    assert last["val_loss"] < before["val_loss"]
    train_levels = torch.cat([lv for lv, _ in seen[:5]])
    assert all(p == "epsilon" for _, p in seen)
    assert torch.all(train_levels == train_levels[:, :1]) and train_levels.max() > train_levels.min()
    monkeypatch.undo()
    # the recipe's file: ddpm 25-style block; relabels from the same weights
    cfg = export_run(tmp_path / "run", tmp_path / "ddpm.safetensors", robot_spec=robot)
    assert cfg["inference"] == {"sampler": "ddpm", "steps": 10, "execute": 4}
    assert cfg["schedule"]["beta_schedule"] == "linear" and cfg["model"]["prediction"] == "epsilon"
    out = tmp_path / "ddim5.safetensors"
    assert export_main(["--run", str(tmp_path / "run"), "--out", str(out), "--robot", str(robot),
                        "--sampler", "ddim", "--steps", "5", "--execute", "4"]) == 0
    m_ddim, c_ddim = load_safetensors(str(out))
    assert c_ddim["inference"] == {"sampler": "ddim", "steps": 5, "execute": 4}
    m_ddpm, _ = load_safetensors(str(tmp_path / "ddpm.safetensors"))
    for k, v in m_ddpm.state_dict().items():
        assert torch.equal(v, m_ddim.state_dict()[k]), k
    cfg = export_run(tmp_path / "run", tmp_path / "replan.safetensors", robot_spec=robot, execute=1,
                     sampling="deterministic")
    assert cfg["inference"] == {"sampler": "ddpm", "steps": 10, "execute": 1, "sampling": "deterministic"}
    assert export_main(["--run", str(tmp_path / "run"), "--out", str(tmp_path / "bad.safetensors"),
                        "--robot", str(robot), "--sampler", "ddim", "--steps", "3"]) == 2  # 3 does not divide 10
    from hdc_training.model_card import write_card
    card = write_card(out, [tmp_path / "run"], tmp_path / "card.md")
    assert "**DDIM** full-sequence sampling, 5 denoiser call(s) per plan, 4 of the 4 actions" in card
    assert "level_mode sequence" in card


def test_streaming_run_relabels_too(data, robot, tmp_path):
    d = copy.deepcopy(DDPM_RECIPE)
    d["model"]["prediction"] = "x0"
    d["schedule"] = {**d["schedule"], "num_levels": 8, "beta_schedule": "squaredcos_cap_v2"}
    d["inference"] = {"evals_per_tick": 1, "primer": "zero", "sampling": "deterministic"}
    d["train"] = {**TRAIN, "steps": 3}
    d["observation"] = {"latency": True}
    tr = trainer(d, data, tmp_path / "run")
    tr.run()
    assert "val_loss_stair" in json.loads((tmp_path / "run" / "metrics.jsonl").read_text().splitlines()[-1])
    cfg = export_run(tmp_path / "run", tmp_path / "a.safetensors", robot_spec=robot)
    assert cfg["inference"] == d["inference"]
    cfg = export_run(tmp_path / "run", tmp_path / "b.safetensors", robot_spec=robot, sampler="ddim", steps=2)
    assert cfg["inference"] == {"sampler": "ddim", "steps": 2, "execute": 4, "sampling": "deterministic"}
    with pytest.raises(T.TrainError, match="--steps"):
        export_run(tmp_path / "run", tmp_path / "c.safetensors", robot_spec=robot, sampler="ddim")
    with pytest.raises(T.TrainError, match="streaming"):
        export_run(tmp_path / "run", tmp_path / "c.safetensors", robot_spec=robot, execute=2)


def test_baseline_recipes_validate_and_match_the_contract():
    r = {n: load_recipe(TRAINING_DIR / "configs" / f"baseline-{n}.json") for n in ("mlp", "ddpm", "hdc")}
    for x in r.values():
        t = x.train
        assert (t.batch_size, t.steps, t.warmup_steps, t.ema_decay, t.std_floor, t.seed) == (256, 6000, 200, 0.999, 0.05, 0)
        assert (t.val_every, t.ckpt_every, x.terms) == (1000, 500, ("latency",))
    assert r["mlp"].model == {"kind": "mlp", "obs_horizon": 4, "hidden_dim": 512, "n_layers": 2, "dropout": 0.1}
    assert r["mlp"].schedule == {} and r["mlp"].inference == {}
    assert (r["mlp"].train.lr, r["mlp"].train.betas, r["mlp"].train.weight_decay) == (1.5e-4, (0.95, 0.999), 1e-5)
    dit = {"obs_horizon": 4, "action_horizon": 4, "d_model": 128, "n_heads": 4, "n_enc_layers": 2,
           "n_dec_layers": 2, "ffn_dim": 512}
    assert r["ddpm"].model == {**dit, "prediction": "epsilon"} and r["hdc"].model == {**dit, "prediction": "x0"}
    assert r["ddpm"].schedule["num_levels"] == 1000 and r["ddpm"].schedule["beta_schedule"] == "linear"
    assert r["ddpm"].schedule["clip_sample"] == 5.0  # z-scored actions: x0 estimates within 5 std
    assert (r["ddpm"].schedule["beta_start"], r["ddpm"].schedule["beta_end"]) == (1e-4, 0.02)
    assert r["ddpm"].inference == {"sampler": "ddpm", "steps": 25, "execute": 4, "sampling": "stochastic"}
    assert (r["ddpm"].train.lr, r["ddpm"].train.weight_decay, r["ddpm"].train.level_mode) == (3e-4, 1e-6, "sequence")
    assert r["hdc"].schedule["num_levels"] == 16 and r["hdc"].schedule["beta_schedule"] == "squaredcos_cap_v2"
    assert r["hdc"].inference == {"evals_per_tick": 1, "primer": "zero", "sampling": "deterministic"}
    assert (r["hdc"].train.lr, r["hdc"].train.weight_decay, r["hdc"].train.level_mode) == (1e-3, 1e-5, "streaming")


@pytest.mark.parametrize("change, msg", [
    (lambda d: d["train"].update(level_mode="foo"), r"r: train: \"level_mode\" must be one of streaming, sequence"),
    (lambda d: d["train"].update(level_mode="streaming"), r"r: train: level_mode \"streaming\": num_levels \(10\)"),
    (lambda d: d.update(posttrain={"level_mode": "streaming"}), r"r: posttrain: level_mode \"streaming\""),
    (lambda d: d["inference"].update(steps=3), r"r: inference.steps \(3\) must be in 1..10 and divide .* 'ddpm'"),
    (lambda d: d["inference"].update(sampler="ddim", steps=3), r"r: inference.steps \(3\) must be in 1..10"),
    (lambda d: d["inference"].update(execute=5), r"r: inference.execute \(5\) must be in 1..model.action_horizon"),
    (lambda d: d["inference"].update(evals_per_tick=1), r"r: .*unknown key\(s\) \['evals_per_tick'\]"),
    (lambda d: d["inference"].update(sampler="beam"), r"r: inference.sampler must be one of"),
    (lambda d: d["model"].update(kind="rnn"), r"r: model.kind must be one of"),
])
def test_bad_ddpm_recipes_name_the_key(change, msg):
    d = copy.deepcopy(DDPM_RECIPE)
    recipe_from_dict(copy.deepcopy(d), "r")  # the base one is fine (N = 10 is no multiple of T_a = 4)
    change(d)
    with pytest.raises(ConfigError, match=msg):
        recipe_from_dict(d, "r")


@pytest.mark.parametrize("change, msg", [
    (lambda d: d.update(schedule=DDPM_RECIPE["schedule"]), r"r: \"schedule\": an MLP recipe"),
    (lambda d: d.update(inference={"evals_per_tick": 1}), r"r: \"inference\": an MLP recipe takes no inference"),
    (lambda d: d["model"].update(dropout=1.0), r"r: model.dropout must be in \[0, 1\)"),
    (lambda d: d["model"].update(d_model=64), r"r: .*unknown key\(s\) \['d_model'\]"),
    (lambda d: d["model"].pop("hidden_dim"), r"r: .*missing key\(s\) \['hidden_dim'\]"),
])
def test_bad_mlp_recipes_name_the_key(change, msg):
    d = copy.deepcopy(MLP_RECIPE)
    change(d)
    with pytest.raises(ConfigError, match=msg):
        recipe_from_dict(d, "r")
    ok = copy.deepcopy(MLP_RECIPE)
    ok["inference"] = {}
    assert recipe_from_dict(ok, "r").inference == {}


def test_cli_trains_an_mlp(data, tmp_path, capsys):
    cfg = tmp_path / "mlp.json"
    cfg.write_text(json.dumps(MLP_RECIPE))
    assert T.main(["--config", str(cfg), "--data", str(data), "--out", str(tmp_path / "r"), "--steps", "4",
                   "--threads", "1", "--no-progress"]) == 0
    ck = T.load_checkpoint(tmp_path / "r" / "last.pt")
    assert ck["model_config"]["kind"] == "mlp" and ck["step"] == 4
    assert json.loads((tmp_path / "r" / "config.json").read_text())["model"]["kind"] == "mlp"


def test_mlp_observation_noise_works_as_for_the_dit(data, tmp_path):
    d = copy.deepcopy(MLP_RECIPE)
    d["train"].update(steps=3, log_every=1)
    clean = trainer(copy.deepcopy(d), data, tmp_path / "clean")
    d["train"].update(obs_noise_fraction=1.0, obs_noise_terms=["dof_pos", "goal"])
    noisy = trainer(d, data, tmp_path / "noisy")
    assert clean.obs_noise is None and noisy.obs_noise is not None
    clean.run(until=3)
    noisy.run(until=3)
    lc = [json.loads(x)["loss"] for x in (tmp_path / "clean" / "metrics.jsonl").read_text().splitlines()]
    ln = [json.loads(x)["loss"] for x in (tmp_path / "noisy" / "metrics.jsonl").read_text().splitlines()]
    assert lc != ln  # the same batches, noised inputs
