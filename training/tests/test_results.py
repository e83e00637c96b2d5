"""docs/results.md tooling: the Table-1 renderer and the trajectory plot."""
import json
from pathlib import Path

import pytest

from hdc_training import plot_tracking, results


def _eval(dir_: Path, label: str, split: str, env: str, succ: float, mpjpe: float) -> None:
    d = {"policy": label, "env": env, "motions": 4, "success_rate": succ, "mpjpe_g_mm": 2 * mpjpe,
         "mpjpe_mm": mpjpe, "acc_mm": 0.5, "vel_mm": 0.7, "tick_ms_p50": 0.25}
    (dir_ / f"{label}-{split}-{env}.json").write_text(json.dumps(d))


def test_table_has_ratios_to_reference(tmp_path: Path) -> None:
    _eval(tmp_path, "oracle", "val", "dr", 1.0, 10.0)
    _eval(tmp_path, "h1-full", "val", "dr", 0.75, 15.0)
    text = results.render(tmp_path, ["oracle", "h1-full"], ["val"], ["dr", "clean"], "oracle")
    row = next(line for line in text.splitlines() if line.startswith("| h1-full | dr"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[3] == "75.0%" and cells[5] == "15.0"
    assert cells[-2] == "0.75" and cells[-1] == "1.50"
    assert "| oracle | clean | not run |" in text


def test_summary_keeps_one_row_per_run(tmp_path: Path, capsys) -> None:
    _eval(tmp_path, "oracle", "val", "dr", 1.0, 10.0)
    d = json.loads((tmp_path / "oracle-val-dr.json").read_text())
    d.update(seed=3, per_motion=[{"name": "m"}])
    (tmp_path / "oracle-val-dr.json").write_text(json.dumps(d))
    out = tmp_path / "s.json"
    assert results.main(["--summary", str(tmp_path / "oracle-val-dr.json"), "--out", str(out)]) == 0
    rows = json.loads(out.read_text())["runs"]
    assert rows == [{"file": "oracle-val-dr.json", "policy": "oracle", "env": "dr", "seed": 3, "motions": 4,
                     "ticks": None, "success_rate": 1.0, "mpjpe_g_mm": 20.0, "mpjpe_mm": 10.0, "acc_mm": 0.5,
                     "vel_mm": 0.7, "tick_ms_p50": 0.25, "tick_ms_p99": None,
                     "denoiser_calls_per_tick": None}]
    (tmp_path / "bad.json").write_text('{"policy": "x"}')
    assert results.main(["--summary", str(tmp_path / "bad.json")]) == 2
    assert "bad.json" in capsys.readouterr().err


def test_bad_file_names_the_file(tmp_path: Path, capsys) -> None:
    (tmp_path / "oracle-val-dr.json").write_text('{"policy": "oracle"}')
    assert results.main(["--dir", str(tmp_path), "--policies", "oracle", "--splits", "val", "--envs", "dr"]) == 2
    err = capsys.readouterr().err
    assert "oracle-val-dr.json" in err and "success_rate" in err


def test_plot_reads_track_csv_and_rejects_unknown_joint(tmp_path: Path) -> None:
    csv = tmp_path / "t.csv"
    csv.write_text("t,q_a_joint,ref_a_joint\n0.0,0.1,0.0\n0.02,0.2,0.1\n0.04,0.3,0.2\n")
    out = tmp_path / "p.png"
    assert plot_tracking.main(["--trajectory", f"x={csv}", "--joints", "a_joint", "--out", str(out)]) == 0
    assert out.stat().st_size > 1000
    assert plot_tracking.main(["--trajectory", f"x={csv}", "--joints", "b_joint", "--out", str(out)]) == 2
    assert plot_tracking.main(["--trajectory", str(csv), "--out", str(out)]) == 2


def test_latency_bins(tmp_path: Path, capsys) -> None:
    per = [{"name": "a", "success": True, "frames": 500, "latency_ms": 35.0},
           {"name": "b", "success": False, "frames": 100, "latency_ms": 85.0},
           {"name": "c", "success": False, "frames": 300, "latency_ms": 80.0}]
    f = tmp_path / "h1-full-val-dr.json"
    f.write_text(json.dumps({"per_motion": per}))
    text = results.latency_table([f], bin_ms=20)
    assert "| h1-full-val-dr | 20–40 | 1 | 100.0% | 10.00 |" in text
    assert "| h1-full-val-dr | 80–100 | 2 | 0.0% | 4.00 |" in text
    old = tmp_path / "old.json"
    old.write_text(json.dumps({"per_motion": [{"name": "a", "success": True, "frames": 5}]}))
    assert results.main(["--by-latency", str(old)]) == 2
    assert "old.json" in capsys.readouterr().err
    assert results.main([]) == 2


def test_dr_falls_ranked(tmp_path: Path, capsys) -> None:
    # Falls exactly where joint 1's kp is weak: that value ranks first, latency does not matter.
    per = []
    for i in range(40):
        weak = i % 2 == 0
        per.append({"name": f"m{i}", "success": not weak, "frames": 100, "latency_ms": 30.0 + (i % 7) * 10,
                    "dr": {"friction_scale": 0.6 + 0.01 * i, "com_offset": [0.0, 0.0, 0.0],
                           "mass_scale": [1.0, 0.7 + 0.015 * ((i * 7) % 40)],
                           "kp_scale": [1.0, 0.8 if weak else 1.2], "kd_scale": [1.0, 1.0]}})
    f = tmp_path / "h1-full-val-dr.json"
    f.write_text(json.dumps({"per_motion": per}))
    text = results.dr_table([f], top=3)
    assert text.startswith("40 episodes, 20 falls (50.0%)")
    first = [line for line in text.splitlines() if line.startswith("| kp_scale")][0]
    assert first.startswith("| kp_scale[1] | -1.000 | 100.0% (20) | 0.0% (20) |")
    assert "| kp_scale[1] \\ latency_ms |" in text
    old = tmp_path / "old.json"
    old.write_text(json.dumps({"per_motion": [{"name": "a", "success": True, "frames": 5, "latency_ms": 30.0}]}))
    assert results.main(["--by-dr", str(old)]) == 2
    assert "old.json" in capsys.readouterr().err
    assert results.main(["--by-dr", str(f), "--by-latency", str(f)]) == 2
    assert "| friction_scale \\ latency_ms |" in results.dr_table([f], top=1, cross="friction_scale")
    assert results.main(["--by-dr", str(f), "--cross", "kp[1]"]) == 2
    assert "kp[1]" in capsys.readouterr().err


def test_seeds_table_means_over_seeds(tmp_path: Path, capsys) -> None:
    rows = []
    for label in ("hdc", "baseline-ddpm-replan-full"):
        for split in ("val", "val-art"):
            for seed, succ in ((1, 0.9), (2, 0.7)):
                rows.append({"file": f"{label}-{split}-dr-s{seed}.json", "success_rate": succ, "mpjpe_g_mm": 10.0 * seed,
                             "tick_ms_p50": 0.1, "tick_ms_p99": 0.3, "denoiser_calls_per_tick": 25.0})
    sm = tmp_path / "sm.json"
    sm.write_text(json.dumps({"format": "hdc-eval-summary-v1", "runs": rows}))
    assert results.main(["--seeds", str(sm), "--policies", "hdc,baseline-ddpm-replan-full", "--splits", "val,val-art",
                         "--envs", "dr"]) == 0
    text = capsys.readouterr().out
    row = next(line for line in text.splitlines() if line.startswith("| baseline-ddpm-replan-full |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    # val and val-art kept apart although one split name starts the other
    assert cells[1] == "80.0 ± 14.1 % / 15.0" and cells[2] == "80.0 ± 14.1 % / 15.0"
    assert cells[3] == "0.100 / 0.300" and cells[4] == "25.00"
    assert results.main(["--seeds", str(sm), "--policies", "mlp", "--splits", "val", "--envs", "dr"]) == 2
    assert "mlp" in capsys.readouterr().err
    (tmp_path / "bad.json").write_text(json.dumps({"runs": []}))
    assert results.main(["--seeds", str(tmp_path / "bad.json")]) == 2
