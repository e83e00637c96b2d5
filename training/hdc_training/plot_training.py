"""Training curves of one run: the training loss, the EMA validation losses and the learning rate
against the step, from the run's metrics.jsonl. hdc_training.train writes RUN/training.png this
way at the end of every run; rerun it on a run folder at any time:

    /usr/bin/python3 -m hdc_training.plot_training --run runs/NAME [--out F.png]
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Dict, List, Optional, Sequence

FILE_NAME = "training.png"  # next to the run's metrics.jsonl
VAL_KEYS = ("val_loss", "val_loss_raw", "val_loss_stair")


def read_metrics(path: Path) -> List[Dict[str, float]]:
    """The records of a metrics.jsonl, each with at least step and loss."""
    rows = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            if not line.strip():
                continue
            try:
                r = json.loads(line)
            except json.JSONDecodeError as e:
                raise ValueError(f"{path}:{n}: not JSON ({e})") from e
            if not isinstance(r, dict) or "step" not in r or "loss" not in r:
                raise ValueError(f"{path}:{n}: a record without step and loss")
            rows.append(r)
    if not rows:
        raise ValueError(f"{path}: no records")
    return rows


def loss_label(run: Path) -> str:
    """The y label for the run's loss: the MLP baseline's is its next-action MSE (config.json's
    model.kind "mlp"), every DiT's the diffusion loss."""
    try:
        kind = json.loads((run / "config.json").read_text())["model"].get("kind", "dit")
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        kind = "dit"
    return "next-action MSE (normalized)" if kind == "mlp" else "diffusion loss"


def plot(rows: List[Dict[str, float]], out: Path, title: str = "", ylabel: str = "diffusion loss") -> None:
    """Two panels (loss, log scale; learning rate), 800 x 560 px."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, axl) = plt.subplots(2, 1, figsize=(8, 5.6), dpi=100, sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    steps = [r["step"] for r in rows]
    ax.plot(steps, [r["loss"] for r in rows], lw=1.0, label="train loss")
    for k in VAL_KEYS:
        pts = [(r["step"], r[k]) for r in rows if k in r]
        if pts:
            ax.plot(*zip(*pts), marker="o", ms=3, lw=1.2, label=k.replace("_", " "))
    ax.set_yscale("log")
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    if any("lr" in r for r in rows):
        axl.plot([r["step"] for r in rows if "lr" in r], [r["lr"] for r in rows if "lr" in r], color="gray", lw=1.0)
    axl.set_ylabel("lr")
    axl.set_xlabel("step")
    axl.grid(True, alpha=0.3)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)


def write_run_plot(run: Path, title: str = "") -> Optional[Path]:
    """RUN/training.png from RUN/metrics.jsonl; None (and a note on stderr) without matplotlib,
    which is optional for training, or when the run has logged nothing yet."""
    if not (run / "metrics.jsonl").is_file():
        return None
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        print(f"hdc-train: note: matplotlib is not installed, no {run / FILE_NAME}", file=sys.stderr)
        return None
    out = run / FILE_NAME
    plot(read_metrics(run / "metrics.jsonl"), out, title, loss_label(run))
    return out


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="hdc_training.plot_training", description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", required=True, type=Path, help="run folder (holds metrics.jsonl)")
    ap.add_argument("--out", type=Path, help=f"PNG to write (default RUN/{FILE_NAME})")
    ap.add_argument("--title", help="default: the run folder's name")
    a = ap.parse_args(argv)
    try:
        rows = read_metrics(a.run / "metrics.jsonl")
    except (OSError, ValueError) as e:
        print(f"hdc-plot-training: error: {e}", file=sys.stderr)
        return 2
    out = a.out or a.run / FILE_NAME
    plot(rows, out, a.title if a.title is not None else a.run.name, loss_label(a.run))
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
