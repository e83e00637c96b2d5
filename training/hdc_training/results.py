"""Renders `hdc-eval --json` files into the Table-1 layout of docs/results.md.

    /usr/bin/python3 -m hdc_training.results --dir results [--policies oracle,h1-3point,h1-full]
        [--splits val,holdout] [--envs clean,dr,dr_noise] [--reference oracle] [--out F.md]
    /usr/bin/python3 -m hdc_training.results --by-latency results/h1-full-val-dr.json [...]
    /usr/bin/python3 -m hdc_training.results --by-dr results/s*/h1-full-*-dr.json [--top 8]
    /usr/bin/python3 -m hdc_training.results --summary results/*.json --out docs/results/X.json
    /usr/bin/python3 -m hdc_training.results --seeds docs/results/X.json [--policies a,b] [--splits …] [--envs …]

Files are named LABEL-SPLIT-ENV.json (scripts/eval-matrix.sh). One table per split: a row per
policy and setting with Succ, E_g-mpjpe, E_mpjpe, E_acc, E_vel (mm, mm/frame², mm/frame, pooled
over all motions, as hdc-eval prints them) and the policy tick p50; plus the ratios to the
reference policy (success ratio, E_mpjpe ratio) that the issue's targets are stated in.
--by-latency splits one or more dr/dr_noise runs by each episode's control latency
(per_motion latency_ms): success and mean tracked time per bin, the failure analysis for dr.
--by-dr pools the episodes of dr runs and ranks every value of their DR samples (per_motion
dr: latency, friction, COM offset, each body's mass scale, each joint's kp / kd scale) by how
strongly it goes with a fall, then crosses the strongest one with the latency.
--summary writes one compact JSON row per run (file name, policy, env, seed, motions, the
columns above, tick p99 and denoiser calls per tick; no per-motion data): the data behind a table
over many runs, small enough to keep. --seeds renders such a summary of LABEL-SPLIT-ENV-sSEED.json
runs as one row per policy: Succ mean ± sd over the seeds and the mean E_g-mpjpe per split and
setting, the tick p50 / p99 and the denoiser calls per tick (docs/results.md, Table 2b).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Dict, List, Optional, Sequence

COLUMNS = ("success_rate", "mpjpe_g_mm", "mpjpe_mm", "acc_mm", "vel_mm", "tick_ms_p50")


def load(dir_: Path, label: str, split: str, env: str) -> Optional[dict]:
    f = dir_ / f"{label}-{split}-{env}.json"
    if not f.exists():
        return None
    try:
        d = json.loads(f.read_text())
    except json.JSONDecodeError as e:
        raise ValueError(f"{f}: not JSON ({e})") from e
    for k in COLUMNS + ("motions",):
        if k not in d:
            raise ValueError(f"{f}: missing field '{k}' (not an hdc-eval --json file?)")
    return d


def _f(v: Optional[float], nd: int) -> str:
    return "–" if v is None else f"{v:.{nd}f}"


def table(dir_: Path, policies: List[str], split: str, envs: List[str], reference: str) -> str:
    rows = ["| policy | setting | motions | Succ | E_g-mpjpe | E_mpjpe | E_acc | E_vel | tick p50 (ms) | Succ / ref | E_mpjpe / ref |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    for env in envs:
        ref = load(dir_, reference, split, env)
        for p in policies:
            d = load(dir_, p, split, env)
            if d is None:
                rows.append(f"| {p} | {env} | not run | | | | | | | | |")
                continue
            succ_ratio = mpjpe_ratio = None
            if ref is not None and p != reference:
                if ref["success_rate"] > 0:
                    succ_ratio = d["success_rate"] / ref["success_rate"]
                if ref["mpjpe_mm"] and d["mpjpe_mm"] is not None:
                    mpjpe_ratio = d["mpjpe_mm"] / ref["mpjpe_mm"]
            rows.append(
                f"| {p} | {env} | {d['motions']} | {100 * d['success_rate']:.1f}% | {_f(d['mpjpe_g_mm'], 1)} | "
                f"{_f(d['mpjpe_mm'], 1)} | {_f(d['acc_mm'], 2)} | {_f(d['vel_mm'], 2)} | {_f(d['tick_ms_p50'], 3)} | "
                f"{_f(succ_ratio, 2)} | {_f(mpjpe_ratio, 2)} |")
    return "\n".join(rows)


def latency_table(files: List[Path], bin_ms: float = 20.0, control_hz: float = 50.0) -> str:
    """Per latency bin [lo, lo + bin_ms): episodes, successes and the mean tracked time (s, frames
    scored / control rate; a fall ends an episode, so under a time cap this is time to fall)."""
    rows = ["| run | latency (ms) | episodes | Succ | mean tracked time (s) |", "|---|---|---|---|---|"]
    for f in files:
        try:
            per = json.loads(Path(f).read_text())["per_motion"]
            eps = [(float(m["latency_ms"]), bool(m["success"]), int(m["frames"])) for m in per]
        except (OSError, json.JSONDecodeError, KeyError, TypeError, ValueError) as e:
            raise ValueError(f"{f}: no per_motion latency_ms/success/frames ({e!r}; hdc-eval --json of this version?)") from None
        bins: Dict[int, List[tuple]] = {}
        for lat, ok, frames in eps:
            bins.setdefault(int(lat // bin_ms), []).append((ok, frames))
        for b in sorted(bins):
            v = bins[b]
            succ = sum(ok for ok, _ in v) / len(v)
            t = sum(fr for _, fr in v) / len(v) / control_hz
            rows.append(f"| {Path(f).stem} | {b * bin_ms:g}–{(b + 1) * bin_ms:g} | {len(v)} | {100 * succ:.1f}% | {t:.2f} |")
    return "\n".join(rows)


def _dr_features(m: dict) -> Dict[str, float]:
    d = m["dr"]
    f = {"latency_ms": float(m["latency_ms"]), "friction_scale": float(d["friction_scale"])}
    for i, ax in enumerate("xyz"):
        f[f"com_offset_{ax}"] = float(d["com_offset"][i])
    for key in ("mass_scale", "kp_scale", "kd_scale"):
        for i, v in enumerate(d[key]):
            f[f"{key}[{i}]"] = float(v)
    return f


def _corr(x: List[float], y: List[float]) -> float:
    n = len(x)
    mx, my = sum(x) / n, sum(y) / n
    sxy = sum((a - mx) * (b - my) for a, b in zip(x, y))
    sxx = sum((a - mx) ** 2 for a in x)
    syy = sum((b - my) ** 2 for b in y)
    return sxy / (sxx * syy) ** 0.5 if sxx > 0 and syy > 0 else 0.0


def dr_table(files: List[Path], top: int = 8, cross: Optional[str] = None) -> str:
    """Falls against the DR sample, pooled over the files' episodes: the `top` values that
    correlate most with a fall (Pearson r of value and fall, fall % in the value's lower and
    upper half), then fall % of terciles of `cross` (default: the strongest non-latency value)
    × latency terciles."""
    feats: List[Dict[str, float]] = []
    fell: List[float] = []
    for f in files:
        try:
            for m in json.loads(Path(f).read_text())["per_motion"]:
                feats.append(_dr_features(m))
                fell.append(0.0 if m["success"] else 1.0)
        except (OSError, json.JSONDecodeError, KeyError, TypeError, ValueError, IndexError) as e:
            raise ValueError(f"{f}: no per_motion dr/latency_ms/success ({e!r}; hdc-eval --json of this version?)") from None
    if not feats:
        raise ValueError("no episodes in the given files")
    names = [k for k in feats[0] if all(k in e for e in feats)]
    cols = {k: [e[k] for e in feats] for k in names}

    def rate(sel: List[bool]) -> str:
        n = sum(sel)
        return f"{100 * sum(y for y, s in zip(fell, sel) if s) / n:.1f}% ({n})" if n else "–"

    ranked = sorted(((_corr(cols[k], fell), k) for k in names), key=lambda t: -abs(t[0]))
    rows = [f"{len(fell)} episodes, {int(sum(fell))} falls ({100 * sum(fell) / len(fell):.1f}%)", "",
            "| DR value | r with a fall | fall % (episodes), lower half | upper half |", "|---|---|---|---|"]
    for r, k in ranked[:top]:
        med = sorted(cols[k])[len(fell) // 2]
        rows.append(f"| {k} | {r:+.3f} | {rate([v < med for v in cols[k]])} | {rate([v >= med for v in cols[k]])} |")
    if cross is not None and cross not in cols:
        raise ValueError(f"--cross {cross}: no such DR value (expected e.g. kp_scale[4], com_offset_x, friction_scale)")
    best = cross if cross is not None else next((k for _, k in ranked if k != "latency_ms"), None)
    if best is not None and "latency_ms" in cols:
        def terciles(v: List[float]) -> List[float]:
            s = sorted(v)
            return [s[len(s) // 3], s[2 * len(s) // 3]]
        tb, tl = terciles(cols[best]), terciles(cols["latency_ms"])
        which = lambda v, t: 0 if v < t[0] else (1 if v < t[1] else 2)  # noqa: E731
        rows += ["", f"| {best} \\ latency_ms | < {tl[0]:g} | {tl[0]:g}–{tl[1]:g} | ≥ {tl[1]:g} |", "|---|---|---|---|"]
        for i, lab in enumerate((f"< {tb[0]:.3f}", f"{tb[0]:.3f}–{tb[1]:.3f}", f"≥ {tb[1]:.3f}")):
            cells = [rate([which(b, tb) == i and which(l, tl) == j for b, l in zip(cols[best], cols["latency_ms"])])
                     for j in range(3)]
            rows.append(f"| {lab} | " + " | ".join(cells) + " |")
    return "\n".join(rows)


SUMMARY_KEYS = ("policy", "env", "seed", "motions", "ticks") + COLUMNS + ("tick_ms_p99", "denoiser_calls_per_tick")


def summary(files: List[Path]) -> dict:
    rows = []
    for f in files:
        try:
            d = json.loads(Path(f).read_text())
        except (OSError, json.JSONDecodeError) as e:
            raise ValueError(f"{f}: cannot read an hdc-eval --json file ({e})") from e
        for k in COLUMNS + ("motions", "policy", "env", "seed"):
            if k not in d:
                raise ValueError(f"{f}: missing field '{k}' (not an hdc-eval --json file?)")
        rows.append({"file": Path(f).name, **{k: d.get(k) for k in SUMMARY_KEYS}})
    return {"format": "hdc-eval-summary-v1", "runs": rows}


def parse_run_name(name: str, splits: Sequence[str]) -> Optional[tuple]:
    """(label, split, env, seed) of LABEL-SPLIT-ENV-sSEED.json for one of `splits` (a label and a
    split may contain '-'), None when the name has none of them; ValueError when it is not so named."""
    import re
    if not re.fullmatch(r".+-(clean|dr|dr_noise)-s\d+\.json", name):
        raise ValueError(f"{name}: not named LABEL-SPLIT-ENV-sSEED.json")
    for split in splits:
        m = re.fullmatch(rf"(.+)-{re.escape(split)}-(clean|dr|dr_noise)-s(\d+)\.json", name)
        if m:
            return m.group(1), split, m.group(2), int(m.group(3))
    return None


def seed_groups(summary_: dict, splits: Sequence[str]) -> Dict[tuple, List[dict]]:
    """{(label, split, env): [rows over seeds]} of a --summary JSON of LABEL-SPLIT-ENV-sSEED.json runs."""
    if not isinstance(summary_, dict) or summary_.get("format") != "hdc-eval-summary-v1":
        raise ValueError("not an hdc_training.results --summary file (format hdc-eval-summary-v1)")
    groups: Dict[tuple, List[dict]] = {}
    for r in summary_["runs"]:
        key = parse_run_name(r["file"], splits)
        if key is not None:
            groups.setdefault(key[:3], []).append(r)
    return groups


def _mean_sd(v: List[float]) -> tuple:
    m = sum(v) / len(v)
    sd = (sum((x - m) ** 2 for x in v) / (len(v) - 1)) ** 0.5 if len(v) > 1 else 0.0
    return m, sd


def seeds_table(summary_: dict, policies: List[str], splits: List[str], envs: List[str],
                names: Optional[Dict[str, str]] = None) -> str:
    """One row per policy: per split and setting 'Succ mean ± sd % / E_g-mpjpe mm' over the seeds,
    then the pooled tick p50 / p99 (means over runs) and the denoiser calls per tick."""
    g = seed_groups(summary_, splits)
    names = names or {}
    head = ["policy"] + [f"{s} {e}" for s in splits for e in envs] + ["tick p50 / p99 (ms)", "denoiser calls / tick"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for p in policies:
        cells, all_rows = [names.get(p, p)], []
        for s in splits:
            for e in envs:
                rows = g.get((p, s, e), [])
                all_rows += rows
                if not rows:
                    cells.append("–")
                    continue
                m, sd = _mean_sd([100.0 * r["success_rate"] for r in rows])
                eg = [r["mpjpe_g_mm"] for r in rows if r["mpjpe_g_mm"] is not None]
                cells.append(f"{m:.1f} ± {sd:.1f} % / {_f(sum(eg) / len(eg) if eg else None, 1)}")
        if not all_rows:
            raise ValueError(f"no runs of policy '{p}' in the summary")
        p50 = [r["tick_ms_p50"] for r in all_rows if r.get("tick_ms_p50") is not None]
        p99 = [r["tick_ms_p99"] for r in all_rows if r.get("tick_ms_p99") is not None]
        calls = [r["denoiser_calls_per_tick"] for r in all_rows if r.get("denoiser_calls_per_tick") is not None]
        cells.append(f"{_f(sum(p50) / len(p50) if p50 else None, 3)} / {_f(sum(p99) / len(p99) if p99 else None, 3)}")
        cells.append(_f(sum(calls) / len(calls) if calls else None, 2))
        lines.append("| " + " | ".join(cells) + " |")
    n_seeds = sorted({len(v) for v in g.values()})
    return "\n".join(lines) + f"\n\n(Succ mean ± sd over {'/'.join(map(str, n_seeds))} seeds / E_g-mpjpe mean, mm)\n"


def render(dir_: Path, policies: List[str], splits: List[str], envs: List[str], reference: str) -> str:
    out: List[str] = []
    for s in splits:
        out.append(f"### {s}\n\n" + table(dir_, policies, s, envs, reference) + "\n")
    return "\n".join(out)


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="hdc_training.results", description=__doc__.split("\n\n")[0])
    ap.add_argument("--dir", type=Path)
    ap.add_argument("--by-latency", nargs="+", type=Path, metavar="JSON", help="latency bins of these hdc-eval runs")
    ap.add_argument("--bin-ms", type=float, default=20.0)
    ap.add_argument("--by-dr", nargs="+", type=Path, metavar="JSON", help="falls against the DR samples of these runs")
    ap.add_argument("--top", type=int, default=8, help="--by-dr: how many DR values to list")
    ap.add_argument("--cross", help="--by-dr: the DR value to cross with the latency (default: the strongest)")
    ap.add_argument("--policies", default="oracle,h1-3point,h1-full")
    ap.add_argument("--splits", default="val,holdout")
    ap.add_argument("--envs", default="clean,dr,dr_noise")
    ap.add_argument("--reference", default="oracle")
    ap.add_argument("--summary", nargs="+", type=Path, metavar="JSON", help="one compact JSON row per run")
    ap.add_argument("--seeds", type=Path, metavar="SUMMARY", help="a --summary file of LABEL-SPLIT-ENV-sSEED.json runs: "
                    "mean ± sd over the seeds, one row per policy")
    ap.add_argument("--out", type=Path)
    a = ap.parse_args(argv)
    if sum(x is not None for x in (a.dir, a.by_latency, a.by_dr, a.summary, a.seeds)) != 1:
        print("hdc-results: error: give one of --dir (Table 1), --by-latency (latency bins), --by-dr (DR samples), "
              "--summary (compact rows) or --seeds (over seeds)", file=sys.stderr)
        return 2
    if not a.bin_ms > 0:
        print(f"hdc-results: error: --bin-ms must be > 0, got {a.bin_ms}", file=sys.stderr)
        return 2
    try:
        if a.summary:
            text = json.dumps(summary(a.summary), indent=1) + "\n"
        elif a.seeds:
            try:
                sm = json.loads(a.seeds.read_text())
            except (OSError, json.JSONDecodeError) as e:
                raise ValueError(f"{a.seeds}: cannot read ({e})") from e
            text = seeds_table(sm, a.policies.split(","), a.splits.split(","), a.envs.split(","))
        elif a.by_latency:
            text = latency_table(a.by_latency, a.bin_ms)
        elif a.by_dr:
            text = dr_table(a.by_dr, a.top, a.cross)
        else:
            text = render(a.dir, a.policies.split(","), a.splits.split(","), a.envs.split(","), a.reference)
    except ValueError as e:
        print(f"hdc-results: error: {e}", file=sys.stderr)
        return 2
    if a.out:
        a.out.write_text(text)
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
