#!/usr/bin/env python3
"""Writes the malformed-input corpus: one file per validation rule of each untrusted format
(safetensors + model check, hdc.config, robot spec JSON, URDF, motion CSV), plus
tests/fuzz/corpus/expected.tsv (kind, file, status, message fragment) that
tests/unit/test_malformed_corpus.cpp checks. The same folders seed the libFuzzer targets.

Standard library only. Usage: python3 tests/fuzz/make_corpus.py   (from the repository root)
"""
from __future__ import annotations

import json
import math
import os
import re
import shutil
import struct

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
OUT = os.path.join(ROOT, "tests", "fuzz", "corpus")
BASE_MODEL = os.path.join(ROOT, "tests", "data", "parity", "tiny_x0.safetensors")
rows: list[tuple[str, str, str, str]] = []


def put(kind: str, name: str, data: bytes, status: str, fragment: str) -> None:
    os.makedirs(os.path.join(OUT, kind), exist_ok=True)
    with open(os.path.join(OUT, kind, name), "wb") as f:
        f.write(data)
    rows.append((kind, name, status, fragment))


# ---- safetensors ------------------------------------------------------------------------

def split(blob: bytes) -> tuple[dict, bytes]:
    (n,) = struct.unpack("<Q", blob[:8])
    return json.loads(blob[8 : 8 + n]), blob[8 + n :]


def join(header: dict | str, data: bytes) -> bytes:
    h = header if isinstance(header, str) else json.dumps(header)
    hb = h.encode()
    return struct.pack("<Q", len(hb)) + hb + data


def tensors_in_order(header: dict) -> list[str]:
    names = [k for k in header if k != "__metadata__"]
    return sorted(names, key=lambda k: header[k]["data_offsets"][0])


def safetensors_cases() -> None:
    blob = open(BASE_MODEL, "rb").read()
    header, data = split(blob)
    first = tensors_in_order(header)[0]
    last = tensors_in_order(header)[-1]
    K = "safetensors"
    put(K, "valid.safetensors", blob, "ok", "")
    put(K, "too_short.safetensors", b"\x01\x02\x03", "format", "too short for the 8-byte header length")
    put(K, "header_over_limit.safetensors", struct.pack("<Q", 200 * 1024 * 1024) + b"{}", "format",
        "exceeds the limit")
    put(K, "header_past_eof.safetensors", struct.pack("<Q", 1000) + b"{}", "format", "header length 1000 exceeds")
    put(K, "header_wraparound.safetensors", struct.pack("<Q", 2**64 - 4) + b"{}" * 8, "format", "exceeds the limit")
    put(K, "header_not_brace.safetensors", join(" " + json.dumps(header), data), "format", "does not start with '{'")
    put(K, "header_bad_json.safetensors", join("{\"a\": [1, 2", data), "format", "not valid JSON")
    put(K, "header_duplicate_key.safetensors",
        join(json.dumps(header)[:-1] + ", \"" + first + "\": " + json.dumps(header[first]) + "}", data),
        "format", "duplicate key \"" + first + "\"")
    h = dict(header); h["__metadata__"] = dict(header["__metadata__"]); h["__metadata__"]["n"] = 5
    put(K, "metadata_not_string.safetensors", join(h, data), "format", "__metadata__[\"n\"] is not a string")
    h = dict(header); h[first] = dict(header[first]); h[first]["extra"] = 1
    put(K, "entry_unknown_field.safetensors", join(h, data), "format", "unknown field \"extra\"")
    h = dict(header); h[first] = {k: v for k, v in header[first].items() if k != "shape"}
    put(K, "entry_missing_shape.safetensors", join(h, data), "format", "missing field \"shape\"")
    h = dict(header); h[first] = dict(header[first], dtype="F64")
    put(K, "entry_bad_dtype.safetensors", join(h, data), "format", "unsupported dtype \"F64\"")
    h = dict(header); h[first] = dict(header[first], shape=[-1, 4])
    put(K, "entry_negative_shape.safetensors", join(h, data), "format", "is not an unsigned integer")
    h = dict(header); h[first] = dict(header[first], shape=[2**40, 2**40])
    put(K, "entry_shape_overflow.safetensors", join(h, data), "format", "overflows the element count")
    h = dict(header); h[first] = dict(header[first], data_offsets=[0])
    put(K, "entry_offsets_one_value.safetensors", join(h, data), "format", "data_offsets must be two unsigned integers")
    b, e = header[first]["data_offsets"]
    h = dict(header); h[first] = dict(header[first], data_offsets=[e, b])
    put(K, "entry_offsets_reversed.safetensors", join(h, data), "format", "end before they begin")
    h = dict(header); h[last] = dict(header[last], data_offsets=[header[last]["data_offsets"][0], len(data) + 4])
    put(K, "entry_offsets_past_data.safetensors", join(h, data), "format", "exceed the data section")
    h = dict(header); h[first] = dict(header[first], shape=[1])
    put(K, "entry_shape_size_mismatch.safetensors", join(h, data), "format", "needs")
    second = tensors_in_order(header)[1]
    h = dict(header)
    h[second] = dict(header[second], data_offsets=[header[second]["data_offsets"][0] - 4, header[second]["data_offsets"][1] - 4])
    put(K, "entry_overlap.safetensors", join(h, data), "format", "overlaps")
    put(K, "data_trailing_bytes.safetensors", join(header, data + b"\0\0\0\0"), "format", "bytes after the last tensor")
    # Model check (valid container, invalid model).
    h = {k: v for k, v in header.items() if k != "head.weight"}
    dropped = header["head.weight"]["data_offsets"]
    # Rebuild without the tensor's bytes so the container stays valid.
    hh, chunks, pos = {"__metadata__": header["__metadata__"]}, [], 0
    for name in tensors_in_order(header):
        if name == "head.weight":
            continue
        bb, ee = header[name]["data_offsets"]
        hh[name] = dict(header[name], data_offsets=[pos, pos + ee - bb])
        chunks.append(data[bb:ee]); pos += ee - bb
    put(K, "model_missing_tensor.safetensors", join(hh, b"".join(chunks)), "format", "missing tensor \"head.weight\"")
    del dropped, h
    hh = dict(header); hh["extra.weight"] = {"dtype": "F32", "shape": [1], "data_offsets": [len(data), len(data) + 4]}
    put(K, "model_unexpected_tensor.safetensors", join(hh, data + struct.pack("<f", 1.0)), "format",
        "unexpected tensor \"extra.weight\"")
    bb, ee = header["ln_f.weight"]["data_offsets"]
    bad = bytearray(data); bad[bb : bb + 4] = struct.pack("<f", math.nan)
    put(K, "model_nan_value.safetensors", join(header, bytes(bad)), "nonfinite", "tensor \"ln_f.weight\" has a non-finite value")
    n = header["ln_f.weight"]["shape"][0]
    hh = dict(header); hh["ln_f.weight"] = dict(header["ln_f.weight"], shape=[n // 2, 2])
    put(K, "model_wrong_shape.safetensors", join(hh, data), "shape", "ln_f.weight")
    hh = dict(header); hh["__metadata__"] = {k: v for k, v in header["__metadata__"].items() if k != "hdc.config"}
    put(K, "model_no_config.safetensors", join(hh, data), "format", "has no \"hdc.config\"")
    cfg = json.loads(header["__metadata__"]["hdc.config"])
    cfg["model"]["d_model"] = cfg["model"]["d_model"] * 2
    hh = dict(header); hh["__metadata__"] = dict(header["__metadata__"], **{"hdc.config": json.dumps(cfg)})
    put(K, "model_config_inconsistent.safetensors", join(hh, data), "shape", "obs_emb.weight")
    # INT8 weight-only (docs/design.md): the same model with I8 matrices and NAME.scale beside them.
    q = int8_model(header, data)
    put(K, "model_int8.safetensors", q, "ok", "")
    qh, qd = split(q)
    bb, ee = qh["head.weight.scale"]["data_offsets"]
    bad = bytearray(qd); bad[bb : bb + 4] = struct.pack("<f", 0.0)
    put(K, "model_int8_zero_scale.safetensors", join(qh, bytes(bad)), "format",
        "tensor \"head.weight.scale\"[0] = 0.000000 must be finite and > 0")
    qh2 = dict(qh); qh2["head.weight.scale"] = dict(qh["head.weight.scale"], dtype="I8", shape=[4 * qh["head.weight.scale"]["shape"][0]])
    put(K, "model_int8_scale_dtype.safetensors", join(qh2, qd), "format", "tensor \"head.weight.scale\" is I8, must be F32")


def int8_model(header: dict, data: bytes) -> bytes:
    """The F32 model as INT8 weight-only: each linear weight matrix I8 with its F32 NAME.scale."""
    tensors: dict[str, tuple[str, list, bytes]] = {}
    for name in tensors_in_order(header):
        e = header[name]
        bb, ee = e["data_offsets"]
        raw = data[bb:ee]
        if len(e["shape"]) != 2 or name.endswith("_pos_emb"):
            tensors[name] = (e["dtype"], e["shape"], raw)
            continue
        rows, cols = e["shape"]
        w = struct.unpack(f"<{rows * cols}f", raw)
        q, scales = bytearray(), []
        for r in range(rows):
            row = w[r * cols:(r + 1) * cols]
            m = max(abs(v) for v in row)
            sc = m / 127.0 if m > 0 else 1.0
            scales.append(sc)
            q += struct.pack(f"<{cols}b", *(max(-127, min(127, round(v / sc))) for v in row))
        tensors[name] = ("I8", e["shape"], bytes(q))
        tensors[name + ".scale"] = ("F32", [rows], struct.pack(f"<{rows}f", *scales))
    h, blobs, pos = {"__metadata__": header["__metadata__"]}, [], 0
    for name in sorted(tensors):
        dt, shape, raw = tensors[name]
        h[name] = {"dtype": dt, "shape": shape, "data_offsets": [pos, pos + len(raw)]}
        blobs.append(raw); pos += len(raw)
    return join(h, b"".join(blobs))


# ---- hdc.config -------------------------------------------------------------------------

def config_cases() -> None:
    header, _ = split(open(BASE_MODEL, "rb").read())
    base = json.loads(header["__metadata__"]["hdc.config"])
    K = "hdc_config"
    put(K, "valid.json", json.dumps(base).encode(), "ok", "")

    def case(name: str, mutate, status: str, fragment: str) -> None:
        c = json.loads(json.dumps(base))
        mutate(c)
        put(K, name + ".json", json.dumps(c).encode(), status, fragment)

    put(K, "not_json.json", b"{\"model\": ", "format", "not valid JSON")
    put(K, "not_object.json", b"[1, 2]", "format", "must be a JSON object")
    put(K, "number_overflow.json", b"{\"model\": 5E555}", "format", "not valid JSON")
    case("missing_section", lambda c: c.pop("schedule"), "format", "missing required section \"schedule\"")
    case("unknown_key", lambda c: c["model"].update(dropout=0.1), "format", "unknown key \"model.dropout\"")
    case("missing_key", lambda c: c["inference"].pop("primer"), "format", "missing key \"inference.primer\"")
    case("not_integer", lambda c: c["model"].update(d_model=32.5), "format", "model.d_model must be an integer")
    case("out_of_range", lambda c: c["model"].update(obs_dim=0), "format", "model.obs_dim")
    case("heads_not_dividing", lambda c: c["model"].update(n_heads=3), "format", "not divisible by model.n_heads")
    case("bad_prediction", lambda c: c["model"].update(prediction="v"), "format", "model.prediction must be")
    case("bad_beta_schedule", lambda c: c["schedule"].update(beta_schedule="cosine"), "format", "schedule.beta_schedule")
    case("levels_not_multiple", lambda c: c["schedule"].update(num_levels=c["model"]["action_horizon"] * 4 + 1),
         "format", "is not a multiple of model.action_horizon")
    case("evals_not_dividing", lambda c: c["inference"].update(evals_per_tick=3), "format", "inference.evals_per_tick")
    case("bad_primer", lambda c: c["inference"].update(primer="ones"), "format", "inference.primer")


# ---- robot spec + URDF ------------------------------------------------------------------

def robot_cases() -> None:
    spec_text = open(os.path.join(ROOT, "robots", "h1", "h1.json")).read()
    base = json.loads(spec_text)
    K = "robot_spec"
    put(K, "valid.json", spec_text.encode(), "ok", "")

    def case(name: str, mutate, fragment: str) -> None:
        c = json.loads(spec_text)
        mutate(c)
        put(K, name + ".json", json.dumps(c, indent=1).encode(), "format", fragment)

    put(K, "not_json.json", b"{\"robot\": \"h1\",", "format", "not valid JSON")
    # A number too large for a double: nlohmann throws out_of_range, not parse_error (found by fuzzing).
    put(K, "number_overflow.json", b"{\"sim_dt\": 5E555}", "format", "not valid JSON")
    case("missing_joints", lambda c: c.pop("joints"), ".joints")
    case("duplicate_joint", lambda c: c["joints"].__setitem__(1, dict(c["joints"][1], name=c["joints"][0]["name"])),
         "duplicate joint")
    case("limits_reversed", lambda c: c["joints"][0].update(lower=1.0, upper=-1.0), "lower must be below upper")
    case("home_outside_limits", lambda c: c["joints"][3].update(home=5.0), ".home")
    case("negative_gain", lambda c: c["joints"][0].update(kp=-1.0), "kp and kd must be >= 0")
    case("nonfinite_effort", lambda c: c["joints"][0].update(effort="inf"), "expected a number")
    case("sdk_motor_twice", lambda c: c["joints"][1].update(sdk_motor=c["joints"][0]["sdk_motor"]), "motor used twice")
    case("home_quat_not_unit", lambda c: c.update(home_root_quat_wxyz=[1, 1, 0, 0]), "not a unit quaternion")
    case("bad_rates", lambda c: c.update(sim_dt=0.05, control_dt=0.02), "need 0 < sim_dt <= control_dt")

    urdf = open(os.path.join(ROOT, "robots", "h1", "h1.urdf")).read()
    K = "urdf"
    put(K, "valid.urdf", urdf.encode(), "ok", "")
    put(K, "not_xml.urdf", b"<robot name='h1'><link", "format", "not a valid URDF")
    # A joint the spec lists but the URDF lacks (renamed in the URDF).
    put(K, "renamed_joint.urdf", urdf.replace('name="left_elbow_joint"', 'name="left_elbow2_joint"').encode(),
        "format", "left_elbow2_joint")
    m = re.search(r'(<joint name="left_knee_joint".*?<limit )([^/]*)/>', urdf, re.S)
    limit_changed = urdf[: m.start(2)] + re.sub(r'upper="[^"]*"', 'upper="2.5"', m.group(2)) + urdf[m.end(2) :]
    put(K, "limit_disagrees.urdf", limit_changed.encode(), "format", "left_knee_joint")
    no_limit = urdf[: m.start(1) + len(m.group(1)) - len("<limit ")] + urdf[m.end(0) :]
    put(K, "revolute_without_limit.urdf", no_limit.encode(), "format", "not a valid URDF")  # urdfdom itself rejects it
    m2 = re.search(r'(<joint name="left_knee_joint".*?<axis xyz=")([^"]*)"', urdf, re.S)
    bad_axis = urdf[: m2.start(2)] + "0 2 0" + urdf[m2.end(2) :]
    put(K, "axis_not_unit.urdf", bad_axis.encode(), "format", "axis is not a unit vector")
    del base


# ---- motion CSV -------------------------------------------------------------------------

def csv_cases() -> None:
    K = "motion_csv"
    home = [0, 0, -0.4, 0.8, -0.4] * 2 + [0] * 9
    good = [0.0, 0.0, 0.98, 0.0, 0.0, 0.0, 1.0] + home

    def line(vals) -> str:
        return ",".join(repr(float(v)) if not isinstance(v, str) else v for v in vals)

    ok = "\n".join(line(good) for _ in range(4)) + "\n"
    put(K, "valid.csv", ok.encode(), "ok", "")
    put(K, "empty.csv", b"", "format", "no frames")
    put(K, "too_few_columns.csv", (ok + line(good[:-1]) + "\n").encode(), "shape", ":5: 25 columns, expected 26")
    put(K, "too_many_columns.csv", (line(good + [0.0]) + "\n").encode(), "shape", ":1: 27 columns, expected 26")
    put(K, "not_a_number.csv", (ok + line(good[:9] + ["abc"] + good[10:]) + "\n").encode(), "format",
        ":5: column 10: 'abc' is not a number")
    put(K, "nan.csv", (line(good[:12] + ["nan"] + good[13:]) + "\n").encode(), "nonfinite", ":1: column 13: non-finite")
    put(K, "inf.csv", (ok + ok + line(good[:2] + ["inf"] + good[3:]) + "\n").encode(), "nonfinite", ":9: column 3")
    put(K, "zero_quaternion.csv", (line(good[:3] + [0, 0, 0, 0] + good[7:]) + "\n").encode(), "format",
        "zero quaternion")
    put(K, "non_unit_quaternion.csv", (ok + line(good[:3] + [0, 0, 0, 2] + good[7:]) + "\n").encode(), "format",
        ":5: column 4: quaternion norm")


# ---- issue 27, classes 4 and 6: integers that would wrap, finite but absurd values ---------------

def value_range_cases() -> None:
    """Each value a narrowing or an unbounded range would have let through (docs/reliability.md,
    "Value ranges")."""
    K = "motion_csv"
    home = [0, 0, -0.4, 0.8, -0.4] * 2 + [0] * 9
    good = [0.0, 0.0, 0.98, 0.0, 0.0, 0.0, 1.0] + home

    def line(vals) -> str:
        return ",".join(repr(float(v)) if not isinstance(v, str) else v for v in vals)

    ok = "\n".join(line(good) for _ in range(4)) + "\n"

    def with_value(col: int, value: str) -> str:  # col 1-based
        return line(good[: col - 1] + [value] + good[col:]) + "\n"

    put(K, "absurd_root_frame0.csv", (with_value(1, "1e308") + ok).encode(), "format",
        ":1: column 1: root position [m] 1e308 is outside [-1000, 1000]")
    put(K, "absurd_root_mid_motion.csv", (ok + with_value(3, "1e308") + ok).encode(), "format",
        ":5: column 3: root position [m] 1e308 is outside [-1000, 1000]")
    put(K, "absurd_root_negative.csv", (ok + with_value(2, "-1e3000")).encode(), "nonfinite", ":5: column 2")
    put(K, "absurd_joint.csv", (ok + with_value(12, "1e300")).encode(), "format",
        ":5: column 12: joint angle [rad] 1e300 is outside [-6.28319, 6.28319]")
    put(K, "absurd_joint_just_over.csv", (with_value(26, "-6.3") + ok).encode(), "format",
        ":1: column 26: joint angle [rad] -6.3 is outside")
    put(K, "absurd_quaternion.csv", (with_value(5, "1e308") + ok).encode(), "format",
        ":1: column 4: quaternion norm inf is not 1")
    put(K, "absurd_denormal_root.csv", (with_value(1, "4.9e-324") + ok).encode(), "ok", "")  # tiny is fine

    spec_text = open(os.path.join(ROOT, "robots", "h1", "h1.json")).read()
    K = "robot_spec"

    def spec_case(name: str, mutate, fragment: str) -> None:
        c = json.loads(spec_text)
        mutate(c)
        put(K, name + ".json", json.dumps(c, indent=1).encode(), "format", fragment)

    # 64-bit integers: 4294967305 would be 9 after a 32-bit narrowing.
    spec_case("wrap_sdk_motor", lambda c: c["joints"][0].update(sdk_motor=4294967305),
              ".joints[0].sdk_motor = 4294967305 is outside [0, 19]")
    spec_case("wrap_num_motors", lambda c: c["sdk"].update(num_motors=2 ** 32 + 20),
              ".sdk.num_motors = 4294967316 is outside [0, 1024]")
    spec_case("wrap_unused_motor", lambda c: c["sdk"].update(unused_motors=[2 ** 64 - 1]),
              ".sdk.unused_motors[0] = 18446744073709551615 is outside [0, 19]")
    spec_case("absurd_kp", lambda c: c["joints"][0].update(kp=1e300), ".joints[0].kp: 1e+300 is outside")
    spec_case("absurd_effort", lambda c: c["joints"][4].update(effort=1e308), ".joints[4].effort: 1e+308 is outside")
    spec_case("absurd_velocity", lambda c: c["joints"][4].update(velocity=1e12), ".joints[4].velocity: 1e+12 is outside")
    spec_case("absurd_limit", lambda c: c["joints"][2].update(lower=-1e9), ".joints[2].lower: -1e+09 is outside")
    spec_case("absurd_sim_dt", lambda c: c.update(sim_dt=1e-300), ".sim_dt: 1e-300 is outside [1e-05, 1]")
    spec_case("absurd_control_dt", lambda c: c.update(control_dt=1e300), ".control_dt: 1e+300 is outside [1e-05, 1]")
    spec_case("absurd_home_pos", lambda c: c["home_root_pos"].__setitem__(0, 1e308),
              ".home_root_pos[0]: 1e+308 is outside [-1000, 1000]")
    spec_case("absurd_sole_offset", lambda c: c["feet"]["sole_offset"].__setitem__(2, 1e6),
              ".feet.sole_offset[2]: 1e+06 is outside [-10, 10]")

    header, _ = split(open(BASE_MODEL, "rb").read())
    cfg = json.loads(header["__metadata__"]["hdc.config"])
    K = "hdc_config"
    for name, value in (("wrap_ffn_dim", 4294967305), ("wrap_ffn_dim_u64", 2 ** 64 - 1), ("wrap_ffn_dim_neg", -(2 ** 32) + 7)):
        c = json.loads(json.dumps(cfg))
        c["model"]["ffn_dim"] = value
        put(K, name + ".json", json.dumps(c).encode(), "format",
            f"model.ffn_dim = {value} is outside [-2147483648, 2147483647]")
    c = json.loads(json.dumps(cfg))
    c["inference"]["evals_per_tick"] = 2 ** 32 + 1  # would wrap to a valid 1
    put(K, "wrap_evals_per_tick.json", json.dumps(c).encode(), "format", "inference.evals_per_tick = 4294967297 is outside")


# ---- issue 27, classes 1-3: deep nesting, many entries, duplicate keys (the JSON intake) ---------

def json_intake_cases() -> None:
    """Inputs for the one JSON intake (hdc/json_intake.h): nesting deeper than kMaxJsonDepth = 64
    (200 KB of '[' overflowed the stack before), a header with many entries (its parse was
    quadratic), and duplicate keys inside hdc.config and the robot spec (the last one won)."""
    deep = "[" * 100000 + "]" * 100000  # 200 KB
    blob = open(BASE_MODEL, "rb").read()
    header, data = split(blob)
    first = tensors_in_order(header)[0]
    K = "safetensors"
    h = json.dumps({first: dict(header[first], shape="@")}).replace('"@"', deep)
    put(K, "deep_nesting_shape.safetensors", join(h, data), "format", "nesting deeper than 64 levels (the limit)")
    # 4000 extra zero-size tensors (each entry was rescanned per entry before): a valid container,
    # then the model check names the first unexpected one.
    hh = dict(header)
    for i in range(4000):
        hh["z%04d" % i] = {"dtype": "F32", "shape": [0], "data_offsets": [len(data), len(data)]}
    put(K, "many_entries.safetensors", join(hh, data), "format", "unexpected tensor \"z0000\"")
    entry = json.dumps(header[first])
    h = json.dumps(header).replace(entry, entry[:-1] + ", \"dtype\": " + json.dumps(header[first]["dtype"]) + "}", 1)
    put(K, "duplicate_key_in_entry.safetensors", join(h, data), "format", "duplicate key \"dtype\" in \"" + first + "\" at byte")
    cfg_text = header["__metadata__"]["hdc.config"]
    cfg = json.loads(cfg_text)
    twice = json.dumps(cfg).replace('"inference": {', '"inference": {"sampling": "deterministic", "sampling": "stochastic", ', 1)
    hh = dict(header); hh["__metadata__"] = dict(header["__metadata__"], **{"hdc.config": twice})
    put(K, "config_duplicate_sampling.safetensors", join(hh, data), "format",
        "hdc.config: duplicate key \"sampling\" in \"inference\" at byte")

    K = "hdc_config"
    put(K, "deep_nesting.json", ('{"model": ' + deep + "}").encode(), "format",
        "hdc.config: nesting deeper than 64 levels (the limit) at byte 73 in \"model[0]")
    put(K, "deep_observation.json", (json.dumps(cfg)[:-1] + ', "observation": ' + '{"a": ' * 1000 + "1" + "}" * 1000 + "}").encode(),
        "format", "nesting deeper than 64 levels (the limit)")
    put(K, "duplicate_sampling.json", twice.encode(), "format", "duplicate key \"sampling\" in \"inference\" at byte")
    put(K, "duplicate_section.json", (json.dumps(cfg)[:-1] + ', "model": ' + json.dumps(cfg["model"]) + "}").encode(),
        "format", "duplicate key \"model\" in the top-level object")

    spec_text = open(os.path.join(ROOT, "robots", "h1", "h1.json")).read()
    K = "robot_spec"
    put(K, "deep_nesting.json", ('{"robot": ' + deep + "}").encode(), "format",
        "nesting deeper than 64 levels (the limit) at byte 73 in \"robot[0]")
    spec = json.loads(spec_text)
    text = json.dumps(spec, indent=1)
    kp = '"kp": %s' % json.dumps(spec["joints"][3]["kp"])
    pos = [m.start() for m in re.finditer(re.escape(kp), text)]
    j3 = text.index('"name": "%s"' % spec["joints"][3]["name"])
    at = min(p for p in pos if p > j3)
    put(K, "duplicate_joint_key.json", (text[: at] + '"kp": 1.0, ' + text[at:]).encode(), "format",
        "duplicate key \"kp\" in \"joints[3]\" at byte")
    put(K, "duplicate_top_key.json", (text[:-1] + ', "robot": "h2"}').encode(), "format",
        "duplicate key \"robot\" in the top-level object")

    # The intake itself (tests/fuzz/fuzz_json_intake.cpp): small seeds of each rule.
    K = "json_intake"
    put(K, "valid.json", json.dumps({"a": [1, -2, 3.5, "x", True, None, {"b": {}}], "c": {"a": 1}}).encode(), "ok", "")
    put(K, "valid_depth_64.json", ("[" * 64 + "]" * 64).encode(), "ok", "")
    put(K, "depth_65.json", ("[" * 65 + "]" * 65).encode(), "format", "nesting deeper than 64 levels (the limit) at byte 64")
    put(K, "deep_objects.json", ('{"a":' * 2000).encode(), "format", "nesting deeper than 64 levels (the limit) at byte 320")
    put(K, "duplicate_top.json", b'{"a": 1, "a": 2}', "format", "duplicate key \"a\" in the top-level object at byte 9")
    put(K, "duplicate_nested.json", b'{"x": [{"k": 1}, {"k": 1, "k": 2}]}', "format", "duplicate key \"k\" in \"x[1]\" at byte 26")
    put(K, "duplicate_escaped.json", b'{"a": 1, "\\u0061": 2}', "format", "duplicate key \"a\" in the top-level object at byte 9")
    put(K, "trailing.json", b'{} x', "format", "not valid JSON")
    put(K, "number_overflow.json", b'[5E555]', "format", "not valid JSON")


def main() -> None:
    if os.path.isdir(OUT):
        shutil.rmtree(OUT)
    safetensors_cases()
    config_cases()
    robot_cases()
    csv_cases()
    value_range_cases()
    json_intake_cases()
    with open(os.path.join(OUT, "expected.tsv"), "w") as f:
        f.write("# kind\tfile\tstatus\tmessage fragment (written by tests/fuzz/make_corpus.py)\n")
        for r in rows:
            f.write("\t".join(r) + "\n")
    print(f"wrote {len(rows)} corpus files to {os.path.relpath(OUT, ROOT)}")


if __name__ == "__main__":
    main()
