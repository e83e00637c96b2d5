"""Import retargeted motions into a validated motion folder (docs/motions.md, "Importing retargeted motions").

    cd training
    /usr/bin/python3 -m hdc_training.import_motions --out ../data/motions/lafan ~/lafan1_h1/ --fps 30
    /usr/bin/python3 -m hdc_training.import_motions --out ../data/motions/phc motion_lib.pkl

Inputs (one or more, kinds may be mixed):
  * LAFAN1 H1 CSV files, or folders of them (every *.csv inside, not recursive): no header,
    26 columns (pelvis x y z, quaternion x y z w, the 19 joints in URDF order) at --fps.
  * PHC / OmniH2O motion-library pickles (*.pkl, *.pickle, *.joblib, loaded with joblib):
    {clip_name: {"root_trans_offset": (T, 3), "root_rot": (T, 4) x y z w, "dof": (T, 19) or
    (T, 19, 1) in URDF order, "fps": number, ...}}; other keys are ignored. Loading a pickle
    runs code from it: import only files you trust.

Every clip is checked (shapes, finite values, unit quaternions, value ranges, the robot spec's
joint limits, length, fps) and written at its native rate in the same schema with 17
significant digits, with DIR/manifest.json ("hdc-motions-v1": what hdc-eval, hdc-soak and
hdc-collect read, and per motion its "fps" and "checks"). Without --skip-bad the first bad clip
stops the import (exit 1) before anything is written; usage errors exit 2.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

REPO_ROOT = Path(__file__).resolve().parents[2]
DEFAULT_ROBOT = REPO_ROOT / "robots" / "h1" / "h1.json"
FORMAT = "hdc-motions-v1"
PROG = "import_motions"

# The C++ reader's ranges (include/hdc/motion.h): it refuses a motion beyond them.
MAX_POSITION = 1e3                 # |root x, y, z| [m]
MAX_JOINT = 2 * math.pi            # |q| [rad]
MAX_SECONDS = 86400.0              # a clip's duration [s]
FPS_RANGE = (1.0, 10000.0)
QUAT_TOLERANCE = 1e-3              # |norm - 1| beyond this is an error; within it, normalised
MIN_FRAMES = 2
MIN_SECONDS = 0.1
FROZEN_ROOT_M = 0.01               # a root that never moves this far from frame 1 is "frozen"
AT_LIMIT_RAD = 1e-6                # a joint this close to (or beyond) a limit is "at" it (clamped)
PICKLE_SUFFIXES = (".pkl", ".pickle", ".joblib")
NAME_MAX = 120                     # characters of a file stem


class ImportFailure(Exception):
    """A clip or an input that cannot be imported; str() is the one-line reason."""


class UsageError(Exception):
    """A bad command line (exit 2)."""


@dataclass
class Robot:
    path: Path
    joints: List[str]
    lower: np.ndarray
    upper: np.ndarray

    @property
    def columns(self) -> List[str]:
        return ["root_x", "root_y", "root_z", "quat_x", "quat_y", "quat_z", "quat_w"] + self.joints


@dataclass
class Clip:
    """One motion as read: root position (T, 3), root quaternion (T, 4) x y z w, joints (T, J)."""
    name: str
    source: str
    fps: float
    root_pos: np.ndarray
    root_quat: np.ndarray
    q: np.ndarray
    source_clip: Optional[str] = None          # the key inside a pickle
    lines: Optional[List[int]] = None          # CSV: the file line of each frame (1-based)
    checks: Dict[str, Any] = field(default_factory=dict)

    def where(self, frame: Optional[int] = None) -> str:
        """'SOURCE: clip NAME[: frame F (line L)]' with a 0-based frame index given."""
        s = f"{self.source}: clip '{self.source_clip if self.source_clip is not None else self.name}'"
        if frame is not None:
            s += f": frame {frame + 1}"
            if self.lines is not None and self.lines[frame] != frame + 1:
                s += f" (line {self.lines[frame]})"
        return s


def load_robot(path: Path) -> Robot:
    """The joints (URDF order) and their limits from a robot spec (robots/h1/h1.json)."""
    try:
        spec = json.loads(Path(path).read_text())
        joints = spec["joints"]
        names = [str(j["name"]) for j in joints]
        lower = np.array([float(j["lower"]) for j in joints])
        upper = np.array([float(j["upper"]) for j in joints])
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise UsageError(f"--robot {path}: not a readable robot spec ({type(e).__name__}: {e})") from None
    if not names or not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper)) and np.all(lower <= upper)):
        raise UsageError(f"--robot {path}: no joints or bad limits")
    return Robot(Path(path), names, lower, upper)


# ---------------------------------------------------------------------------------------------
# Reading

_NUMBER = re.compile(r"^[ \t]*[+-]?(\d+\.?\d*([eE][+-]?\d+)?|\.\d+([eE][+-]?\d+)?|inf|infinity|nan)[ \t]*$",
                     re.IGNORECASE)


def read_csv_clip(path: Path, fps: float, robot: Robot) -> Clip:
    """A LAFAN1 H1 CSV (no header, 7 + J columns); blank lines are skipped like the C++ reader."""
    cols = len(robot.columns)
    rows: List[List[float]] = []
    lines: List[int] = []
    try:
        with open(path, "r", encoding="utf-8", errors="strict", newline="") as f:
            for line_no, text in enumerate(f, start=1):
                text = text.rstrip("\r\n")
                if not text.strip(" \t"):
                    continue
                fields = text.split(",")
                if len(fields) != cols:
                    raise ImportFailure(f"{path}: line {line_no}: {len(fields)} columns, expected {cols} "
                                        f"(x, y, z, qx, qy, qz, qw, {len(robot.joints)} joints)")
                row = []
                for c, s in enumerate(fields):
                    if not _NUMBER.match(s):
                        raise ImportFailure(f"{path}: line {line_no}, column {c + 1} ({robot.columns[c]}): "
                                            f"'{s[:40]}' is not a number")
                    row.append(float(s))
                rows.append(row)
                lines.append(line_no)
    except UnicodeDecodeError as e:
        raise ImportFailure(f"{path}: not a text file ({e.reason} at byte {e.start})") from None
    except OSError as e:
        raise ImportFailure(f"{path}: cannot read ({e.strerror or e})") from None
    a = np.array(rows, dtype=np.float64).reshape(-1, cols)
    return Clip(name=path.stem, source=str(path), fps=fps, root_pos=a[:, 0:3], root_quat=a[:, 3:7],
                q=a[:, 7:], lines=lines)


def _to_numpy(value: Any, what: str) -> np.ndarray:
    """A numpy array (float64) from a numpy array, a list or a torch tensor (torch only if importable)."""
    if type(value).__module__.split(".")[0] == "torch":
        try:
            import torch  # noqa: F401  (only to convert a tensor the pickle already holds)
        except ImportError:
            raise ImportFailure(f"{what} is a torch tensor but torch cannot be imported") from None
        if isinstance(value, torch.Tensor):
            value = value.detach().cpu().numpy()
    if not isinstance(value, (np.ndarray, np.generic, list, tuple)):
        raise ImportFailure(f"{what} is a {type(value).__name__}, not an array")
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ImportFailure(f"{what} is not a numeric array ({e})") from None


def read_pickle_clips(path: Path, robot: Robot, default_fps: Optional[float]) -> List[Clip]:
    """The clips of a PHC / OmniH2O motion library pickle (joblib)."""
    try:
        import joblib
    except ImportError:
        raise ImportFailure(f"{path}: reading a motion-library pickle needs joblib "
                            "(Debian: apt-get install python3-joblib)") from None
    try:
        lib = joblib.load(path)
    except (OSError, EOFError) as e:
        raise ImportFailure(f"{path}: cannot read ({e})") from None
    except Exception as e:  # any unpickling failure (bad file, a class that cannot be imported)
        raise ImportFailure(f"{path}: not a readable joblib pickle ({type(e).__name__}: {e})") from None
    if not isinstance(lib, dict):
        raise ImportFailure(f"{path}: a motion library is a dict {{clip name: {{...}}}}, "
                            f"this pickle holds a {type(lib).__name__}")
    if not lib:
        raise ImportFailure(f"{path}: the motion library holds no clips")
    nj = len(robot.joints)
    clips = []
    for key, d in lib.items():
        where = f"{path}: clip '{key}'"
        if not isinstance(d, dict):
            raise ImportFailure(f"{where}: a {type(d).__name__}, not a dict of arrays")
        missing = [k for k in ("root_trans_offset", "root_rot", "dof") if k not in d]
        if missing:
            extra = " (only 'pose_aa': SMPL axis-angle poses, not robot joints; retarget first)" \
                if "dof" in missing and "pose_aa" in d else ""
            raise ImportFailure(f"{where}: no {', '.join(repr(m) for m in missing)}{extra}")
        pos = _to_numpy(d["root_trans_offset"], f"{where}: 'root_trans_offset'")
        rot = _to_numpy(d["root_rot"], f"{where}: 'root_rot'")
        dof = _to_numpy(d["dof"], f"{where}: 'dof'")
        if dof.ndim == 3 and dof.shape[1:] == (nj, 1):
            dof = dof[:, :, 0]
        if dof.ndim != 2 or dof.shape[1] != nj:
            raise ImportFailure(f"{where}: 'dof' has shape {tuple(dof.shape)}, expected (T, {nj}) or (T, {nj}, 1) "
                                f"(the robot's {nj} joints in URDF order)")
        if pos.ndim != 2 or pos.shape[1] != 3:
            raise ImportFailure(f"{where}: 'root_trans_offset' has shape {tuple(pos.shape)}, expected (T, 3)")
        if rot.ndim != 2 or rot.shape[1] != 4:
            raise ImportFailure(f"{where}: 'root_rot' has shape {tuple(rot.shape)}, expected (T, 4) x y z w")
        if not (pos.shape[0] == rot.shape[0] == dof.shape[0]):
            raise ImportFailure(f"{where}: frame counts differ: root_trans_offset {pos.shape[0]}, "
                                f"root_rot {rot.shape[0]}, dof {dof.shape[0]}")
        if "fps" in d:
            rate = _to_numpy(d["fps"] if not isinstance(d["fps"], (int, float)) else [d["fps"]], f"{where}: 'fps'")
            if rate.size != 1:
                raise ImportFailure(f"{where}: 'fps' has shape {tuple(rate.shape)}, expected one number")
            fps = float(rate.reshape(()))
        elif default_fps is not None:
            fps = default_fps
        else:
            raise ImportFailure(f"{where}: no 'fps' (give --fps for clips without one)")
        clips.append(Clip(name=str(key), source=str(path), source_clip=str(key), fps=fps,
                          root_pos=pos, root_quat=rot, q=dof))
    return clips


# ---------------------------------------------------------------------------------------------
# Checks

def _first_bad(mask: np.ndarray) -> Tuple[int, int]:
    """(frame, column) of the first True of a (T, C) mask, in frame order."""
    f, c = np.argwhere(mask)[0]
    return int(f), int(c)


def validate(clip: Clip, robot: Robot, limit_tolerance: float) -> None:
    """Checks a clip (raises ImportFailure naming source, clip, frame and column), normalises its
    quaternions and fills clip.checks with what a user wants to know about it."""
    nj = len(robot.joints)
    T = clip.root_pos.shape[0]
    if clip.root_pos.shape != (T, 3) or clip.root_quat.shape != (T, 4) or clip.q.shape != (T, nj):
        raise ImportFailure(f"{clip.where()}: shapes {clip.root_pos.shape}, {clip.root_quat.shape}, {clip.q.shape}; "
                            f"expected ({T}, 3), ({T}, 4), ({T}, {nj})")
    if not (math.isfinite(clip.fps) and FPS_RANGE[0] <= clip.fps <= FPS_RANGE[1]):
        raise ImportFailure(f"{clip.where()}: fps {clip.fps:g} is outside [{FPS_RANGE[0]:g}, {FPS_RANGE[1]:g}]")
    if T < MIN_FRAMES:
        raise ImportFailure(f"{clip.where()}: {T} frame{'s' if T != 1 else ''}, a motion needs at least {MIN_FRAMES}")
    duration = (T - 1) / clip.fps
    if duration < MIN_SECONDS:
        raise ImportFailure(f"{clip.where()}: {duration:.4g} s long ({T} frames at {clip.fps:g} fps), "
                            f"shorter than {MIN_SECONDS} s")
    if duration > MAX_SECONDS:
        raise ImportFailure(f"{clip.where()}: {duration:.6g} s long, more than {MAX_SECONDS:g} s")
    cols = robot.columns
    a = np.concatenate([clip.root_pos, clip.root_quat, clip.q], axis=1)
    if not np.all(np.isfinite(a)):
        f, c = _first_bad(~np.isfinite(a))
        raise ImportFailure(f"{clip.where(f)}: column {c + 1} ({cols[c]}): non-finite value {a[f, c]}")
    if np.any(np.abs(clip.root_pos) > MAX_POSITION):
        f, c = _first_bad(np.abs(clip.root_pos) > MAX_POSITION)
        raise ImportFailure(f"{clip.where(f)}: column {c + 1} ({cols[c]}): root position {clip.root_pos[f, c]:.6g} m "
                            f"is outside [-{MAX_POSITION:g}, {MAX_POSITION:g}]")
    norm = np.linalg.norm(clip.root_quat, axis=1)
    bad = ~(np.abs(norm - 1.0) <= QUAT_TOLERANCE)
    if np.any(bad):
        f = int(np.argmax(bad))
        raise ImportFailure(f"{clip.where(f)}: columns 4-7 (quat x y z w): quaternion norm {norm[f]:.6g} is not 1 "
                            f"within {QUAT_TOLERANCE:g}")
    clip.root_quat = clip.root_quat / norm[:, None]
    if np.any(np.abs(clip.q) > MAX_JOINT):
        f, j = _first_bad(np.abs(clip.q) > MAX_JOINT)
        raise ImportFailure(f"{clip.where(f)}: column {j + 8} ({robot.joints[j]}): {clip.q[f, j]:.6g} rad is outside "
                            f"[-2π, 2π] (one turn either way)")
    over = np.maximum(robot.lower[None, :] - clip.q, clip.q - robot.upper[None, :])
    over = np.maximum(over, 0.0)
    if np.any(over > limit_tolerance):
        f, j = _first_bad(over > limit_tolerance)
        raise ImportFailure(f"{clip.where(f)}: column {j + 8} ({robot.joints[j]}): {clip.q[f, j]:.6g} rad is "
                            f"{over[f, j]:.3g} rad beyond its limit [{robot.lower[j]:g}, {robot.upper[j]:g}] "
                            f"(--limit-tolerance {limit_tolerance:g})")
    f_over, j_over = np.unravel_index(int(np.argmax(over)), over.shape)
    max_over = float(over[f_over, j_over])
    # Retargeting artifacts that are cheap to see without a simulator.
    step = np.linalg.norm(np.diff(clip.root_pos, axis=0), axis=1)
    disp = np.linalg.norm(clip.root_pos - clip.root_pos[0], axis=1)
    qd = np.abs(np.diff(clip.q, axis=0)) * clip.fps
    f_qd, j_qd = np.unravel_index(int(np.argmax(qd)), qd.shape)
    dots = np.sum(clip.root_quat[1:] * clip.root_quat[:-1], axis=1)
    at_limit = np.mean((clip.q >= robot.upper - AT_LIMIT_RAD) | (clip.q <= robot.lower + AT_LIMIT_RAD), axis=0)
    clip.checks = {
        "frames": int(T),
        "fps": float(clip.fps),
        "duration_s": float(duration),
        "root_travel_m": float(step.sum()),
        "root_max_displacement_m": float(disp.max()),
        "root_frozen": bool(disp.max() < FROZEN_ROOT_M),
        "root_height_m": [float(clip.root_pos[:, 2].min()), float(clip.root_pos[:, 2].max())],
        "max_root_speed_m_s": float(step.max() * clip.fps),
        "max_quat_norm_error": float(np.abs(norm - 1.0).max()),
        "quat_sign_flips": int(np.count_nonzero(dots < 0)),
        "max_joint_speed_rad_s": float(qd[f_qd, j_qd]),
        "max_joint_speed_joint": robot.joints[int(j_qd)],
        "max_limit_overshoot_rad": max_over,
        "max_limit_overshoot_joint": robot.joints[int(j_over)] if max_over > 0 else None,
        "max_limit_overshoot_frame": int(f_over) + 1 if max_over > 0 else None,
        "frames_beyond_limits": int(np.count_nonzero(np.any(over > 0, axis=1))),
        # Per joint the fraction of frames at (within 1e-6 rad) or beyond a limit: a retargeter
        # that clamps leaves a joint pinned there.
        "at_limit_fraction": {robot.joints[j]: float(at_limit[j]) for j in np.flatnonzero(at_limit > 0)},
    }


# ---------------------------------------------------------------------------------------------
# Names and output

def sanitize(name: str) -> str:
    """A file stem from a clip name: [A-Za-z0-9_.-] only, not starting with '.', not empty."""
    s = re.sub(r"[^A-Za-z0-9_.-]", "_", name)
    if s.lower().endswith(".csv"):
        s = s[:-4]
    s = s.lstrip(".")[:NAME_MAX] or "motion"
    return s


def unique_names(names: Sequence[str]) -> List[str]:
    """Sanitized, unique even on a case-insensitive file system (NAME, NAME_2, NAME_3 ...)."""
    taken: set = set()
    out = []
    for n in names:
        base = sanitize(n)
        cand, k = base, 1
        while cand.lower() in taken:
            k += 1
            cand = f"{base}_{k}"
        taken.add(cand.lower())
        out.append(cand)
    return out


def format_csv(clip: Clip) -> str:
    """The LAFAN1 H1 rows, 17 significant digits (write_motion_csv's max_digits10)."""
    a = np.concatenate([clip.root_pos, clip.root_quat, clip.q], axis=1)
    return "".join(",".join(format(float(v), ".17g") for v in row) + "\n" for row in a)


def _listing(names: Sequence[str]) -> str:
    names = sorted(names)
    s = ", ".join(f"'{n}'" for n in names[:3])
    return s + (f" and {len(names) - 3} more" if len(names) > 3 else "")


def check_output(out: Path, overwrite: bool) -> List[str]:
    """What must be removed from --out before writing (nothing touched yet): the rules of
    hdc-motions --out: new or empty, or with --overwrite an earlier importer / hdc-motions
    output holding only its manifest and the CSVs it lists (all CSVs of an unfinished one)."""
    if os.path.lexists(out) and not out.is_dir():
        raise ImportFailure(f"output '{out}' exists and is not a directory")
    if not out.is_dir():
        return []
    entries = sorted(os.listdir(out))
    if not entries:
        return []
    if not overwrite:
        raise ImportFailure(f"output folder {out} is not empty ({_listing(entries)}); use --overwrite to replace "
                            "an earlier import or hdc-motions output, or another --out")
    mpath = out / "manifest.json"
    if not os.path.lexists(mpath):
        raise ImportFailure(f"output folder {out} has no manifest.json: not an import or hdc-motions output, "
                            "not overwritten")
    try:
        m = json.loads(mpath.read_text())
        assert isinstance(m, dict) and m.get("format") == FORMAT and isinstance(m.get("motions"), list)
        listed = {str(e["file"]) for e in m["motions"]}
        complete = m.get("complete", True) is True
    except (OSError, ValueError, AssertionError, KeyError, TypeError):
        raise ImportFailure(f"{mpath}: not an {FORMAT} manifest; output folder not overwritten") from None
    foreign = [n for n in entries
               if not (n in ("manifest.json", "manifest.json.tmp") or
                       (n in listed and "/" not in n and not n.startswith(".")) or
                       (not complete and n.endswith(".csv")))]
    if foreign:
        raise ImportFailure(f"output folder {out} holds {_listing(foreign)}, not listed in its manifest.json; "
                            "not overwritten (remove them or use another --out)")
    for n in entries:
        if (out / n).is_dir() and not (out / n).is_symlink():
            raise ImportFailure(f"output folder {out}: '{n}' is a directory; not overwritten")
    return entries


def write_manifest(out: Path, manifest: Dict[str, Any]) -> None:
    """DIR/manifest.json through a temporary file and a rename, so that it is never half-written."""
    tmp = out / "manifest.json.tmp"
    with open(tmp, "w") as f:
        json.dump(manifest, f, indent=1, allow_nan=False)
        f.write("\n")
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, out / "manifest.json")


def build_manifest(clips: Sequence[Clip], files: Sequence[str], rejected: List[Dict[str, Any]], robot: Robot,
                   sources: Sequence[str], limit_tolerance: float) -> Dict[str, Any]:
    rates = Counter(c.fps for c in clips)
    top_fps = max(rates.items(), key=lambda kv: (kv[1], -kv[0]))[0] if rates else None
    motions = []
    for c, f in zip(clips, files):
        e: Dict[str, Any] = {"file": f + ".csv", "name": f, "fps": c.fps, "frames": c.checks["frames"],
                             "duration_s": c.checks["duration_s"], "source": c.source}
        if c.source_clip is not None:
            e["source_clip"] = c.source_clip
        e["checks"] = c.checks
        motions.append(e)
    return {"format": FORMAT, "complete": True, "importer": "hdc_training.import_motions",
            "robot": robot.path.name, "fps": top_fps, "count": len(clips),
            "total_seconds": float(sum(c.checks["duration_s"] for c in clips)),
            "limit_tolerance_rad": limit_tolerance, "sources": list(sources),
            "motions": motions, "rejected": rejected}


def write_output(out: Path, remove: Sequence[str], clips: Sequence[Clip], files: Sequence[str],
                 manifest: Dict[str, Any]) -> None:
    """Marks the folder unfinished, removes the earlier output, writes the CSVs, then the manifest."""
    out.mkdir(parents=True, exist_ok=True)
    write_manifest(out, {"format": FORMAT, "complete": False, "motions": []})
    for n in remove:
        if n != "manifest.json":
            (out / n).unlink()
    for c, f in zip(clips, files):
        with open(out / (f + ".csv"), "w", newline="\n") as fh:
            fh.write(format_csv(c))
    write_manifest(out, manifest)


# ---------------------------------------------------------------------------------------------
# Command line

def _fps_arg(s: str) -> float:
    try:
        v = float(s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{s}' is not a number") from None
    if not (FPS_RANGE[0] <= v <= FPS_RANGE[1]):
        raise argparse.ArgumentTypeError(f"{s} is outside [{FPS_RANGE[0]:g}, {FPS_RANGE[1]:g}]")
    return v


def _tolerance_arg(s: str) -> float:
    try:
        v = float(s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{s}' is not a number") from None
    if not (0 <= v <= MAX_JOINT):
        raise argparse.ArgumentTypeError(f"{s} is outside [0, 2π]")
    return v


def parse_args(argv: Optional[Sequence[str]]) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        prog=f"{Path(sys.executable).name} -m hdc_training.{PROG}",
        description="Import retargeted motions (LAFAN1 H1 CSVs, PHC / OmniH2O motion-library pickles) "
                    "into a validated hdc-motions-v1 folder.")
    p.add_argument("inputs", nargs="+", type=Path,
                   help="CSV files, folders of CSV files, or motion-library pickles (.pkl, .pickle, .joblib)")
    p.add_argument("--out", required=True, type=Path, help="output folder (new or empty; see --overwrite)")
    p.add_argument("--fps", type=_fps_arg, default=None,
                   help="frame rate of the CSV inputs (default 30) and of pickle clips without an 'fps'")
    p.add_argument("--robot", type=Path, default=DEFAULT_ROBOT, help="robot spec (default: robots/h1/h1.json)")
    p.add_argument("--limit-tolerance", type=_tolerance_arg, default=0.5,
                   help="rad a joint may exceed its limit (recorded in the checks); more is an error (default 0.5)")
    p.add_argument("--skip-bad", action="store_true",
                   help="write the good clips and list the bad ones under \"rejected\" (exit 0)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an earlier import or hdc-motions output in --out")
    p.add_argument("--format", choices=("auto", "csv", "pkl"), default="auto",
                   help="input kind (default: by extension; a folder is read as CSVs)")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary line")
    return p.parse_args(argv)


def expand_inputs(inputs: Sequence[Path], kind: str) -> List[Tuple[str, Path]]:
    """(kind, path) per file to read; a folder gives its *.csv files in name order."""
    out: List[Tuple[str, Path]] = []
    for p in inputs:
        if p.is_dir():
            csvs = sorted(q for q in p.iterdir() if q.suffix.lower() == ".csv" and not q.name.startswith("."))
            if not csvs:
                raise ImportFailure(f"input folder '{p}' has no .csv files")
            for q in csvs:
                if not q.is_file():
                    raise ImportFailure(f"input folder '{p}': '{q.name}' is not a regular file")
            out += [("csv", q) for q in csvs]
        elif not p.exists():
            raise ImportFailure(f"input '{p}' does not exist")
        elif not p.is_file():
            raise ImportFailure(f"input '{p}' is not a regular file")
        else:
            k = kind
            if k == "auto":
                suffix = p.suffix.lower()
                if suffix == ".csv":
                    k = "csv"
                elif suffix in PICKLE_SUFFIXES:
                    k = "pkl"
                else:
                    raise UsageError(f"input '{p}': unknown kind (.csv, {', '.join(PICKLE_SUFFIXES)}; "
                                     "or give --format)")
            out.append((k, p))
    return out


def import_motions(args: argparse.Namespace) -> int:
    robot = load_robot(args.robot)
    files = expand_inputs(args.inputs, args.format)
    remove = check_output(args.out, args.overwrite)  # refuse early; nothing is touched until all validated
    try:
        from tqdm import tqdm
    except ImportError:  # the progress bar is optional
        tqdm = None
    good: List[Clip] = []
    rejected: List[Dict[str, Any]] = []

    def reject(source: str, clip: Optional[str], reason: str) -> None:
        if not args.skip_bad:
            raise ImportFailure(reason)
        e: Dict[str, Any] = {"source": source}
        if clip is not None:
            e["clip"] = clip
        e["reason"] = reason
        rejected.append(e)

    bar = None
    if tqdm is not None and not args.quiet and len(files) > 1:
        bar = tqdm(total=len(files), unit="file", desc=PROG, file=sys.stderr, leave=False)
    for kind, path in files:
        try:
            clips = ([read_csv_clip(path, args.fps if args.fps is not None else 30.0, robot)] if kind == "csv"
                     else read_pickle_clips(path, robot, args.fps))
        except ImportFailure as e:
            reject(str(path), None, str(e))
            clips = []
        inner = None
        if tqdm is not None and not args.quiet and len(clips) > 20:
            inner = tqdm(total=len(clips), unit="clip", desc=path.name, file=sys.stderr, leave=False)
        for c in clips:
            try:
                validate(c, robot, args.limit_tolerance)
                good.append(c)
            except ImportFailure as e:
                reject(c.source, c.source_clip, str(e))
            if inner is not None:
                inner.update(1)
        if inner is not None:
            inner.close()
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    if not good:
        raise ImportFailure(f"no clip passed the checks ({len(rejected)} rejected"
                            + (f"; first: {rejected[0]['reason']}" if rejected else "") + ")")
    names = unique_names([c.name for c in good])
    manifest = build_manifest(good, names, rejected, robot, [str(p) for p in args.inputs], args.limit_tolerance)
    write_output(args.out, remove, good, names, manifest)
    if not args.quiet:
        print(f"{PROG}: wrote {len(good)} motions ({manifest['total_seconds']:.1f} s, {len(rejected)} rejected) "
              f"to {args.out}")
    return 0


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = parse_args(argv)  # argparse exits 2 on a bad command line
    try:
        return import_motions(args)
    except UsageError as e:
        print(f"{PROG}: {e} (see --help)", file=sys.stderr)
        return 2
    except ImportFailure as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return 1
    except OSError as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
