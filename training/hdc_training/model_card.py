"""Write a model card (docs/models/NAME.md) from what the pipeline measured: the exported file,
its training runs (config.json, metrics.jsonl, checkpoints), the datasets' manifests, the
open-loop check (hdc_training.evaluate --json) and closed-loop results (hdc-eval --json).

    /usr/bin/python3 -m hdc_training.model_card --weights weights/h1-3point.safetensors \\
        --run runs/h1-3point-pre --run runs/h1-3point-post --open-loop runs/h1-3point-post/open_loop.json \\
        --eval results/hdc-3point-clean.json --eval results/hdc-3point-dr.json --notes notes.md \\
        [--figure "CAPTION=docs/figures/tracking-h1-3point.png"] --out docs/models/h1-3point.md

Every number in the card comes from one of those files; nothing is typed in by hand except the
--notes text (limits, observations).
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
from pathlib import Path
from typing import List, Optional, Sequence

from .config import terms_of
from .export import load_safetensors
from .model import num_params
from .train import TrainError


def _run_summary(run: Path, data_root: Path) -> dict:
    cfg_path, met_path = run / "config.json", run / "metrics.jsonl"
    if not cfg_path.is_file() or not met_path.is_file():
        raise TrainError(f"{run}: not a training run (config.json / metrics.jsonl missing)")
    cfg = json.loads(cfg_path.read_text())
    recs = [json.loads(l) for l in met_path.read_text().splitlines() if l.strip()]
    if not recs:
        raise TrainError(f"{met_path}: empty")
    # wall_s restarts with every invocation (--resume): add up each segment's last value
    wall, prev = 0.0, 0.0
    for r in recs:
        if r["wall_s"] < prev:
            wall += prev
        prev = r["wall_s"]
    wall += prev
    vals = [r for r in recs if "val_loss" in r]
    best = min(vals, key=lambda r: r["val_loss"]) if vals else None
    sources = cfg["data"] if isinstance(cfg["data"], list) else [cfg["data"]]
    # a run may read several folders, each with its own manifest; relative paths are the ones
    # hdc_training.train was given, so they resolve against the folder it ran in (data_root)
    manifests = {}
    for src in sources:
        mpath = _resolve(src, data_root) / "manifest.json"
        if mpath.is_file():
            manifests[src] = json.loads(mpath.read_text())
    shown = [_shown(src, data_root) for src in sources]
    init = cfg.get("init")
    return {"run": str(run), "cfg": cfg, "data": _data_label(shown), "sources": sources, "shown": dict(zip(sources, shown)),
            "init": _shown(init, data_root) if init else None, "last": recs[-1],
            "best": best, "wall_s": wall, "manifests": manifests, "cpu_s_per_step": recs[-1].get("cpu_s_per_step")}


def _resolve(path: str, data_root: Path) -> Path:
    """A path a training or evaluation run was given (relative to the folder it ran in)."""
    return Path(path) if Path(path).is_absolute() else data_root / path


def _shown(path: str, data_root: Path) -> str:
    """A path the training run was given, as the reader of the card finds it from here."""
    try:
        return str(_resolve(path, data_root).resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return path


def _collect_row(src: str, collect: dict) -> str:
    """One dataset's hdc-collect settings (manifest "collect") as a table row."""
    st, dr = collect.get("settings", {}), collect.get("dr_ranges", {})
    noise = st.get("action_noise_max_rad", 0.0)
    tau = st.get("action_noise_tau_s", 0.0)
    noise_txt = "none" if not noise else f"≤ {noise:g} rad" + (f", OU τ {tau:g} s" if tau else ", white")
    if st.get("executor"):  # hdc-collect --executor: a learned policy acted, the oracle labelled
        mix = st.get("executor_mix", 1.0)
        noise_txt += f"; `{st['executor']}` acting" + (f" at {mix:g}" if mix != 1.0 else "")
    dr_txt = "off" if not dr.get("enabled", st.get("domain_randomization")) else (
        f"latency {dr['latency_s'][0]:g}–{dr['latency_s'][1]:g} s, mass ×{dr['mass_scale'][0]:g}–{dr['mass_scale'][1]:g}, "
        f"friction {dr['friction'][0]:g}–{dr['friction'][1]:g}, gains ×{dr['gain_scale'][0]:g}–{dr['gain_scale'][1]:g}"
        if all(k in dr for k in ("latency_s", "mass_scale", "friction", "gain_scale")) else "on")
    pushes = f"{st.get('push_max_vel', dr.get('push_max_vel', 0)):g} m/s" if st.get("pushes") else "none"
    return (f"| `{_data_label(src)}` | {st.get('stage', '–')} | {len(st.get('motions', []))} | {collect.get('episodes_kept', '–')} "
            f"({collect.get('episodes_fallen', '–')} fell) | {collect.get('frames', '–')} | {noise_txt} | "
            f"{_fmt(st.get('obs_noise_level', 0.0))} | {dr_txt} | {pushes} | {st.get('seed', '–')} |")


def _data_label(data) -> str:
    """A run record's "data": one folder, or a list of folders read as one dataset."""
    return " + ".join(data) if isinstance(data, list) else str(data)


def _fmt(v, nd=4):
    return f"{v:.{nd}g}" if isinstance(v, float) else str(v)


def figure_lines(figures: Sequence[str], out: Path) -> List[str]:
    """The "Tracking" section: each CAPTION=FILE.png as a picture linked relative to the card, with
    its caption (how it was made) under it. ValueError for a missing '=' or file."""
    L: List[str] = []
    for spec in figures:
        caption, sep, file = spec.rpartition("=")  # a caption may hold "=" (a command line)
        if not sep or not caption:
            raise ValueError(f"--figure '{spec}': expected CAPTION=FILE.png")
        if not Path(file).is_file():
            raise ValueError(f"--figure: no file '{file}'")
        rel = os.path.relpath(Path(file).resolve(), out.resolve().parent)
        L += [f"![{Path(file).stem}]({rel})", "", caption, ""]
    return ["## Tracking", ""] + L if L else []


def network_lines(m: dict, hcfg: dict, n_params: int) -> List[str]:
    """The card's "network" and "schedule / inference" lines for the file's kind and sampler
    (a DiT with the streaming, ddpm or ddim sampler; the single-step MLP)."""
    if m.get("kind", "dit") == "mlp":
        return [f"- network: **MLP** (single step, docs/design.md \"Baselines\"), {m['n_layers']} hidden layer(s) of "
                f"{m['hidden_dim']}, ReLU, T_o {m['obs_horizon']}, obs_dim {m['obs_dim']} -> the next action; "
                f"{n_params:,} parameters (dropout {m.get('dropout', 0)} in training only)",
                "- schedule: none; inference: 1 network call per tick, no diffusion"]
    net = (f"- network: DiT d {m['d_model']}, {m['n_heads']} heads, {m['n_enc_layers']} + {m['n_dec_layers']} layers, "
           f"ffn {m['ffn_dim']}, T_o {m['obs_horizon']}, T_a {m['action_horizon']}, obs_dim {m['obs_dim']}, "
           f"prediction {m['prediction']}; {n_params:,} parameters")
    sch, inf = hcfg["schedule"], hcfg["inference"]
    sampling = inf.get("sampling", "stochastic")
    sampler = inf.get("sampler", "streaming")
    head = f"- schedule: N = {sch['num_levels']}, {sch['beta_schedule']}; inference: "
    if sampler == "streaming":
        return [net, head + f"streaming (HDC), {inf['evals_per_tick']} denoiser call(s) per tick, primer "
                f"{inf['primer']}, sampling **{sampling}**"]
    return [net, head + f"**{sampler.upper()}** full-sequence sampling, {inf['steps']} denoiser call(s) per plan, "
            f"{inf['execute']} of the {m['action_horizon']} actions executed per plan "
            f"({inf['steps'] / inf['execute']:.3g} calls per tick on average), sampling **{sampling}**"]


def write_card(weights: Path, runs: List[Path], out: Path, open_loop: Optional[Path] = None,
               evals: Sequence[Path] = (), notes: Optional[Path] = None, data_root: Optional[Path] = None,
               figures: Sequence[str] = ()) -> str:
    model, hcfg = load_safetensors(str(weights))
    blob = weights.read_bytes()
    L: List[str] = [f"# Model card: {weights.name}", ""]
    obs = hcfg.get("observation", {})
    m = hcfg["model"]
    L += [f"- file: `{weights}` ({len(blob) / 1e6:.2f} MB, sha256 `{hashlib.sha256(blob).hexdigest()[:16]}…`)",
          f"- robot: {hcfg.get('robot', '–')}, control rate {hcfg.get('control_hz', '–')} Hz, goal set "
          f"**{obs.get('goal', '–')}** ({len(obs.get('bodies', []))} bodies: {', '.join(obs.get('bodies', []))})",
          *network_lines(m, hcfg, num_params(model)),
          "- optional observation terms (docs/design.md): " + (", ".join(
              f"**{t}**" for t in terms_of(obs)) or "none") + (
              " — build observations with `hdc_obs_builder_create_for_model` and set the robot's measured "
              "latency (`hdc_obs_builder_set_latency`)" if "latency" in terms_of(obs) else ""), ""]
    L += ["## Data and training", "",
          "| stage | data | frames | episodes | hours | steps | batch | lr | wall time | CPU s/step | best val loss (EMA) | at step |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    root = data_root or Path.cwd()
    summaries = [_run_summary(r, root) for r in runs]
    for s in summaries:
        c, t = s["cfg"], s["cfg"]["train"]
        first = s["manifests"].get(s["sources"][0], {})
        hz = first.get("control_hz", hcfg.get("control_hz", 50)) or 50
        best = s["best"] or {}
        L.append(f"| {c['stage']} | `{s['data']}` | {c['frames']} | {c['episodes']} | {c['frames'] / hz / 3600:.2f} | "
                 f"{s['last']['step']} | {t['batch_size']} x {c['world_size']} | {t['lr']:g} | {s['wall_s'] / 60:.1f} min | "
                 f"{_fmt(s['cpu_s_per_step'], 3) if s['cpu_s_per_step'] else '–'} | {_fmt(best.get('val_loss', '–'))} | "
                 f"{best.get('step', '–')} |")
    L.append("")
    seen, rows = set(), []
    for s in summaries:
        for src in s["sources"]:
            collect = s["manifests"].get(src, {}).get("collect")
            if collect and src not in seen:
                seen.add(src)
                rows.append(_collect_row(s["shown"][src], collect))
    if rows:
        L += ["Datasets (each folder's manifest \"collect\": `hdc-collect` settings and counts):", "",
              "| dataset | stage | motions | episodes kept | frames | action noise | obs noise level | domain randomization | pushes | seed |",
              "|---|---|---|---|---|---|---|---|---|---|", *rows, ""]
    is_mlp = m.get("kind", "dit") == "mlp"
    modes = {s["cfg"]["train"].get("level_mode", "streaming") for s in summaries}
    if is_mlp:
        what = f"MSE on the normalized next action, dropout {m.get('dropout', 0)}"
    elif modes == {"sequence"}:
        what = f"one noise level per sample for the whole chunk (level_mode sequence), {m['prediction']} loss"
    else:
        what = f"per-action noise levels (linear share below, the rest independent), {m['prediction']} loss"
    L += [f"Recipe (docs/training.md): AdamW, warm-up + cosine LR, EMA weights, {what}. Per-stage settings:", ""]
    for s in summaries:
        t = s["cfg"]["train"]
        mode = t.get("level_mode", "streaming")
        keys = ("steps", "warmup_steps", "betas", "weight_decay", "ema_decay") + (
            () if is_mlp or mode != "streaming" else ("linear_fraction",)) + (
            ("level_mode",) if mode != "streaming" and not is_mlp else ()) + (
            "std_floor", "recompute_norm", "val_fraction", "seed")
        L.append(f"- {s['cfg']['stage']}: " + ", ".join(f"{k} {t[k]}" for k in keys)
                 + (f", init `{s['init']}`" if s["init"] else ""))
    L.append("")
    if open_loop is not None:
        ol = json.loads(Path(open_loop).read_text())
        ol_data = ol["data"] if isinstance(ol["data"], list) else [ol["data"]]
        L += ["## Open-loop check (hdc_training.evaluate)", "",
              f"{ol['frames']} ticks of {ol['episodes']} held-out episodes of "
              f"`{_data_label([_shown(d, root) for d in ol_data])}` replayed through the "
              f"streaming controller ({'stochastic' if ol['stochastic'] else 'deterministic'}): action RMSE "
              f"**{ol['action_rmse_rad']:.4f} rad**, against {ol['mean_action_rmse_rad']:.4f} rad for the mean action.", ""]
    if evals:
        L += ["## Closed loop (hdc-eval)", "",
              "| hdc-eval --json file | env | motions | Succ | E_g-mpjpe (mm) | E_mpjpe (mm) | E_acc (mm/frame²) | E_vel (mm/frame) | tick p50 (ms) |",
              "|---|---|---|---|---|---|---|---|---|"]
        for e in evals:  # the file name says which motion set (scripts/eval-matrix.sh: LABEL-SPLIT-ENV.json)
            r = json.loads(Path(e).read_text())
            L.append(f"| `{Path(e).name}` | {r['env']} | {r['motions']} | {100 * r['success_rate']:.1f} % | "
                     f"{r['mpjpe_g_mm']:.1f} | {r['mpjpe_mm']:.1f} | {r['acc_mm']:.2f} | {r['vel_mm']:.2f} | "
                     f"{r.get('tick_ms_p50', float('nan')):.3f} |")
        L.append("")
    else:
        L += ["## Closed loop", "", "No closed-loop results were given to this card (pass hdc-eval --json files).", ""]
    L += figure_lines(figures, out)
    L += ["## Limits and notes", ""]
    L += [Path(notes).read_text().rstrip(), ""] if notes is not None else \
         ["Trained and evaluated in simulation only (MuJoCo); see the tables above for what was measured.", ""]
    text = "\n".join(L)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    return text


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="hdc_training.model_card", description=__doc__.split("\n\n")[0])
    ap.add_argument("--weights", required=True)
    ap.add_argument("--run", action="append", required=True, help="training run dir(s), in stage order")
    ap.add_argument("--open-loop", help="hdc_training.evaluate --json output")
    ap.add_argument("--eval", action="append", default=[], help="hdc-eval --json output (repeatable)")
    ap.add_argument("--notes", help="markdown file for the 'Limits and notes' section")
    ap.add_argument("--data-root", help="folder the runs' relative --data paths resolve against (default: the current one)")
    ap.add_argument("--figure", action="append", default=[],
                    help="CAPTION=FILE.png for the 'Tracking' section (repeatable; the caption says how it was made)")
    ap.add_argument("--out", required=True)
    a = ap.parse_args(argv)
    try:
        write_card(Path(a.weights), [Path(r) for r in a.run], Path(a.out), Path(a.open_loop) if a.open_loop else None,
                   [Path(e) for e in a.eval], Path(a.notes) if a.notes else None,
                   Path(a.data_root) if a.data_root else None, a.figure)
    except (TrainError, ValueError, KeyError, OSError) as e:
        print(f"hdc-model-card: error: {e!r}" if isinstance(e, KeyError) else f"hdc-model-card: error: {e}",
              file=sys.stderr)
        return 2
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
