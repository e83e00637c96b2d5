"""On-disk dataset written by `hdc-collect` (format "hdc-dataset-v1", see docs/training.md),
windowing into (T_o past observations, T_a future actions) samples, and normalization statistics.

Every frame t of an episode holds the observation o_t and the oracle's clean action a_t for
that tick. A sample anchored at t is (o_{t-T_o+1} .. o_t, oldest first; a_t .. a_{t+T_a-1}).
Observations before the episode start are the episode's first observation repeated (exactly
what the C++ controller's reset does); no window crosses an episode end.

Optional observation terms (docs/design.md, "Extensions to the contract"), appended after
[s_t, g_t] in the order of EXTRA_TERMS (the library's layout: observation_layout.py), each from
its source in _TERM_VALUES:
  "latency"      1 value: the episode's control latency in seconds, from the shard's
                 episodes.json (dr.latency_s; 0 without domain randomization);
  "prev_action"  action_dim values: the joint targets sent to the robot at the previous tick
                 (the shard's executed_action.npy: the oracle's label plus the injected action
                 noise, as the robot got it), and at an episode's first frame that frame's joint
                 positions (what the PD holds at reset). Not the previous label: with the clean
                 labels in the history the network learns to continue them and ignores the state
                 (measured in docs/experiments/latency-term.md).
The recorded .npy files are the same either way, so one collected dataset serves every layout.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import torch

from . import observation_layout as layout

FORMAT = "hdc-dataset-v1"
GOALS = ("3point", "full")
EXTRA_TERMS = layout.OPTIONAL_TERMS  # ("latency", "prev_action")
STAGES = ("pretrain", "posttrain")


class DatasetError(ValueError):
    """Bad dataset on disk; the message names the file and the field."""


@dataclass
class Shard:
    name: str
    offset: int  # global index of the shard's first frame
    obs: np.ndarray  # [frames, obs_dim] float32 (memory-mapped)
    action: np.ndarray  # [frames, action_dim] float32 (memory-mapped)
    episode_ends: np.ndarray  # [episodes] int64, exclusive shard-local end rows
    latency: Optional[np.ndarray] = None  # [frames] float32 seconds: the "latency" term, if used
    prev_row: Optional[np.ndarray] = None  # [frames] int64: the previous frame's row, -1 at an episode start
    executed: Optional[np.ndarray] = None  # [frames, action_dim] float32: the targets sent (prev_action term)
    terms: Tuple[str, ...] = ()  # the optional terms obs_rows appends, in EXTRA_TERMS order

    @property
    def frames(self) -> int:
        return int(self.obs.shape[0])

    def obs_rows(self, rows: np.ndarray) -> np.ndarray:
        """Observation rows [len(rows), obs_dim] float32 (a copy), the extra terms appended if used."""
        rows = np.asarray(rows, dtype=np.int64)
        base = np.asarray(self.obs[rows], dtype=np.float32)
        parts = [base] + [_TERM_VALUES[t](self, rows, base) for t in self.terms]
        return parts[0] if len(parts) == 1 else np.concatenate(parts, axis=1)

    def _latency(self, rows: np.ndarray, base: np.ndarray) -> np.ndarray:
        """The "latency" term of rows [len(rows), 1]: the episode's control latency (s)."""
        return self.latency[rows][:, None]

    def _prev_action(self, rows: np.ndarray, base: np.ndarray) -> np.ndarray:
        """The "prev_action" term of rows [len(rows), action_dim]: the targets sent at the previous
        tick, the measured q (the dof_pos term of base) where the episode starts."""
        nj = self.action.shape[1]
        q0 = layout.offsets(nj, 0)["dof_pos"][0]
        prev = self.prev_row[rows]
        a = base[:, q0:q0 + nj].copy()
        has = prev >= 0
        a[has] = self.executed[prev[has]]
        return a


# Where each optional term's values come from (obs_rows appends them in EXTRA_TERMS order).
_TERM_VALUES = {"latency": Shard._latency, "prev_action": Shard._prev_action}
if set(_TERM_VALUES) != set(EXTRA_TERMS):
    raise ImportError(f"dataset.py has values for the optional terms {sorted(_TERM_VALUES)}, "
                      f"the observation layout has {list(EXTRA_TERMS)}")


def _require(d: dict, key: str, kind, where: str):
    if key not in d:
        raise DatasetError(f"{where}: missing field \"{key}\"")
    v = d[key]
    if kind is int:
        ok = isinstance(v, int) and not isinstance(v, bool)
    else:
        ok = isinstance(v, kind)
    if not ok:
        raise DatasetError(f"{where}: field \"{key}\" must be {getattr(kind, '__name__', kind)}, got {v!r}")
    return v


def _load_npy(path: Path, dtype, cols: Optional[int], rows: Optional[int]) -> np.ndarray:
    if not path.is_file():
        raise DatasetError(f"{path}: file missing")
    try:
        arr = np.load(path, mmap_mode="r", allow_pickle=False)
    except Exception as e:  # numpy raises ValueError/OSError variants for corrupt files
        raise DatasetError(f"{path}: not a readable .npy file ({e})") from None
    if arr.dtype != np.dtype(dtype):
        raise DatasetError(f"{path}: dtype {arr.dtype}, expected {np.dtype(dtype)}")
    want_ndim = 1 if cols is None else 2
    if arr.ndim != want_ndim or (cols is not None and arr.shape[1] != cols):
        want = f"[{rows if rows is not None else 'N'}" + ("]" if cols is None else f", {cols}]")
        raise DatasetError(f"{path}: shape {list(arr.shape)}, expected {want}")
    if rows is not None and arr.shape[0] != rows:
        raise DatasetError(f"{path}: {arr.shape[0]} rows, manifest says {rows}")
    return arr


class HdcDataset:
    """A collected dataset for one goal set ("3point" or "full"), validated at open.

    `roots` is one dataset directory or several (e.g. two `hdc-collect` runs on different motion
    sets): their shards are concatenated in order, and their manifests must agree on stage,
    control rate and dimensions. `mixed_stages=True` lets pre- and post-training folders be read
    together (e.g. noised learner-in-the-loop data beside clean data); the stage is then the first
    folder's. Arrays stay memory-mapped; `check_finite=True` additionally scans every value once.
    """

    def __init__(self, roots: Union[str, Path, Sequence[Union[str, Path]]], goal: str, check_finite: bool = True,
                 terms: Sequence[str] = (), mixed_stages: bool = False):
        if isinstance(roots, (str, Path)):
            roots = [roots]
        self.roots: List[Path] = [Path(r) for r in roots]
        if not self.roots:
            raise DatasetError("no dataset directory given")
        if goal not in GOALS:
            raise DatasetError(f"goal must be one of {GOALS}, got {goal!r}")
        self.goal = goal
        bad = [t for t in terms if t not in EXTRA_TERMS]
        if bad or list(terms) != [t for t in EXTRA_TERMS if t in terms]:
            raise DatasetError(f"observation terms {list(terms)}: expected a subset of {EXTRA_TERMS}, in that order")
        self.terms = tuple(terms)
        self.shards: List[Shard] = []
        self.frames = 0
        first: Optional[Tuple[str, dict]] = None  # (manifest path, the fields every folder must share)
        for root in self.roots:
            where = str(root / "manifest.json")
            m = self._read_manifest(root)
            shared = {"stage": m["stage"], "control_hz": m["control_hz"], "action_dim": m["action_dim"],
                      f"obs_dims.{goal}": m["obs_dims"][goal]}
            if mixed_stages:
                del shared["stage"]
            if first is None:
                first = (where, shared)
                self.stage, self.control_hz = m["stage"], m["control_hz"]  # the first folder's
                self.action_dim, self.recorded_obs_dim = m["action_dim"], m["obs_dims"][goal]
                self.obs_dim = self.recorded_obs_dim + term_dims(self.terms, self.action_dim)
            for key, have in first[1].items():
                if shared[key] != have:
                    raise DatasetError(f"{where}: field \"{key}\" is {shared[key]!r} but {first[0]} has {have!r}; "
                                       "datasets read together must agree")
            self._open_shards(root, m, check_finite)

    @property
    def source(self) -> Union[str, List[str]]:
        """The dataset directory as given (a list when several), for run records."""
        return str(self.roots[0]) if len(self.roots) == 1 else [str(r) for r in self.roots]

    def _read_manifest(self, root: Path) -> dict:
        mpath = root / "manifest.json"
        m = _read_json(mpath, "not an hdc dataset directory")
        if not isinstance(m, dict):
            raise DatasetError(f"{mpath}: top level must be an object")
        where = str(mpath)
        fmt = _require(m, "format", str, where)
        if fmt != FORMAT:
            raise DatasetError(f"{where}: field \"format\" is {fmt!r}, expected {FORMAT!r}")
        stage = _require(m, "stage", str, where)
        if stage not in STAGES:
            raise DatasetError(f"{where}: field \"stage\" is {stage!r}, expected one of {STAGES}")
        _require(m, "control_hz", int, where)
        _require(m, "action_dim", int, where)
        obs_dims = _require(m, "obs_dims", dict, where)
        if self.goal not in obs_dims or not isinstance(obs_dims[self.goal], int):
            raise DatasetError(f"{where}: field \"obs_dims.{self.goal}\" missing or not an integer")
        shards = _require(m, "shards", list, where)
        if not shards:
            raise DatasetError(f"{where}: field \"shards\" is empty (collection not finished yet?)")
        return m

    def _open_shards(self, root: Path, m: dict, check_finite: bool) -> None:
        where = str(root / "manifest.json")
        goal = self.goal
        for i, s in enumerate(m["shards"]):
            sw = f"{where}: shards[{i}]"
            if not isinstance(s, dict):
                raise DatasetError(f"{sw} must be an object")
            name = _require(s, "name", str, sw)
            frames = _require(s, "frames", int, sw)
            episodes = _require(s, "episodes", int, sw)
            d = root / name
            obs = _load_npy(d / f"obs_{goal}.npy", np.float32, self.recorded_obs_dim, frames)
            act = _load_npy(d / "action.npy", np.float32, self.action_dim, frames)
            ends = _load_npy(d / "episode_ends.npy", np.int64, None, episodes)
            epath = d / "episode_ends.npy"
            ends = np.asarray(ends)
            if episodes > 0:
                if ends[0] <= 0 or np.any(np.diff(ends) <= 0):
                    raise DatasetError(f"{epath}: episode ends must be positive and strictly increasing")
                if ends[-1] != frames:
                    raise DatasetError(f"{epath}: last episode ends at {ends[-1]}, shard has {frames} frames")
            elif frames != 0:
                raise DatasetError(f"{epath}: no episodes but {frames} frames")
            if check_finite:
                for arr, fname in ((obs, f"obs_{goal}.npy"), (act, "action.npy")):
                    bad = ~np.isfinite(arr)
                    if bad.any():
                        r, c = np.argwhere(bad)[0]
                        raise DatasetError(f"{d / fname}: non-finite value at row {r}, column {c}")
            lat = _episode_latency(d / "episodes.json", ends) if "latency" in self.terms else None
            prev = exe = None
            if "prev_action" in self.terms:
                prev = np.arange(frames, dtype=np.int64) - 1
                prev[np.concatenate([[0], ends[:-1]]).astype(np.int64) if episodes else []] = -1
                if not (d / "executed_action.npy").is_file():
                    raise DatasetError(f"{d / 'executed_action.npy'}: file missing (the \"prev_action\" observation term "
                                       "reads the targets sent to the robot; collect the data again with this hdc-collect)")
                exe = _load_npy(d / "executed_action.npy", np.float32, self.action_dim, frames)
                if check_finite and not np.isfinite(exe).all():
                    r, c = np.argwhere(~np.isfinite(exe))[0]
                    raise DatasetError(f"{d / 'executed_action.npy'}: non-finite value at row {r}, column {c}")
            self.shards.append(Shard(f"{root}/{name}", self.frames, obs, act, ends, lat, prev, exe, self.terms))
            self.frames += frames

    @property
    def num_episodes(self) -> int:
        return sum(len(s.episode_ends) for s in self.shards)

    def episodes(self) -> np.ndarray:
        """[E, 3] int64: (shard index, shard-local start row, shard-local end row) per episode."""
        rows = []
        for si, s in enumerate(self.shards):
            starts = np.concatenate([[0], s.episode_ends[:-1]])
            for a, b in zip(starts, s.episode_ends):
                rows.append((si, int(a), int(b)))
        return np.asarray(rows, dtype=np.int64).reshape(-1, 3)


def _read_json(path: Path, why_needed: str):
    """A JSON file's contents; DatasetError naming the file (and why it is needed) otherwise."""
    if not path.is_file():
        raise DatasetError(f"{path}: file missing ({why_needed})")
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise DatasetError(f"{path}: invalid JSON at line {e.lineno}: {e.msg}") from None


def term_dims(terms: Sequence[str], action_dim: int) -> int:
    """Values the extra observation terms add to each frame (the library's layout; action_dim =
    the robot's joint count)."""
    return layout.optional_dims(terms, action_dim)


def _episode_latency(path: Path, ends: np.ndarray) -> np.ndarray:
    """Per-frame latency [frames] float32 (s) from a shard's episodes.json (kept episodes, in order)."""
    d = _read_json(path, "the \"latency\" observation term reads dr.latency_s from it")
    eps = d.get("episodes") if isinstance(d, dict) else None
    if not isinstance(eps, list):
        raise DatasetError(f"{path}: field \"episodes\" missing or not a list")
    kept = [e for e in eps if isinstance(e, dict) and not e.get("dropped", False)]
    if len(kept) != len(ends):
        raise DatasetError(f"{path}: {len(kept)} kept episodes, episode_ends.npy has {len(ends)}")
    out = np.zeros(int(ends[-1]) if len(ends) else 0, dtype=np.float32)
    start = 0
    for i, (e, end) in enumerate(zip(kept, ends)):
        dr = e.get("dr", {})
        lat = dr.get("latency_s", 0.0) if isinstance(dr, dict) else None
        if not isinstance(lat, (int, float)) or isinstance(lat, bool) or not np.isfinite(lat) or lat < 0:
            raise DatasetError(f"{path}: episodes[{e.get('episode', i)}].dr.latency_s must be a number >= 0, got {lat!r}")
        out[start:int(end)] = lat
        start = int(end)
    return out


def split_episodes(num_episodes: int, val_fraction: float, seed: int) -> Tuple[np.ndarray, np.ndarray]:
    """Held-out validation split by whole episodes (deterministic in `seed`).

    At least one episode goes to validation when val_fraction > 0 and there are >= 2 episodes.
    """
    if not 0.0 <= val_fraction < 1.0:
        raise ValueError(f"val_fraction must be in [0, 1), got {val_fraction}")
    perm = np.random.default_rng(seed).permutation(num_episodes)
    n_val = int(round(val_fraction * num_episodes))
    if val_fraction > 0 and num_episodes >= 2:
        n_val = max(1, n_val)
    n_val = min(n_val, num_episodes - 1) if num_episodes > 0 else 0
    return np.sort(perm[n_val:]), np.sort(perm[:n_val])


@dataclass
class NormStats:
    obs_mean: np.ndarray
    obs_std: np.ndarray
    act_mean: np.ndarray
    act_std: np.ndarray

    def to_torch(self) -> Dict[str, torch.Tensor]:
        return {k: torch.as_tensor(np.asarray(v, dtype=np.float32)) for k, v in self.__dict__.items()}


def compute_norm_stats(data: HdcDataset, episode_ids: Sequence[int], std_floor: float) -> NormStats:
    """Per-dimension mean and std over every frame of the given episodes (float64 sums).

    std is floored at `std_floor` so a dimension that is (nearly) constant in the data cannot
    blow up to huge normalized values when it moves at deployment.
    """
    if std_floor <= 0:
        raise ValueError(f"std_floor must be > 0, got {std_floor}")
    eps = data.episodes()[np.asarray(episode_ids, dtype=np.int64)]
    if len(eps) == 0:
        raise DatasetError(f"{data.source}: no episodes to compute normalization statistics from")
    sums = [np.zeros(data.obs_dim), np.zeros(data.action_dim)]
    sqs = [np.zeros(data.obs_dim), np.zeros(data.action_dim)]
    n = 0
    for si, a, b in eps:
        s = data.shards[si]
        for k, x in enumerate((s.obs_rows(np.arange(a, b)), s.action[a:b])):
            x = np.asarray(x, dtype=np.float64)
            sums[k] += x.sum(0)
            sqs[k] += np.square(x).sum(0)
        n += int(b - a)
    out = []
    for k in range(2):
        mean = sums[k] / n
        var = np.maximum(sqs[k] / n - np.square(mean), 0.0)
        out += [mean.astype(np.float32), np.maximum(np.sqrt(var), std_floor).astype(np.float32)]
    return NormStats(*out)


class WindowDataset(torch.utils.data.Dataset):
    """(obs [T_o, obs_dim], action [T_a, action_dim]) windows over the given episodes, raw units.

    Indexing with a list/array of indices returns a whole batch at once (vectorized gather);
    use it with `sampler=BatchSampler(...)` and `batch_size=None` in a DataLoader.
    """

    def __init__(self, data: HdcDataset, episode_ids: Sequence[int], obs_horizon: int, action_horizon: int):
        if obs_horizon < 1 or action_horizon < 1:
            raise ValueError("obs_horizon and action_horizon must be >= 1")
        self.data = data
        self.obs_horizon = obs_horizon
        self.action_horizon = action_horizon
        eps = data.episodes()[np.asarray(episode_ids, dtype=np.int64)]
        shard, start, anchor = [], [], []
        for si, a, b in eps:
            n = int(b - a) - action_horizon + 1  # anchors t with t + T_a <= end
            if n <= 0:
                continue
            shard.append(np.full(n, si, dtype=np.int64))
            start.append(np.full(n, a, dtype=np.int64))
            anchor.append(np.arange(a, a + n, dtype=np.int64))
        cat = lambda xs: np.concatenate(xs) if xs else np.zeros(0, dtype=np.int64)
        self.shard, self.start, self.anchor = cat(shard), cat(start), cat(anchor)
        self._obs_off = np.arange(obs_horizon, dtype=np.int64) - (obs_horizon - 1)
        self._act_off = np.arange(action_horizon, dtype=np.int64)

    def __len__(self) -> int:
        return int(self.anchor.shape[0])

    def rows(self, idx: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Shard ids [B], observation rows [B, T_o] (padded at episode start), action rows [B, T_a]."""
        t = self.anchor[idx]
        obs_rows = np.maximum(t[:, None] + self._obs_off[None, :], self.start[idx][:, None])
        return self.shard[idx], obs_rows, t[:, None] + self._act_off[None, :]

    def __getitem__(self, index):
        single = np.isscalar(index) or (isinstance(index, torch.Tensor) and index.dim() == 0)
        idx = np.atleast_1d(np.asarray(index, dtype=np.int64))
        if idx.size and (idx.min() < -len(self) or idx.max() >= len(self)):
            raise IndexError(f"window index out of range (dataset has {len(self)} windows)")
        idx = idx % max(len(self), 1)
        shard, obs_rows, act_rows = self.rows(idx)
        obs = np.empty((len(idx), self.obs_horizon, self.data.obs_dim), dtype=np.float32)
        act = np.empty((len(idx), self.action_horizon, self.data.action_dim), dtype=np.float32)
        for si in np.unique(shard):
            sel = np.nonzero(shard == si)[0]
            s = self.data.shards[si]
            obs[sel] = s.obs_rows(obs_rows[sel].reshape(-1)).reshape(len(sel), self.obs_horizon, -1)
            act[sel] = s.action[act_rows[sel].reshape(-1)].reshape(len(sel), self.action_horizon, -1)
        obs_t, act_t = torch.from_numpy(obs), torch.from_numpy(act)
        if single:
            return obs_t[0], act_t[0]
        return obs_t, act_t
