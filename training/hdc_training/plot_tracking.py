"""Tracked vs reference joint trajectories of one motion (like Figure 3 of the HDC paper).

    /usr/bin/python3 -m hdc_training.plot_tracking --trajectory LABEL=F.csv [--trajectory ...]
        [--joints left_knee_joint,left_shoulder_pitch_joint,...] --out F.png

Each CSV is `hdc-track --trajectory` output (t, q_<joint>..., ref_<joint>...); the reference is
taken from the first file. One panel per joint.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import numpy as np

DEFAULT_JOINTS = ("left_hip_pitch_joint", "left_knee_joint", "torso_joint",
                  "left_shoulder_pitch_joint", "right_shoulder_roll_joint", "right_elbow_joint")


def read(path: Path) -> Dict[str, np.ndarray]:
    with open(path) as f:
        header = f.readline().strip().split(",")
    if not header or header[0] != "t":
        raise ValueError(f"{path}: line 1 is not an hdc-track --trajectory header")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.shape[1] != len(header):
        raise ValueError(f"{path}: {data.shape[1]} columns, header names {len(header)}")
    return {name: data[:, i] for i, name in enumerate(header)}


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="hdc_training.plot_tracking", description=__doc__.split("\n\n")[0])
    ap.add_argument("--trajectory", action="append", required=True, help="LABEL=FILE.csv (repeatable)")
    ap.add_argument("--joints", default=",".join(DEFAULT_JOINTS))
    ap.add_argument("--title", default="")
    ap.add_argument("--out", required=True, type=Path)
    a = ap.parse_args(argv)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    try:
        runs: List[tuple] = []
        for spec in a.trajectory:
            label, sep, file = spec.partition("=")
            if not sep:
                raise ValueError(f"--trajectory '{spec}': expected LABEL=FILE.csv")
            runs.append((label, read(Path(file))))
        joints = a.joints.split(",")
        for label, cols in runs:
            for j in joints:
                if f"q_{j}" not in cols:
                    raise ValueError(f"trajectory '{label}': no joint '{j}'")
    except (OSError, ValueError) as e:
        print(f"hdc-plot: error: {e}", file=sys.stderr)
        return 2
    fig, axes = plt.subplots(len(joints), 1, figsize=(10, 1.8 * len(joints)), sharex=True)
    axes = np.atleast_1d(axes)
    ref = runs[0][1]
    for ax, j in zip(axes, joints):
        ax.plot(ref["t"], ref[f"ref_{j}"], color="k", lw=2.0, label="reference")
        for label, cols in runs:
            ax.plot(cols["t"], cols[f"q_{j}"], lw=1.0, label=label)
        ax.set_ylabel(j.replace("_joint", ""), fontsize=8)
    axes[-1].set_xlabel("time [s]")
    axes[0].legend(loc="upper right", fontsize=8, ncol=len(runs) + 1)
    if a.title:
        axes[0].set_title(a.title)
    fig.tight_layout()
    a.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(a.out, dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main())
