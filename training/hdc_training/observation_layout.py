"""The observation layout (docs/design.md, "Observation"), as the C++ library defines it.

observation_layout.json beside this file is written from the library's term table
(kObservationTerms in include/hdc/observation.h) by `cmake --build BUILD --target
observation_layout_json`, and the ctest "observation: layout JSON is the library's" fails when it
differs. Python holds no dimension, order or noise scale of its own: everything here is read from
that file. A term's size is per_joint·num_joints + per_body·num_bodies + fixed (num_bodies: the
goal set's); the terms follow each other in the file's order; the optional ones ("latency",
"prev_action") come last and are present only when a model says so.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Dict, List, Sequence, Tuple

PATH = Path(__file__).with_name("observation_layout.json")
_LAYOUT = json.loads(PATH.read_text())

TERMS: Tuple[dict, ...] = tuple(_LAYOUT["terms"])
# The noise groups of the paper's observation noise and their scales, in layout order
# (hdc::kObservationNoiseGroups; the names of hdc-eval --obs-noise-terms).
NOISE_SCALES: Dict[str, float] = dict(_LAYOUT["noise_scales"])
# The optional terms after g_t, in their order (hdc.config "observation.TERM": true).
OPTIONAL_TERMS: Tuple[str, ...] = tuple(t["name"] for t in TERMS if t["optional"])


def _size(t: dict, num_joints: int, num_bodies: int) -> int:
    return t["per_joint"] * num_joints + t["per_body"] * num_bodies + t["fixed"]


def _present(optional: Sequence[str]) -> List[dict]:
    unknown = [o for o in optional if o not in OPTIONAL_TERMS]
    if unknown:
        raise ValueError(f"unknown optional observation terms {unknown} (known: {', '.join(OPTIONAL_TERMS)})")
    return [t for t in TERMS if not t["optional"] or t["name"] in optional]


def block_dim(block: str, num_joints: int, num_bodies: int = 0) -> int:
    """Floats of one block: "state" (s_t), "goal" (g_t)."""
    return sum(_size(t, num_joints, num_bodies) for t in TERMS if t["block"] == block)


def state_dim(num_joints: int) -> int:
    """Floats of s_t (44 for the H1's 19 joints)."""
    return block_dim("state", num_joints)


def goal_dim(num_bodies: int) -> int:
    """Floats of g_t for a goal set of num_bodies bodies."""
    return block_dim("goal", 0, num_bodies)


def optional_dims(optional: Sequence[str], num_joints: int) -> int:
    """Floats the optional terms add (they do not depend on the goal set)."""
    return sum(_size(t, num_joints, 0) for t in _present(optional) if t["optional"])


def obs_dim(num_joints: int, num_bodies: int, optional: Sequence[str] = ()) -> int:
    """Floats of one observation."""
    return sum(_size(t, num_joints, num_bodies) for t in _present(optional))


def goal_bodies(obs_dim_: int, num_joints: int, optional: Sequence[str] = ()) -> int:
    """The goal set's size of an observation of obs_dim_ floats; ValueError if none fits."""
    per_body = goal_dim(1)
    rest = obs_dim_ - state_dim(num_joints) - optional_dims(optional, num_joints)
    if num_joints <= 0 or rest <= 0 or rest % per_body:
        raise ValueError(f"observation of {obs_dim_} floats cannot hold {num_joints} joints, ω, gravity"
                         f"{', ' + ', '.join(optional) if optional else ''} and a goal")
    return rest // per_body


def offsets(num_joints: int, num_bodies: int, optional: Sequence[str] = ()) -> Dict[str, Tuple[int, int]]:
    """{term: (start, size)} of the terms present, in layout order."""
    out, at = {}, 0
    for t in _present(optional):
        n = _size(t, num_joints, num_bodies)
        out[t["name"]] = (at, n)
        at += n
    return out


def noise_scales(num_joints: int, num_bodies: int, optional: Sequence[str] = (),
                 groups: Sequence[str] = ()) -> List[float]:
    """Per-float scale of the paper's observation noise (0 for the optional terms: not sensor
    readings). groups: noise only these NOISE_SCALES names (empty: all)."""
    unknown = [g for g in groups if g not in NOISE_SCALES]
    if unknown:
        raise ValueError(f"unknown observation noise terms {unknown} (expected {', '.join(NOISE_SCALES)})")
    out: List[float] = []
    for t in _present(optional):
        g = t["noise"]
        s = NOISE_SCALES[g] if g is not None and (not groups or g in groups) else 0.0
        out += [s] * _size(t, num_joints, num_bodies)
    return out
