"""hdc_training.import_motions: PHC / OmniH2O pickles and LAFAN1 H1 CSVs into an hdc-motions-v1 folder."""
from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hdc_training import import_motions as im

TRAINING = Path(__file__).resolve().parents[1]
REPO = TRAINING.parent
NJ = 19


def clip_arrays(T: int, seed: int, walk: bool = True) -> dict:
    """A plausible clip: the root walks forward, yaws, joints swing inside their limits."""
    rng = np.random.default_rng(seed)
    robot = im.load_robot(im.DEFAULT_ROBOT)
    t = np.arange(T) / T
    pos = np.stack([0.5 * t if walk else 0 * t, 0.01 * np.sin(6 * t), 0.98 + 0.0 * t], axis=1)
    yaw = 0.3 * np.sin(2 * math.pi * t) + 0.1 * rng.random()
    quat = np.stack([0 * t, 0 * t, np.sin(yaw / 2), np.cos(yaw / 2)], axis=1)  # x y z w
    mid, half = (robot.lower + robot.upper) / 2, (robot.upper - robot.lower) / 2
    dof = mid + 0.5 * half * np.sin(2 * math.pi * t[:, None] * (1 + rng.random(NJ)) + rng.random(NJ))
    return {"root_trans_offset": pos, "root_rot": quat, "dof": dof}


def write_pickle(path: Path, lib: dict) -> Path:
    joblib = pytest.importorskip("joblib")
    joblib.dump(lib, path)
    return path


def write_csv(path: Path, d: dict) -> Path:
    a = np.concatenate([d["root_trans_offset"], d["root_rot"], d["dof"]], axis=1)
    path.write_text("".join(",".join(repr(float(v)) for v in row) + "\n" for row in a))
    return path


def read_csv(path: Path) -> np.ndarray:
    return np.array([[float(v) for v in line.split(",")] for line in path.read_text().splitlines()])


def run(args, capsys) -> tuple:
    rc = im.main([str(a) for a in args] + ["--quiet"])
    out = capsys.readouterr()
    return rc, out.err


def test_pickle_two_rates_round_trip(tmp_path, capsys):
    a, b = clip_arrays(31, 1), clip_arrays(150, 2)
    b["dof"] = b["dof"][:, :, None]  # (T, 19, 1), as some libraries store it
    a.update(fps=30, pose_aa=np.zeros((31, 24, 3)))  # other keys are ignored
    b.update(fps=np.int64(60))
    lib = write_pickle(tmp_path / "lib.pkl", {"walk/a b": a, "clip2": b})
    out = tmp_path / "out"
    rc, err = run([lib, "--out", out], capsys)
    assert rc == 0, err
    m = json.loads((out / "manifest.json").read_text())
    assert m["format"] == "hdc-motions-v1" and m["complete"] is True
    assert m["count"] == 2 and m["fps"] in (30.0, 60.0)
    assert sorted(os.listdir(out)) == ["clip2.csv", "manifest.json", "walk_a_b.csv"]
    by = {e["name"]: e for e in m["motions"]}
    assert by["walk_a_b"]["fps"] == 30 and by["walk_a_b"]["frames"] == 31
    assert by["clip2"]["fps"] == 60 and by["clip2"]["frames"] == 150
    assert by["walk_a_b"]["source_clip"] == "walk/a b" and by["walk_a_b"]["source"] == str(lib)
    assert math.isclose(by["walk_a_b"]["duration_s"], 1.0) and math.isclose(by["clip2"]["duration_s"], 149 / 60)
    assert math.isclose(m["total_seconds"], 1.0 + 149 / 60)
    for name, d in (("walk_a_b", a), ("clip2", b)):
        got = read_csv(out / f"{name}.csv")
        want = np.concatenate([d["root_trans_offset"], d["root_rot"], d["dof"].reshape(-1, NJ)], axis=1)
        assert got.shape == (want.shape[0], 26)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
        c = by[name]["checks"]
        assert c["root_frozen"] is False and math.isclose(c["root_travel_m"], 0.5 * (want.shape[0] - 1) / want.shape[0],
                                                          rel_tol=1e-2)
        assert c["max_limit_overshoot_rad"] == 0 and c["max_limit_overshoot_joint"] is None
        assert c["at_limit_fraction"] == {}
    assert m["rejected"] == []


def test_csv_folder_at_120_fps(tmp_path, capsys):
    src = tmp_path / "csv"
    src.mkdir()
    frozen = clip_arrays(60, 3, walk=False)
    frozen["root_trans_offset"][:] = [0.0, 0.0, 0.98]
    write_csv(src / "walk.csv", clip_arrays(240, 4))
    write_csv(src / "stand.csv", frozen)
    (src / "notes.txt").write_text("not a motion")
    out = tmp_path / "out"
    rc, err = run([src, "--out", out, "--fps", 120], capsys)
    assert rc == 0, err
    m = json.loads((out / "manifest.json").read_text())
    assert m["fps"] == 120 and m["count"] == 2
    by = {e["file"]: e for e in m["motions"]}
    assert set(by) == {"walk.csv", "stand.csv"}
    assert all(e["fps"] == 120 for e in m["motions"])
    assert math.isclose(by["walk.csv"]["duration_s"], 239 / 120)
    assert by["stand.csv"]["checks"]["root_frozen"] is True and by["stand.csv"]["checks"]["root_travel_m"] == 0
    assert by["walk.csv"]["checks"]["root_frozen"] is False
    np.testing.assert_allclose(read_csv(out / "walk.csv"), read_csv(src / "walk.csv"), rtol=0, atol=1e-12)
    # 17 significant digits: positions and joints parse back to the same doubles (the quaternion
    # is normalised, which may change its last bits).
    keep = np.r_[0:3, 7:26]
    assert np.array_equal(read_csv(out / "walk.csv")[:, keep], read_csv(src / "walk.csv")[:, keep])


def test_quaternion_normalised_within_tolerance_and_small_overshoot_recorded(tmp_path, capsys):
    d = clip_arrays(30, 5)
    d["root_rot"][3] *= 1.0005
    robot = im.load_robot(im.DEFAULT_ROBOT)
    knee = robot.joints.index("left_knee_joint")
    d["dof"][7, knee] = robot.upper[knee] + 0.2
    out = tmp_path / "out"
    rc, err = run([write_csv(tmp_path / "m.csv", d), "--out", out], capsys)
    assert rc == 0, err
    got = read_csv(out / "m.csv")
    assert np.allclose(np.linalg.norm(got[:, 3:7], axis=1), 1, atol=1e-15, rtol=0)
    c = json.loads((out / "manifest.json").read_text())["motions"][0]["checks"]
    assert math.isclose(c["max_limit_overshoot_rad"], 0.2, abs_tol=1e-12)
    assert c["max_limit_overshoot_joint"] == "left_knee_joint" and c["max_limit_overshoot_frame"] == 8
    assert c["frames_beyond_limits"] == 1 and math.isclose(c["max_quat_norm_error"], 5e-4, rel_tol=1e-6)
    assert c["at_limit_fraction"] == {"left_knee_joint": 1 / 30}


def bad_lib(tmp_path, **change) -> Path:
    d = clip_arrays(40, 6)
    d["fps"] = 30
    for k, f in change.items():
        d[k] = f(d[k])
    return write_pickle(tmp_path / "bad.pkl", {"good": dict(clip_arrays(40, 7), fps=30), "broken": d})


def set_at(a: np.ndarray, idx, v) -> np.ndarray:
    a = a.copy()
    a[idx] = v
    return a


@pytest.mark.parametrize("change, words", [
    (dict(dof=lambda a: set_at(a, (11, 3), np.nan)), ["clip 'broken'", "frame 12", "left_knee_joint", "non-finite"]),
    (dict(root_rot=lambda a: set_at(a, 4, [0, 0, 0.5, 0.5])), ["clip 'broken'", "frame 5", "quaternion norm 0.707"]),
    (dict(root_rot=lambda a: set_at(a, 0, [0, 0, 0, 0])), ["clip 'broken'", "frame 1", "quaternion norm 0"]),
    (dict(dof=lambda a: a[:, :18]), ["clip 'broken'", "'dof' has shape (40, 18)", "(T, 19) or (T, 19, 1)"]),
    (dict(dof=lambda a: np.zeros((40, 19, 3))), ["clip 'broken'", "'dof' has shape (40, 19, 3)"]),
    (dict(dof=lambda a: set_at(a, (20, 10), 2.35 + 0.6)), ["clip 'broken'", "frame 21", "torso_joint",
                                                           "beyond its limit [-2.35, 2.35]"]),
    (dict(dof=lambda a: set_at(a, (2, 0), 7.0)), ["frame 3", "left_hip_yaw_joint", "outside [-2π, 2π]"]),
    (dict(root_trans_offset=lambda a: set_at(a, (9, 1), 1500.0)), ["frame 10", "root_y", "1500"]),
    (dict(root_trans_offset=lambda a: a[:2], root_rot=lambda a: a[:2], dof=lambda a: a[:2]),
     ["clip 'broken'", "shorter than 0.1 s"]),
    (dict(root_rot=lambda a: a[:39]), ["frame counts differ"]),
    (dict(fps=lambda f: 0.5), ["fps 0.5 is outside [1, 10000]"]),
])
def test_bad_clip_is_an_error_and_nothing_is_written(tmp_path, capsys, change, words):
    lib = bad_lib(tmp_path, **change)
    out = tmp_path / "out"
    rc, err = run([lib, "--out", out], capsys)
    assert rc == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("import_motions: ") and str(lib) in lines[0], err
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert not out.exists()


def test_skip_bad_writes_the_good_and_lists_the_bad(tmp_path, capsys):
    lib = bad_lib(tmp_path, dof=lambda a: set_at(a, (11, 3), np.inf))
    csv = write_csv(tmp_path / "fine.csv", clip_arrays(45, 8))
    broken_csv = tmp_path / "broken.csv"
    broken_csv.write_text("1,2,3\n")
    out = tmp_path / "out"
    rc, err = run([lib, csv, broken_csv, "--out", out, "--skip-bad"], capsys)
    assert rc == 0, err
    m = json.loads((out / "manifest.json").read_text())
    assert [e["file"] for e in m["motions"]] == ["good.csv", "fine.csv"]
    assert sorted(os.listdir(out)) == ["fine.csv", "good.csv", "manifest.json"]
    rej = {(r["source"], r.get("clip")): r["reason"] for r in m["rejected"]}
    assert "frame 12" in rej[(str(lib), "broken")] and "non-finite" in rej[(str(lib), "broken")]
    assert "line 1: 3 columns, expected 26" in rej[(str(broken_csv), None)]


def test_csv_errors_name_file_line_and_column(tmp_path, capsys):
    d = clip_arrays(30, 9)
    p = write_csv(tmp_path / "m.csv", d)
    lines = p.read_text().splitlines()
    lines[4] = lines[4].replace(",", ",x", 1)
    p.write_text("\n".join(lines) + "\n")
    rc, err = run([p, "--out", tmp_path / "o"], capsys)
    assert rc == 1 and f"{p}: line 5, column 2 (root_y): 'x" in err
    # A blank line is skipped (like the C++ reader); the frame and its line are both named.
    lines = write_csv(p, d).read_text().splitlines()
    lines.insert(0, "")
    f = lines[6].split(",")
    f[7 + 18] = "nan"
    lines[6] = ",".join(f)
    p.write_text("\n".join(lines) + "\n")
    rc, err = run([p, "--out", tmp_path / "o"], capsys)
    assert rc == 1 and "clip 'm': frame 6 (line 7): column 26 (right_elbow_joint): non-finite" in err, err


def test_output_folder_rules(tmp_path, capsys):
    lib = write_pickle(tmp_path / "lib.pkl", {"a": dict(clip_arrays(30, 10), fps=30)})
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.txt").write_text("keep")
    rc, err = run([lib, "--out", out], capsys)
    assert rc == 1 and "is not empty ('mine.txt')" in err and "--overwrite" in err
    rc, err = run([lib, "--out", out, "--overwrite"], capsys)
    assert rc == 1 and "no manifest.json" in err
    assert (out / "mine.txt").read_text() == "keep"
    (out / "mine.txt").unlink()
    assert run([lib, "--out", out], capsys)[0] == 0
    # Not empty now: refused without --overwrite, replaced with it (the old files go).
    rc, err = run([lib, "--out", out], capsys)
    assert rc == 1 and "is not empty" in err
    lib2 = write_pickle(tmp_path / "lib2.pkl", {"b": dict(clip_arrays(30, 11), fps=50)})
    assert run([lib2, "--out", out, "--overwrite"], capsys)[0] == 0
    assert sorted(os.listdir(out)) == ["b.csv", "manifest.json"]
    # A file its manifest does not list is foreign: refused, nothing removed.
    (out / "stray.csv").write_text("")
    rc, err = run([lib, "--out", out, "--overwrite"], capsys)
    assert rc == 1 and "'stray.csv', not listed in its manifest.json" in err
    assert sorted(os.listdir(out)) == ["b.csv", "manifest.json", "stray.csv"]
    # A failed import leaves an earlier output as it was.
    (out / "stray.csv").unlink()
    bad = write_pickle(tmp_path / "bad.pkl", {"c": dict(clip_arrays(30, 12), fps=30, dof=np.zeros((30, 20)))})
    assert run([bad, "--out", out, "--overwrite"], capsys)[0] == 1
    assert sorted(os.listdir(out)) == ["b.csv", "manifest.json"]
    assert json.loads((out / "manifest.json").read_text())["motions"][0]["fps"] == 50


def test_names_sanitized_and_unique():
    assert im.unique_names(["a b", "a_b", "A_B", ".hidden", "x/../y", "", "clip.csv"]) == \
        ["a_b", "a_b_2", "A_B_3", "hidden", "x_.._y", "motion", "clip"]


def test_usage_errors_exit_2(tmp_path, capsys):
    p = write_csv(tmp_path / "m.csv", clip_arrays(30, 13))
    for args in ([p], [p, "--out", tmp_path / "o", "--fps", "0"], [p, "--out", tmp_path / "o", "--fps", "abc"],
                 [p, "--out", tmp_path / "o", "--limit-tolerance", "-1"]):
        with pytest.raises(SystemExit) as e:
            im.main([str(a) for a in args])
        assert e.value.code == 2
    other = tmp_path / "m.txt"
    shutil.copy(p, other)
    rc, err = run([other, "--out", tmp_path / "o"], capsys)
    assert rc == 2 and "unknown kind" in err
    rc, err = run([other, "--out", tmp_path / "o", "--format", "csv"], capsys)
    assert rc == 0, err


def test_runs_as_a_module(tmp_path):
    p = write_csv(tmp_path / "m.csv", clip_arrays(30, 14))
    r = subprocess.run([sys.executable, "-m", "hdc_training.import_motions", str(p), "--out", str(tmp_path / "o")],
                       cwd=TRAINING, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "wrote 1 motions" in r.stdout



def test_torch_tensors_and_missing_fps(tmp_path, capsys):
    torch = pytest.importorskip("torch")
    d = clip_arrays(30, 15)
    t = {k: torch.from_numpy(v) for k, v in d.items()}
    lib = write_pickle(tmp_path / "t.pkl", {"a": dict(t, fps=torch.tensor(30.0))})
    rc, err = run([lib, "--out", tmp_path / "o"], capsys)
    assert rc == 0, err
    np.testing.assert_allclose(read_csv(tmp_path / "o" / "a.csv")[:, 7:], d["dof"], rtol=0, atol=1e-12)
    lib = write_pickle(tmp_path / "n.pkl", {"a": d})  # no "fps": --fps or an error
    rc, err = run([lib, "--out", tmp_path / "o2"], capsys)
    assert rc == 1 and "no 'fps' (give --fps" in err
    assert run([lib, "--out", tmp_path / "o2", "--fps", 50], capsys)[0] == 0
    assert json.loads((tmp_path / "o2" / "manifest.json").read_text())["motions"][0]["fps"] == 50


def test_skip_bad_with_no_good_clip_is_an_error(tmp_path, capsys):
    d = dict(clip_arrays(30, 16), fps=30, pose_aa=np.zeros((30, 24, 3)))
    del d["dof"]
    lib = write_pickle(tmp_path / "aa.pkl", {"smpl": d})
    rc, err = run([lib, "--out", tmp_path / "o", "--skip-bad"], capsys)
    assert rc == 1 and "no clip passed the checks (1 rejected" in err and "only 'pose_aa'" in err
    assert not (tmp_path / "o").exists()
