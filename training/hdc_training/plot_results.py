"""Table 1 of docs/results.md as a chart: success rate and E_mpjpe per policy and setting, one
column per split, from the same `hdc-eval --json` files (LABEL-SPLIT-ENV.json) hdc_training.results
reads. docs/figures/table1.png is

    cd training && /usr/bin/python3 -m hdc_training.plot_results --dir ../docs/results \\
        --out ../docs/figures/table1.png

With --seeds SUMMARY (an hdc_training.results --summary file of LABEL-SPLIT-ENV-sSEED.json runs)
it draws success mean ± sd over the seeds and the mean E_g-mpjpe instead (Table 2b,
docs/figures/table2b.png).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

from .results import _mean_sd, load, seed_groups

# Display names of the shipped policies (docs/results.md's wording); others keep their label.
NAMES = {"oracle": "oracle", "h1-3point": "HDC-3point", "h1-full": "HDC-full"}


def collect(dir_: Path, policies: List[str], splits: List[str], envs: List[str]) -> Dict[Tuple[str, str, str], dict]:
    """{(policy, split, env): run} for the files that exist; ValueError if none does."""
    runs = {}
    for p in policies:
        for s in splits:
            for e in envs:
                d = load(dir_, p, s, e)
                if d is not None:
                    runs[(p, s, e)] = d
    if not runs:
        raise ValueError(f"{dir_}: no LABEL-SPLIT-ENV.json for {','.join(policies)} x {','.join(splits)} x {','.join(envs)}")
    return runs


def plot(runs: Dict[Tuple[str, str, str], dict], policies: List[str], splits: List[str], envs: List[str],
         out: Path, title: str = "") -> None:
    """2 rows (Succ %, E_mpjpe mm) x one column per split; grouped bars, 900 x 560 px."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, axes = plt.subplots(2, len(splits), figsize=(9, 5.6), dpi=100, squeeze=False, sharey="row")
    x = np.arange(len(envs))
    width = 0.8 / len(policies)
    metrics = (("success_rate", 100.0, "Succ [%]"), ("mpjpe_mm", 1.0, "E_mpjpe [mm]"))
    for col, split in enumerate(splits):
        for row, (key, scale, label) in enumerate(metrics):
            ax = axes[row][col]
            for i, p in enumerate(policies):
                vals = [runs[(p, split, e)][key] for e in envs if (p, split, e) in runs]
                xs = [x[j] for j, e in enumerate(envs) if (p, split, e) in runs]
                vals = [np.nan if v is None else scale * v for v in vals]
                bars = ax.bar(np.array(xs) + (i - (len(policies) - 1) / 2) * width, vals, width,
                              label=NAMES.get(p, p), color=f"C{i}")
                fmt = "{:.0f}" if key == "success_rate" else "{:.1f}"
                ax.bar_label(bars, labels=[fmt.format(v) for v in vals], fontsize=6, padding=1)
            ax.set_xticks(x, envs if row == 1 else [""] * len(envs))
            ax.grid(True, axis="y", alpha=0.3)
            if col == 0:
                ax.set_ylabel(label)
            if row == 0:
                ax.set_title(f"{split} ({next((d['motions'] for (p, s, e), d in runs.items() if s == split), 0)} motions)",
                             fontsize=10)
                ax.set_ylim(0, 112)
            else:
                ax.set_yscale("log")
                top = max((scale * d[key] for (p, s, e), d in runs.items() if d[key]), default=10.0)
                ax.set_ylim(0.5, 2.5 * top)
    axes[1][0].legend(fontsize=8, loc="upper left")
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)


def plot_seeds(summary_: dict, policies: List[str], splits: List[str], envs: List[str], out: Path,
               title: str = "", names: Optional[Dict[str, str]] = None) -> None:
    """2 rows (Succ % mean ± sd over seeds, E_g-mpjpe mm mean) x one column per split; grouped bars."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    g = seed_groups(summary_, splits)
    if not any((p, s, e) in g for p in policies for s in splits for e in envs):
        raise ValueError(f"no runs of {','.join(policies)} x {','.join(splits)} x {','.join(envs)} in the summary")
    names = names or {}
    fig, axes = plt.subplots(2, len(splits), figsize=(10, 5.6), dpi=100, squeeze=False, sharey="row")
    x = np.arange(len(envs))
    width = 0.8 / len(policies)
    for col, split in enumerate(splits):
        for i, p in enumerate(policies):
            xs = x + (i - (len(policies) - 1) / 2) * width
            succ = [_mean_sd([100.0 * r["success_rate"] for r in g[(p, split, e)]]) if (p, split, e) in g
                    else (np.nan, 0.0) for e in envs]
            eg = []
            for e in envs:
                v = [r["mpjpe_g_mm"] for r in g.get((p, split, e), []) if r["mpjpe_g_mm"] is not None]
                eg.append(sum(v) / len(v) if v else np.nan)
            bars = axes[0][col].bar(xs, [m for m, _ in succ], width, yerr=[sd for _, sd in succ], capsize=2,
                                    label=names.get(p, p), color=f"C{i}")
            axes[0][col].bar_label(bars, labels=[f"{m:.0f}" for m, _ in succ], fontsize=6, padding=1)
            bars = axes[1][col].bar(xs, eg, width, color=f"C{i}")
            axes[1][col].bar_label(bars, labels=[f"{v:.0f}" for v in eg], fontsize=6, padding=1)
        for row in range(2):
            axes[row][col].set_xticks(x, envs if row == 1 else [""] * len(envs))
            axes[row][col].grid(True, axis="y", alpha=0.3)
        axes[0][col].set_title(split, fontsize=10)
        axes[0][col].set_ylim(0, 115)
    top = max((r["mpjpe_g_mm"] for rows in g.values() for r in rows if r["mpjpe_g_mm"] is not None), default=10.0)
    axes[1][0].set_ylim(0, 1.15 * top)
    axes[0][0].set_ylabel("Succ [%], mean ± sd")
    axes[1][0].set_ylabel("E_g-mpjpe [mm]")
    axes[1][0].legend(*axes[0][0].get_legend_handles_labels(), fontsize=6, loc="upper left", ncol=2)
    if title:
        fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="hdc_training.plot_results", description=__doc__.split("\n\n")[0])
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--dir", type=Path, help="folder of LABEL-SPLIT-ENV.json (hdc-eval --json)")
    src.add_argument("--seeds", type=Path, metavar="SUMMARY", help="an hdc_training.results --summary file of "
                     "LABEL-SPLIT-ENV-sSEED.json runs: mean ± sd over the seeds")
    ap.add_argument("--names", default="", help="display names, LABEL=NAME,... (default: the shipped models' names)")
    ap.add_argument("--policies", default="oracle,h1-3point,h1-full")
    ap.add_argument("--splits", default="val,holdout")
    ap.add_argument("--envs", default="clean,dr,dr_noise")
    ap.add_argument("--title", default="Table 1: tracking in MuJoCo (evaluation seed 1)")
    ap.add_argument("--out", required=True, type=Path)
    a = ap.parse_args(argv)
    policies, splits, envs = a.policies.split(","), a.splits.split(","), a.envs.split(",")
    names = dict(NAMES)
    for kv in filter(None, a.names.split(",")):
        if "=" not in kv:
            print(f"hdc-plot-results: error: --names wants LABEL=NAME, got '{kv}'", file=sys.stderr)
            return 2
        k, v = kv.split("=", 1)
        names[k] = v
    if a.seeds:
        try:
            import json
            plot_seeds(json.loads(a.seeds.read_text()), policies, splits, envs, a.out, a.title, names)
        except (OSError, ValueError) as e:
            print(f"hdc-plot-results: error: {a.seeds}: {e}", file=sys.stderr)
            return 2
        print(a.out)
        return 0
    try:
        runs = collect(a.dir, policies, splits, envs)
    except ValueError as e:
        print(f"hdc-plot-results: error: {e}", file=sys.stderr)
        return 2
    plot(runs, policies, splits, envs, a.out, a.title)
    print(a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
