"""The training loop: it learns, resumes exactly, initialises post-training, exports, runs under torchrun."""
import copy
import json
import warnings
import time
import os
import signal
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from hdc_training import train as T
from hdc_training.config import ConfigError, recipe_from_dict
from hdc_training.export import load_safetensors
from hdc_training.export_run import export_run
from hdc_training.synthetic import synthetic_shards, write_dataset

TRAINING_DIR = Path(__file__).resolve().parents[1]

TINY = {
    "model": {"obs_horizon": 2, "action_horizon": 4, "d_model": 32, "n_heads": 2, "n_enc_layers": 1,
              "n_dec_layers": 1, "ffn_dim": 64, "prediction": "x0"},
    "schedule": {"num_levels": 8, "beta_schedule": "squaredcos_cap_v2", "beta_start": 0.0001,
                 "beta_end": 0.02, "clip_sample": 0.0},
    "inference": {"evals_per_tick": 1, "primer": "zero"},
    "train": {"batch_size": 64, "steps": 50, "lr": 2e-3, "warmup_steps": 10, "ema_decay": 0.9,
              "val_every": 25, "val_batches": 4, "ckpt_every": 10, "log_every": 5, "seed": 1},
    "posttrain": {"steps": 20, "warmup_steps": 2, "recompute_norm": False},
}


def recipe(**train):
    d = copy.deepcopy(TINY)
    d["train"].update(train)
    return recipe_from_dict(d, "tiny")


@pytest.fixture(scope="module")
def data_dirs(tmp_path_factory):
    root = tmp_path_factory.mktemp("data")
    pre = write_dataset(root / "pre", synthetic_shards(episodes=16, frames=100, shards=2, seed=0))
    post = write_dataset(root / "post", synthetic_shards(episodes=8, frames=100, shards=1, seed=5, obs_noise=0.05),
                         stage="posttrain")
    return pre, post


def trainer(rc, data, out, **kw):
    return T.Trainer(rc, str(data), str(out), "3point", T.DistInfo("cpu"), progress=False, **kw)


def test_loss_goes_down(data_dirs, tmp_path):
    tr = trainer(recipe(steps=120, val_every=120, lr=3e-3), data_dirs[0], tmp_path / "run")
    before = tr.validate()["val_loss"]
    last = tr.run()
    assert last["step"] == 120
    assert last["val_loss"] < 0.25 * before, (before, last)
    assert last["val_loss_stair"] < 0.5 * before
    lines = [json.loads(x) for x in (tmp_path / "run" / "metrics.jsonl").read_text().splitlines()]
    assert [r["step"] for r in lines][:3] == [5, 10, 15]
    assert lines[-1]["loss"] < lines[0]["loss"]
    # warm-up then cosine: lr rises to the peak and decays to ~0 at the end
    lrs = [r["lr"] for r in lines]
    assert max(lrs) == pytest.approx(3e-3, rel=0.05) and lrs[-1] < 1e-5 and lrs[0] < lrs[1]
    ck = T.load_checkpoint(tmp_path / "run" / "best.pt")
    assert ck["best_val"] == pytest.approx(last["val_loss"])
    # run as the controller would (Algorithm 1) on held-out episodes: far better than the mean action
    from hdc_training.evaluate import evaluate_open_loop
    val_eps = T.split_episodes(tr.data.num_episodes, tr.tc.val_fraction, tr.tc.seed)[1]
    res = evaluate_open_loop(T.model_from_checkpoint(ck), ck["recipe"], tr.data, val_eps, max_frames=200)
    assert res["frames"] == 100 and len(res["per_joint_rmse_rad"]) == 19
    assert res["action_rmse_rad"] < 0.5 * res["mean_action_rmse_rad"], res
    # observation noise per tick: level 0 is the clean run exactly, level 1 changes the actions
    from hdc_training import obs_noise
    args = (T.model_from_checkpoint(ck), ck["recipe"], tr.data, val_eps)
    zero = obs_noise.ObservationNoise(tr.data.obs_dim, 19, 1.0, 0.0)
    assert evaluate_open_loop(*args, max_frames=200, obs_noise=zero)["action_rmse_rad"] == res["action_rmse_rad"]
    noisy = evaluate_open_loop(*args, max_frames=200, obs_noise=obs_noise.ObservationNoise(tr.data.obs_dim, 19, 1.0, 1.0))
    assert noisy["action_rmse_rad"] != res["action_rmse_rad"] and noisy["obs_noise_scale_max"] == 0.5


def test_epsilon_prediction_trains(data_dirs, tmp_path):
    d = copy.deepcopy(TINY)
    d["model"]["prediction"] = "epsilon"
    d["train"].update(steps=60, val_every=60)
    tr = trainer(recipe_from_dict(d), data_dirs[0], tmp_path / "run")
    before = tr.validate()["val_loss"]
    assert tr.run()["val_loss"] < before


def _states_equal(a: dict, b: dict, path=""):
    assert type(a) == type(b), path
    if isinstance(a, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            _states_equal(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _states_equal(x, y, f"{path}[{i}]")
    elif isinstance(a, torch.Tensor):
        assert torch.equal(a, b), path
    else:
        assert a == b, path


def test_resume_is_exact(data_dirs, tmp_path):
    # 1400 training windows / 64 = 21 batches per epoch: the interruption at 30 is mid-epoch 2
    rc = recipe(steps=50)
    full = trainer(rc, data_dirs[0], tmp_path / "full")
    assert full.batches_per_epoch < 30
    full.run()
    part = trainer(rc, data_dirs[0], tmp_path / "part")
    part.run(until=30)
    assert T.load_checkpoint(tmp_path / "part" / "last.pt")["step"] == 30
    with pytest.raises(T.TrainError, match="--resume"):
        trainer(rc, data_dirs[0], tmp_path / "part")
    resumed = trainer(rc, data_dirs[0], tmp_path / "part", resume=True)
    assert resumed.step == 30
    resumed.run()
    a = T.load_checkpoint(tmp_path / "full" / "last.pt")
    b = T.load_checkpoint(tmp_path / "part" / "last.pt")
    for key in ("step", "model", "ema", "optimizer", "scheduler", "noise_rng", "best_val"):
        _states_equal(a[key], b[key], key)
    # the logged losses after the resume point are the same numbers too
    la = [json.loads(x) for x in (tmp_path / "full" / "metrics.jsonl").read_text().splitlines()]
    lb = [json.loads(x) for x in (tmp_path / "part" / "metrics.jsonl").read_text().splitlines()]
    assert [r["loss"] for r in la if r["step"] > 30] == [r["loss"] for r in lb if r["step"] > 30]


def test_posttrain_initialises_from_pretrain(data_dirs, tmp_path):
    pre = trainer(recipe(steps=20), data_dirs[0], tmp_path / "pre")
    pre.run()
    post = trainer(recipe(), data_dirs[1], tmp_path / "post", init=str(tmp_path / "pre" / "last.pt"))
    assert post.stage == "posttrain" and post.tc.steps == 20  # the recipe's posttrain block applies
    src = T.model_from_checkpoint(T.load_checkpoint(tmp_path / "pre" / "last.pt"))
    for k, v in src.state_dict().items():  # EMA weights and normalization statistics carried over
        assert torch.equal(v, post.model.state_dict()[k]), k
    post.run()
    ck = T.load_checkpoint(tmp_path / "post" / "last.pt")
    assert ck["stage"] == "posttrain" and ck["init"].endswith("last.pt")
    assert torch.equal(ck["model"]["norm.obs_std"], src.norm.obs_std)


def test_init_rejects_other_architecture(data_dirs, tmp_path):
    trainer(recipe(steps=10), data_dirs[0], tmp_path / "a").run()
    d = copy.deepcopy(TINY)
    d["model"]["d_model"] = 16
    with pytest.raises(T.TrainError, match="differs"):
        trainer(recipe_from_dict(d), data_dirs[1], tmp_path / "b", init=str(tmp_path / "a" / "last.pt"))


def test_export_round_trip(data_dirs, tmp_path):
    trainer(recipe(steps=20), data_dirs[0], tmp_path / "run").run()
    spec = {"robot": "unitree_h1", "imu_body": "torso_link", "control_dt": 0.02,
            "joints": [{"name": f"j{i}"} for i in range(19)],
            "body_sets": {"3point": ["left_hand", "right_hand", "head"], "full": [f"b{i}" for i in range(23)]}}
    (tmp_path / "robot.json").write_text(json.dumps(spec))
    out = tmp_path / "w" / "m.safetensors"
    cfg = export_run(tmp_path / "run", out, robot_spec=tmp_path / "robot.json")
    model, cfg2 = load_safetensors(str(out))
    assert cfg2 == cfg
    assert cfg["observation"] == {"goal": "3point", "joints": [f"j{i}" for i in range(19)],
                                  "bodies": ["left_hand", "right_hand", "head"], "imu_body": "torso_link"}
    assert cfg["robot"] == "unitree_h1" and cfg["control_hz"] == 50
    assert cfg["schedule"] == TINY["schedule"] and cfg["model"]["obs_dim"] == 71
    ck = T.load_checkpoint(tmp_path / "run" / "best.pt")
    ref = T.model_from_checkpoint(ck)
    for k, v in ref.state_dict().items():
        assert torch.equal(v, model.state_dict()[k]), k
    # the repository's robot spec fits the 3-point model (the default --robot)
    from hdc_training.export_run import DEFAULT_ROBOT
    if DEFAULT_ROBOT.is_file():
        cfg = export_run(tmp_path / "run", tmp_path / "h1.safetensors")
        assert cfg["observation"]["bodies"] == ["left_hand", "right_hand", "head"]
        assert cfg["observation"]["joints"][0] == "left_hip_yaw_joint" and len(cfg["observation"]["joints"]) == 19
    # the model card reads the same files back
    from hdc_training.model_card import write_card
    ev = tmp_path / "h1-3point-val-dr.json"  # an hdc-eval --json row; its file name names the motion set
    ev.write_text(json.dumps({"policy": "h1.safetensors", "env": "dr", "motions": 60, "success_rate": 0.25,
                              "mpjpe_g_mm": 50.0, "mpjpe_mm": 30.0, "acc_mm": 1.0, "vel_mm": 4.0, "tick_ms_p50": 0.1}))
    card = write_card(out, [tmp_path / "run"], tmp_path / "card.md", evals=[ev])
    assert "| `h1-3point-val-dr.json` | dr | 60 | 25.0 % | 50.0 | 30.0 |" in card
    assert f"{sum(p.numel() for p in model.parameters()):,} parameters" in card
    assert f"| pretrain | `{data_dirs[0]}` | 1600 | 16 |" in card and f"{ck['best_val']:.4g}" in card
    spec["body_sets"]["3point"] = ["head"]  # 44 + 9 != 71
    (tmp_path / "robot.json").write_text(json.dumps(spec))
    with pytest.raises(T.TrainError, match="obs_dim"):
        export_run(tmp_path / "run", out, robot_spec=tmp_path / "robot.json")


def test_cli_errors_are_one_line(data_dirs, tmp_path, capsys):
    bad = tmp_path / "bad.json"
    d = copy.deepcopy(TINY)
    d["train"]["lr_typo"] = 1
    bad.write_text(json.dumps(d))
    assert T.main(["--config", str(bad), "--data", str(data_dirs[0]), "--out", str(tmp_path / "r")]) == 2
    assert "unknown key \"lr_typo\"" in capsys.readouterr().err
    good = tmp_path / "good.json"
    good.write_text(json.dumps(TINY))
    assert T.main(["--config", str(good), "--data", str(tmp_path / "none"), "--out", str(tmp_path / "r")]) == 2
    assert "manifest.json: file missing" in capsys.readouterr().err
    assert T.main(["--config", str(good), "--data", str(data_dirs[0]), str(data_dirs[1]),
                   "--out", str(tmp_path / "r")]) == 2
    assert "datasets read together must agree" in capsys.readouterr().err
    assert T.main(["--config", str(good), "--data", str(data_dirs[0]), str(data_dirs[1]), "--mix-stages",
                   "--out", str(tmp_path / "mixed"), "--steps", "2", "--no-progress"]) == 0
    assert T.load_checkpoint(tmp_path / "mixed" / "last.pt")["stage"] == "pretrain"
    assert T.main(["--config", str(good), "--data", str(data_dirs[0]), "--out", str(tmp_path / "r"),
                   "--goal", "full", "--steps", "3", "--no-progress"]) == 0
    assert T.load_checkpoint(tmp_path / "r" / "last.pt")["model_config"]["obs_dim"] == 251


def test_shipped_recipes_load():
    recipes = {p.name: T.load_recipe(p) for p in sorted((TRAINING_DIR / "configs").glob("*.json"))}
    assert {"cpu.json", "cpu-long.json", "cpu-long-h16.json", "paper.json", "tiny.json"} <= recipes.keys()
    # The T_o experiment differs from the shipped recipe in the history length only.
    long, h16 = recipes["cpu-long.json"], recipes["cpu-long-h16.json"]
    assert h16.model == {**long.model, "obs_horizon": 16} and h16.train == long.train
    for name in ("cpu.json", "cpu-fast.json", "paper.json", "tiny.json"):
        r = recipes[name]
        assert name in ("tiny.json", "cpu-fast.json") or r.train.lr == 1.5e-4  # the paper's recipe
        assert r.train.betas == (0.95, 0.999) and r.train.weight_decay == 1e-5
    fast = recipes["cpu-fast.json"]
    assert (fast.train.lr, fast.train.std_floor, fast.train.steps) == (1e-3, 0.05, 4000)
    paper = recipes["paper.json"].model
    assert (paper["d_model"], paper["n_heads"], paper["n_enc_layers"], paper["ffn_dim"]) == (256, 8, 4, 1024)
    with pytest.raises(ConfigError, match="evals_per_tick"):
        recipe_from_dict({**TINY, "inference": {"evals_per_tick": 3, "primer": "zero"}})


def test_torchrun_two_processes(data_dirs, tmp_path):
    cfg = tmp_path / "tiny.json"
    cfg.write_text(json.dumps({**TINY, "train": {**TINY["train"], "batch_size": 32}}))
    env = {**os.environ, "PYTHONPATH": str(TRAINING_DIR), "OMP_NUM_THREADS": "1"}
    # "--redirects 1 --tee 2": Debian's torch 1.13 under Python 3.11 cannot parse the default "0"
    # (enum.Flag iteration skips Std.NONE), see docs/training.md
    # static rendezvous on a free port: the c10d store of --standalone broke its pipe at exit
    # under heavy load ("RendezvousConnectionError ... Broken pipe")
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    cmd = [sys.executable, "-m", "torch.distributed.run", "--nproc_per_node", "2", "--master_addr", "127.0.0.1",
           "--master_port", str(port), "--monitor_interval", "0.2",
           "--redirects", "1", "--tee", "2", "--log_dir", str(tmp_path / "logs"),
           "-m", "hdc_training.train", "--config", str(cfg), "--data", str(data_dirs[0]),
           "--out", str(tmp_path / "ddp"), "--steps", "12", "--device", "cpu", "--no-progress"]
    # own process group, so a hang kills the launcher *and* its workers (no orphaned ranks)
    log = tmp_path / "launcher.log"
    with open(log, "w") as out:
        p = subprocess.Popen(cmd, env=env, stdout=out, stderr=subprocess.STDOUT, text=True, start_new_session=True)
        # Debian's torch 1.13 launcher sometimes hangs at exit after the workers finished (seen
        # once in ~10 CI runs: both ranks past the final barrier, last.pt written, torchrun still
        # alive 150 s later). The training itself is what this test checks, so a launcher that
        # outlives a finished run by 30 s is killed and the hang reported as a warning.
        deadline, finished_at, hung = time.monotonic() + 150, None, False
        while p.poll() is None:
            now = time.monotonic()
            if finished_at is None and (tmp_path / "ddp" / "last.pt").exists():
                finished_at = now
            if now > deadline or (finished_at is not None and now - finished_at > 30):
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
                hung = finished_at is not None
                if not hung:
                    pytest.fail("torchrun did not finish in 150 s: " + log.read_text()[-3000:])
                break
            time.sleep(0.2)
    if hung:
        warnings.warn("torchrun hung at exit after the run finished; killed (torch 1.13 launcher)")
    else:
        assert p.returncode == 0, log.read_text()[-3000:]
    ck = T.load_checkpoint(tmp_path / "ddp" / "last.pt")
    assert ck["world_size"] == 2 and ck["step"] == 12 and len(ck["noise_rng"]) == 2
    assert not torch.equal(ck["noise_rng"][0], ck["noise_rng"][1])  # each rank its own noise stream
    assert len((tmp_path / "ddp" / "metrics.jsonl").read_text().splitlines()) >= 2  # rank 0 only writes


def test_ema_tracks_with_warmup_decay():
    from hdc_training.ema import EMA
    m = torch.nn.Linear(3, 2)
    ema = EMA(m, decay=0.99)
    with torch.no_grad():
        m.weight.fill_(1.0)
    w_init = copy.deepcopy(ema.model.weight)
    ema.update(m)  # first update: decay min(0.99, 1/10) = 0.1
    assert torch.allclose(ema.model.weight, 0.1 * w_init + 0.9)
    assert ema.num_updates == 1 and ema.current_decay() == pytest.approx(2 / 11)
    w0 = copy.deepcopy(ema.model.weight)
    ema.update(m)
    assert torch.allclose(ema.model.weight, (2 / 11) * w0 + (9 / 11) * 1.0)
    for _ in range(3000):
        ema.update(m)
    assert torch.allclose(ema.model.weight, torch.ones(2, 3), atol=1e-6)
    assert not any(p.requires_grad for p in ema.model.parameters())


def with_latency(shards, seed=0):
    """hdc-collect's extra records: per-episode latency, the executed (noisy) targets."""
    rng = np.random.default_rng(seed)
    for s in shards:
        s["latency_s"] = rng.uniform(0.0, 0.09, len(s["episode_ends"]))
        s["executed_action"] = s["action"] + rng.normal(0.0, 0.02, s["action"].shape)
    return shards


def test_latency_term_trains_exports_and_widens_a_plain_model(data_dirs, tmp_path):
    lat_data = write_dataset(tmp_path / "lat", with_latency(synthetic_shards(episodes=16, frames=100, shards=2, seed=0)))
    d = copy.deepcopy(TINY)
    d["observation"] = {"latency": True}
    rc = recipe_from_dict(d, "tiny-latency")
    # --init from a model without the term: same weights, a zero obs_emb column, so the same function.
    trainer(recipe(steps=10), data_dirs[0], tmp_path / "plain").run()
    src = T.model_from_checkpoint(T.load_checkpoint(tmp_path / "plain" / "last.pt"))
    tr = trainer(rc, lat_data, tmp_path / "run", init=str(tmp_path / "plain" / "last.pt"))
    assert tr.model_cfg.obs_dim == 72
    w = tr.model.state_dict()["obs_emb.weight"]
    assert torch.equal(w[:, :71], src.state_dict()["obs_emb.weight"]) and torch.all(w[:, 71] == 0)
    g = torch.Generator().manual_seed(0)
    obs = torch.randn(3, 2, 72, generator=g)
    noisy = torch.randn(3, 4, 19, generator=g)
    levels = torch.randint(1, 9, (3, 4), generator=g)
    tr.model.eval()
    with torch.no_grad():
        a = tr.model(obs, noisy, levels)
        obs[:, :, 71] = 5.0
        assert torch.allclose(a, tr.model(obs, noisy, levels))
        assert torch.allclose(a, src.eval()(obs[:, :, :71], noisy, levels), atol=1e-6)
    tr.run()
    spec = {"robot": "unitree_h1", "imu_body": "torso_link", "control_dt": 0.02,
            "joints": [{"name": f"j{i}"} for i in range(19)],
            "body_sets": {"3point": ["left_hand", "right_hand", "head"], "full": [f"b{i}" for i in range(23)]}}
    (tmp_path / "robot.json").write_text(json.dumps(spec))
    cfg = export_run(tmp_path / "run", tmp_path / "m.safetensors", robot_spec=tmp_path / "robot.json")
    assert cfg["observation"]["latency"] is True and cfg["model"]["obs_dim"] == 72
    # The term cannot be switched on or off by --resume, nor read from data that lack it.
    with pytest.raises(T.TrainError, match="observation"):
        T.Trainer(recipe(), str(lat_data), str(tmp_path / "run"), "3point", T.DistInfo("cpu"), progress=False,
                  resume=True)
    with pytest.raises(T.DatasetError, match="episodes.json: file missing"):
        trainer(rc, data_dirs[0], tmp_path / "nolat")
    # Widened once more by the previous-action term (19 values after the latency term); a model
    # with the terms in another order cannot be.
    d["observation"] = {"latency": True, "prev_action": True}
    both = trainer(recipe_from_dict(d, "both"), lat_data, tmp_path / "both", init=str(tmp_path / "m.safetensors"))
    assert both.model_cfg.obs_dim == 91 and torch.all(both.model.state_dict()["obs_emb.weight"][:, 72:] == 0)
    d["observation"] = {"prev_action": True}
    with pytest.raises(T.TrainError, match="observation terms"):
        trainer(recipe_from_dict(d, "pa"), lat_data, tmp_path / "pa", init=str(tmp_path / "m.safetensors"))
    # Noise on the prev_action inputs (against copying the history) trains; it needs the term.
    d["train"]["prev_action_noise"] = 0.1
    noisy = trainer(recipe_from_dict(d, "pan"), lat_data, tmp_path / "pan")
    noisy.run(until=3)
    assert noisy.step == 3
    d["observation"] = {"latency": True}
    with pytest.raises(T.TrainError, match="prev_action_noise needs"):
        trainer(recipe_from_dict(d, "lpan"), lat_data, tmp_path / "lpan")


def test_recipe_observation_block_is_checked():
    for bad, msg in (({"latency": 1}, "must be true/false"), ({"lag": True}, "unknown key \"lag\""),
                     ([], "must be an object")):
        d = copy.deepcopy(TINY)
        d["observation"] = bad
        with pytest.raises(ConfigError, match=msg):
            recipe_from_dict(d, "r")
    assert recipe().terms == () and recipe_from_dict({**copy.deepcopy(TINY), "observation": {"prev_action": True, "latency": True}}).terms == ("latency", "prev_action")
