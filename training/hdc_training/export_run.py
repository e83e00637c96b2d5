"""Export a training run to a deployable .safetensors model (docs/design.md tensor names and hdc.config).

    /usr/bin/python3 -m hdc_training.export_run --run runs/h1-3point --out runs/h1-3point.safetensors
    /usr/bin/python3 -m hdc_training.export_run --from-file weights/h1-full.safetensors --dtype int8 --out /tmp/h1-full-int8.safetensors

The second form converts a model file to another dtype with its metadata unchanged (here the
shipped float model to INT8 weight-only, docs/design.md).

The run's network decides the file: a DiT run gives a DiT file with the recipe's "inference"
block, an MLP run (model.kind "mlp") an MLP file (no schedule, inference {}). --sampler /
--steps / --execute / --sampling override the DiT's inference block, so one DDPM run gives
several files from the same weights (issue 29, docs/training.md "Baselines"):

    ... export_run --run runs/ddpm --out ddpm-chunk.safetensors                          (the recipe's: ddpm 25, execute 4)
    ... export_run --run runs/ddpm --out ddpm-replan.safetensors --execute 1              (re-plan every tick)
    ... export_run --run runs/ddpm --out ddim5.safetensors --sampler ddim --steps 5       (DDIM, 5 calls per plan)

Uses the EMA weights of best.pt (lowest validation loss; last.pt if the run has no best.pt).
The "observation" block (goal, joint names, body names, IMU body), "robot" and "control_hz"
come from the robot spec (robots/h1/h1.json) and the run, and are checked against the model's
dimensions: obs_dim must be the library's layout for the robot's joints, the J bodies of the goal
set and the optional terms (observation_layout.py; 44 + 9·J for the H1 without them).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Optional, Sequence

import torch

from .config import terms_of
from . import observation_layout as layout
from .export import DTYPES, SAMPLERS, SAMPLINGS, convert_file, export_safetensors, load_safetensors
from .mlp import MLP
from .model import DiT
from .train import TrainError, load_checkpoint, model_from_checkpoint

REPO_ROOT = Path(__file__).resolve().parents[2]
DEFAULT_ROBOT = REPO_ROOT / "robots" / "h1" / "h1.json"


def observation_block(robot_spec: str | Path, goal: str, obs_dim: int, action_dim: int,
                      terms: Sequence[str] = ()) -> dict:
    """hdc.config "observation", "robot" and "control_hz" from the robot spec, checked against the model.

    terms: the extra observation terms the model's frames end with (dataset.EXTRA_TERMS), each
    written as "observation.TERM": true.
    """
    p = Path(robot_spec)
    if not p.is_file():
        raise TrainError(f"{p}: robot spec missing (pass --robot)")
    try:
        spec = json.loads(p.read_text())
        joints = [j["name"] for j in spec["joints"]]
        bodies = list(spec["body_sets"][goal])
        imu, robot, control_dt = spec["imu_body"], spec["robot"], float(spec["control_dt"])
    except (json.JSONDecodeError, KeyError, TypeError) as e:
        raise TrainError(f"{p}: cannot read joints/body_sets.{goal}/imu_body/robot/control_dt ({e!r})") from None
    if len(joints) != action_dim:
        raise TrainError(f"{p}: {len(joints)} joints but the model has action_dim {action_dim}")
    want = layout.obs_dim(len(joints), len(bodies), terms)
    if obs_dim != want:
        with_terms = f" and the terms {list(terms)}" if terms else ""
        raise TrainError(f"{p}: goal {goal} has {len(bodies)} bodies{with_terms} -> obs_dim {want}, "
                         f"the model has {obs_dim}")
    obs = {"goal": goal, "joints": joints, "bodies": bodies, "imu_body": imu}
    for t in terms:
        obs[t] = True
    return {"observation": obs, "robot": robot, "control_hz": int(round(1.0 / control_dt))}


def inference_block(recipe_inference: dict, num_levels: int, action_horizon: int, sampler: Optional[str] = None,
                    steps: Optional[int] = None, execute: Optional[int] = None,
                    sampling: Optional[str] = None) -> dict:
    """A DiT file's "inference" block: the recipe's, with the given settings overriding it.

    sampler "ddpm" / "ddim": steps defaults to the recipe's (when it has this sampler) or N for
    ddpm, execute to the recipe's (a ddpm / ddim recipe) or T_a (execute the whole chunk);
    "streaming": the recipe's block when it is a streaming one, otherwise 1 call per tick and the
    zero primer. sampling: the recipe's unless given. The result is checked by the exporter."""
    inf = dict(recipe_inference)
    old = inf.get("sampler", "streaming")
    new = sampler or old
    if new not in SAMPLERS:
        raise TrainError(f"--sampler must be one of {', '.join(SAMPLERS)}, got {new!r}")
    if new == "streaming":
        if steps is not None or execute is not None:
            raise TrainError("--steps / --execute are settings of the ddpm / ddim samplers; the streaming sampler "
                             "runs N/T_a levels per tick (its evals_per_tick is the recipe's)")
        out = inf if old == "streaming" else {"evals_per_tick": 1, "primer": "zero"}
        out = {k: v for k, v in out.items() if k != "sampling"}
    else:
        if steps is None:
            steps = inf["steps"] if old == new else num_levels if new == "ddpm" else None
        if steps is None:
            raise TrainError(f"--sampler {new}: pass --steps (denoiser calls per plan, dividing N = {num_levels})")
        if execute is None:
            execute = inf["execute"] if old in ("ddpm", "ddim") else action_horizon
        out = {"sampler": new, "steps": steps, "execute": execute}
    if sampling is not None:
        out["sampling"] = sampling
    elif "sampling" in inf:
        out["sampling"] = inf["sampling"]
    return out


def export_run(run: str | Path, out: str | Path, ckpt: str = "best", robot_spec: str | Path = DEFAULT_ROBOT,
               use_ema: bool = True, dtype: str = "f32", check_observation: bool = True,
               sampling: Optional[str] = None, sampler: Optional[str] = None, steps: Optional[int] = None,
               execute: Optional[int] = None) -> dict:
    """sampling / sampler / steps / execute: override the recipe's inference block (inference_block;
    None: the recipe's). An MLP run takes none of them (its file has no inference settings)."""
    run = Path(run)
    if ckpt in ("best", "last"):
        path = run / f"{ckpt}.pt"
        if ckpt == "best" and not path.is_file():
            path = run / "last.pt"
    else:
        path = Path(ckpt)
    ck = load_checkpoint(path)
    model = model_from_checkpoint(ck, use_ema)
    c = model.config
    recipe = ck["recipe"]
    if check_observation:
        extra = observation_block(robot_spec, ck["goal"], c.obs_dim, c.action_dim,
                                  terms_of(recipe.get("observation", {})))
        if extra["control_hz"] != ck["control_hz"]:
            raise TrainError(f"{robot_spec}: control rate {extra['control_hz']} Hz, the training data was "
                             f"{ck['control_hz']} Hz")
    else:  # bare denoiser (synthetic data, tests): the runtime loads it without these blocks
        extra = {}
    extra["hdc.training"] = {"checkpoint": str(path), "step": ck["step"], "stage": ck["stage"], "goal": ck["goal"],
                             "data": ck["data"], "best_val_loss": ck["best_val"], "init": ck["init"],
                             "weights": "ema" if use_ema else "raw", "train": ck["train"]}
    out = Path(out)
    is_mlp = isinstance(model, MLP)
    if is_mlp:
        given = [n for n, v in (("--sampling", sampling), ("--sampler", sampler), ("--steps", steps),
                                ("--execute", execute)) if v is not None]
        if given:
            raise TrainError(f"{path}: an MLP run (model.kind \"mlp\") has no sampler; {', '.join(given)} "
                             "do not apply to it")
        schedule, inference = None, {}
    else:
        schedule = recipe["schedule"]
        inference = inference_block(recipe["inference"], schedule["num_levels"], c.action_horizon, sampler, steps,
                                    execute, sampling)
    out.parent.mkdir(parents=True, exist_ok=True)
    cfg = export_safetensors(model, str(out), schedule, inference, extra, dtype=DTYPES[dtype])
    # Read it back and compare outputs, so a broken file is caught here and not on the robot.
    back, _ = load_safetensors(str(out))
    if type(back) is not type(model):
        raise TrainError(f"{out}: reloads as a {type(back).__name__}, the run trained a {type(model).__name__}")
    g = torch.Generator().manual_seed(0)
    obs = torch.randn(2, c.obs_horizon, c.obs_dim, generator=g)
    with torch.no_grad():
        if is_mlp:
            err = (model(obs) - back(obs)).abs().max().item()
        else:
            noisy = torch.randn(2, c.action_horizon, c.action_dim, generator=g)
            levels = torch.randint(1, schedule["num_levels"] + 1, (2, c.action_horizon), generator=g)
            err = (model(obs, noisy, levels) - back(obs, noisy, levels)).abs().max().item()
    tol = 1e-6 if dtype == "f32" else 5e-2
    if err > tol:
        raise TrainError(f"{out}: reloaded model differs from the checkpoint by {err:.3g} (> {tol})")
    return cfg


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="hdc_training.export_run", description=__doc__.split("\n\n")[0])
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--run", help="run directory written by hdc_training.train")
    src.add_argument("--from-file", metavar="FILE", help="a model .safetensors to convert to --dtype (its metadata kept)")
    ap.add_argument("--out", required=True, help="output .safetensors (e.g. runs/h1-3point.safetensors; weights/ holds the shipped models)")
    ap.add_argument("--ckpt", default="best", help="best | last | a checkpoint path")
    ap.add_argument("--robot", default=str(DEFAULT_ROBOT), help="robot spec JSON (joint and body names)")
    ap.add_argument("--raw-weights", action="store_true", help="export the raw weights instead of the EMA")
    ap.add_argument("--dtype", choices=sorted(DTYPES), default="f32")
    ap.add_argument("--bare", action="store_true", help="omit observation/robot/control_hz (synthetic data)")
    ap.add_argument("--sampling", choices=SAMPLINGS, help="inference.sampling to write (default: the recipe's)")
    ap.add_argument("--sampler", choices=SAMPLERS,
                    help="inference.sampler to write (default: the recipe's), e.g. ddim for a DDPM run's weights")
    ap.add_argument("--steps", type=int, help="ddpm / ddim: denoiser calls per plan (ddpm: N; ddim: divides N)")
    ap.add_argument("--execute", type=int,
                    help="ddpm / ddim: actions executed per plan, 1..T_a (T_a: the chunk; 1: re-plan every tick)")
    a = ap.parse_args(argv)
    if a.from_file:
        if (a.ckpt != "best" or a.robot != str(DEFAULT_ROBOT) or a.raw_weights or a.bare or a.sampling
                or a.sampler or a.steps is not None or a.execute is not None):
            ap.error("--from-file takes only --out and --dtype (the file's weights and metadata are kept)")
        try:
            err = convert_file(a.from_file, a.out, a.dtype)
        except (ValueError, KeyError, OSError) as e:
            print(f"hdc-export: error: {e}", file=sys.stderr)
            return 2
        print(f"wrote {a.out} ({a.dtype}); outputs differ from {a.from_file} by at most {err:.3g} on random inputs")
        return 0
    try:
        cfg = export_run(a.run, a.out, a.ckpt, a.robot, not a.raw_weights, a.dtype, not a.bare, a.sampling,
                         a.sampler, a.steps, a.execute)
    except (TrainError, ValueError, OSError) as e:
        print(f"hdc-export: error: {e}", file=sys.stderr)
        return 2
    print(f"wrote {a.out}: {json.dumps(cfg['model'])} inference {json.dumps(cfg['inference'])}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
