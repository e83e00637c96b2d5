"""The plotting modules write a PNG of the documented size from a small input, and refuse bad
input with one line naming the file."""
import json
import struct
from pathlib import Path

import pytest

pytest.importorskip("matplotlib")

from hdc_training import plot_results, plot_training, plot_tracking  # noqa: E402


def png_size(path: Path):
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    return struct.unpack(">II", head[16:24])


def write_metrics(run: Path, steps=(50, 100, 150, 200)):
    run.mkdir(parents=True, exist_ok=True)
    with open(run / "metrics.jsonl", "w") as f:
        for s in steps:
            r = {"step": s, "loss": 1.0 / s, "lr": 1e-4}
            if s % 100 == 0:
                r["val_loss"] = 1.2 / s
            f.write(json.dumps(r) + "\n")


def test_training_curve(tmp_path):
    write_metrics(tmp_path / "run")
    assert plot_training.main(["--run", str(tmp_path / "run")]) == 0
    assert png_size(tmp_path / "run" / plot_training.FILE_NAME) == (800, 560)


def test_training_curve_refuses_bad_records(tmp_path, capsys):
    (tmp_path / "metrics.jsonl").write_text('{"step": 1, "loss": 0.5}\n{"lr": 1}\n')
    assert plot_training.main(["--run", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "metrics.jsonl:2" in err and err.count("\n") == 1
    assert plot_training.write_run_plot(tmp_path / "empty") is None  # nothing logged yet: no picture


def test_trainer_writes_the_curve(tmp_path):
    # What train.py calls at the end of a run.
    write_metrics(tmp_path)
    assert plot_training.write_run_plot(tmp_path, "t") == tmp_path / "training.png"
    assert png_size(tmp_path / "training.png") == (800, 560)


def eval_json(succ: float, mpjpe: float) -> dict:
    return {"success_rate": succ, "mpjpe_g_mm": mpjpe * 1.2, "mpjpe_mm": mpjpe, "acc_mm": 0.1, "vel_mm": 0.2,
            "tick_ms_p50": 0.1, "motions": 3}


def test_table1_chart(tmp_path):
    for i, p in enumerate(("oracle", "h1-full")):
        for e in ("clean", "dr"):
            (tmp_path / f"{p}-val-{e}.json").write_text(json.dumps(eval_json(1.0 - 0.1 * i, 2.0 + i)))
    out = tmp_path / "fig" / "t1.png"
    assert plot_results.main(["--dir", str(tmp_path), "--policies", "oracle,h1-full", "--splits", "val",
                              "--envs", "clean,dr", "--out", str(out)]) == 0
    assert png_size(out) == (900, 560)


def test_table1_chart_without_runs(tmp_path, capsys):
    assert plot_results.main(["--dir", str(tmp_path), "--out", str(tmp_path / "x.png")]) == 2
    assert str(tmp_path) in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()


def test_tracking_figure(tmp_path):
    joints = ("left_knee_joint", "torso_joint")
    lines = ["t," + ",".join(f"q_{j}" for j in joints) + "," + ",".join(f"ref_{j}" for j in joints)]
    lines += [f"{0.02 * k:.2f},{0.1 * k},{0.0},{0.1 * k + 0.01},{0.0}" for k in range(20)]
    (tmp_path / "a.csv").write_text("\n".join(lines) + "\n")
    out = tmp_path / "track.png"
    assert plot_tracking.main(["--trajectory", f"HDC={tmp_path / 'a.csv'}", "--joints", ",".join(joints),
                               "--out", str(out)]) == 0
    w, h = png_size(out)
    assert (w, h) == (1100, 396)


def test_plot_seeds_draws_mean_and_sd(tmp_path: Path) -> None:
    import json
    rows = [{"file": f"{p}-{s}-{e}-s{seed}.json", "success_rate": 0.5 + 0.1 * seed, "mpjpe_g_mm": 20.0}
            for p in ("h1-full", "baseline-mlp-full") for s in ("val", "real-punch") for e in ("clean", "dr")
            for seed in (1, 2)]
    sm = tmp_path / "sm.json"
    sm.write_text(json.dumps({"format": "hdc-eval-summary-v1", "runs": rows}))
    out = tmp_path / "t2b.png"
    assert plot_results.main(["--seeds", str(sm), "--policies", "h1-full,baseline-mlp-full", "--splits", "val,real-punch",
                              "--envs", "clean,dr", "--names", "baseline-mlp-full=MLP", "--out", str(out)]) == 0
    assert out.stat().st_size > 10000
    assert plot_results.main(["--seeds", str(sm), "--policies", "nothing", "--splits", "val", "--envs", "dr",
                              "--out", str(out)]) == 2
