"""Tests of the ctypes binding (examples/python/hdc.py) against the built libhdc.so.

Run by ctest ("examples: python binding") with HDC_LIBRARY (libhdc.so), HDC_C_EXAMPLE (the C
example, for the bit-identity check) and HDC_PROJECT_VERSION (CMake's project version) set.
"""
from __future__ import annotations

import json
import math
import os
import re
import struct
import subprocess
import sys

import numpy as np
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import example  # noqa: E402
import hdc  # noqa: E402

ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
MODEL = os.path.join(ROOT, "tests", "data", "h1_tiny_3point.safetensors")
TERMS_MODEL = os.path.join(ROOT, "tests", "data", "h1_tiny_full_terms.safetensors")
TINY = os.path.join(ROOT, "tests", "data", "parity", "tiny_x0.safetensors")  # obs 7, actions 3, T_o 2, T_a 4, N 8
SPEC = os.path.join(ROOT, "robots", "h1", "h1.json")
with open(SPEC) as _f:
    H1 = json.load(_f)  # the spec itself: what the metadata queries must return
HOME_ROOT_POS = np.array(H1["home_root_pos"], np.float64)  # (0, 0, 0.98)
HOME_QUAT = np.array(H1["home_root_quat_wxyz"], np.float64)
HOME_Q = np.array([j["home"] for j in H1["joints"]], np.float64)  # hip_pitch -0.4, knee 0.8, ankle -0.4


def test_version():
    v = hdc.version()
    assert re.fullmatch(r"\d+\.\d+\.\d+", v)
    if "HDC_PROJECT_VERSION" in os.environ:
        assert v == os.environ["HDC_PROJECT_VERSION"]


def test_model_info():
    with hdc.Model(MODEL) as m:
        i = m.info
        assert (i.obs_dim, i.action_dim, i.obs_horizon, i.action_horizon, i.num_levels, i.evals_per_tick) == \
            (71, 19, 2, 4, 8, 1)
    # num_params counts the network's tensors, not the norm.* statistics: count them from the header.
    with open(MODEL, "rb") as f:
        n = struct.unpack("<Q", f.read(8))[0]
        header = json.loads(f.read(n))
    header.pop("__metadata__")
    assert i.num_params == sum(math.prod(t["shape"]) for k, t in header.items() if not k.startswith("norm."))


def c_example_last_action(model: str, ticks: int, seed: int) -> np.ndarray:
    exe = os.environ.get("HDC_C_EXAMPLE")
    if not exe:
        pytest.skip("HDC_C_EXAMPLE (the built hdc-c-example) is not set")
    r = subprocess.run([exe, model, "--robot", SPEC, "--ticks", str(ticks), "--seed", str(seed)],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 0, r.stderr
    line = [s for s in r.stdout.splitlines() if s.startswith("last action:")][0]
    return np.array([float(v) for v in line.split(":")[1].split()], np.float32)  # %.9g round-trips float32


# The plain 3-point model, and a full-body one with the latency and prev_action terms (obs 271).
@pytest.mark.parametrize("model", [MODEL, TERMS_MODEL], ids=["3point", "full+terms"])
def test_controller_loop_bit_identical_to_c(model):
    actions, latency, info = example.run(model, SPEC, ticks=20, seed=3)
    assert actions.shape == (20, 19) and np.isfinite(actions).all()
    assert np.abs(actions - HOME_Q).max() < 1.0  # the test model's actions sit near home
    again, _, _ = example.run(model, SPEC, ticks=20, seed=3)
    assert np.array_equal(actions.view(np.uint32), again.view(np.uint32))
    other, _, _ = example.run(model, SPEC, ticks=20, seed=4)
    assert not np.array_equal(actions, other)  # the seed drives the sampling noise
    c = c_example_last_action(model, 20, 3)
    assert c.shape == (19,)
    assert np.array_equal(actions[-1].view(np.uint32), c.view(np.uint32))


def test_robot_metadata():
    with hdc.Robot(SPEC) as robot:
        assert robot.name == "unitree_h1" and robot.control_dt == 0.02 and robot.imu_body == "torso_link"
        assert robot.joint_names == [j["name"] for j in H1["joints"]]
        assert len(robot.joint_names) == 19 and robot.joint_names[0] == "left_hip_yaw_joint"
        limits = robot.joint_limits()
        for k in ("lower", "upper", "velocity", "effort"):
            assert limits[k].shape == (19,) and limits[k].tolist() == [float(j[k]) for j in H1["joints"]]
        assert (limits["lower"][3], limits["upper"][3], limits["velocity"][3], limits["effort"][3]) == \
            (-0.26, 2.05, 14.0, 300.0)  # left_knee_joint
        kp, kd = robot.joint_gains()
        assert kp.tolist() == [float(j["kp"]) for j in H1["joints"]] and kd.tolist() == [float(j["kd"]) for j in H1["joints"]]
        pos, quat, q = robot.home_pose()
        assert pos.tolist() == [0.0, 0.0, 0.98] and quat.tolist() == [1.0, 0.0, 0.0, 0.0]
        assert np.array_equal(q, HOME_Q) and q[[2, 3, 4]].tolist() == [-0.4, 0.8, -0.4]
        assert robot.body_names("3point") == ["left_hand", "right_hand", "head"]
        assert robot.body_names(hdc.BODIES_FULL) == H1["body_sets"]["full"]
        with pytest.raises(hdc.InvalidArgumentError, match=r"hdc_robot_joint_name: joint = 19 is outside \[0, 19\)") as e:
            robot.joint_name(19)
        assert e.value.status == hdc.E_INVALID_ARGUMENT and e.value.message == hdc.last_error()
        with pytest.raises(hdc.InvalidArgumentError, match=r"joint = -1 is outside"):
            robot.joint_name(-1)
        with pytest.raises(hdc.InvalidArgumentError, match=r"body = 3 is outside \[0, 3\) in the 3point set"):
            robot.body_name("3point", 3)
        with pytest.raises(hdc.InvalidArgumentError, match=r"joint = .* is outside \[-2147483648"):
            robot.joint_name(2 ** 32)  # would wrap to 0 in ctypes
    with pytest.raises(hdc.StateError, match="closed"):
        robot.home_pose()


def test_model_metadata(tmp_path):
    with hdc.Model(MODEL) as m, hdc.Model(TERMS_MODEL) as tm, hdc.Model(TINY) as bare:
        assert m.robot_name == "unitree_h1" and m.control_hz == 50.0 and m.goal == "3point"
        assert m.obs_terms == 0 and tm.goal == "full"
        assert tm.obs_terms == hdc.OBS_TERM_LATENCY | hdc.OBS_TERM_PREV_ACTION
        assert m.num_joints == 19 == m.info.action_dim
        assert m.joint_names == tm.joint_names == [j["name"] for j in H1["joints"]]
        with pytest.raises(hdc.InvalidArgumentError, match=r"hdc_model_joint_name: joint = 19 is outside \[0, 19\)"):
            m.joint_name(19)
        # A file without the optional sections: empty answers, no goal.
        assert bare.robot_name == "" and bare.control_hz == 0.0 and bare.obs_terms == 0
        assert bare.num_joints == 0 and bare.joint_names == []
        with pytest.raises(hdc.FormatError, match=r"hdc_model_goal: .*tiny_x0.safetensors.*has no \"observation.goal\""):
            bare.goal
    # A file whose observation.joints is not a list of strings loads (the list is only checked
    # against a robot), but its joint names are a FormatError naming the file.
    with open(MODEL, "rb") as f:
        n = struct.unpack("<Q", f.read(8))[0]
        header = json.loads(f.read(n))
        data = f.read()
    config = json.loads(header["__metadata__"]["hdc.config"])
    config["observation"]["joints"][4] = 7
    config["observation"]["goal"] = "hands"
    header["__metadata__"]["hdc.config"] = json.dumps(config)
    text = json.dumps(header).encode()
    bad = tmp_path / "bad_joints.safetensors"
    bad.write_bytes(struct.pack("<Q", len(text)) + text + data)
    with hdc.Model(bad) as b:
        assert b.num_joints == 0
        with pytest.raises(hdc.FormatError, match=r"bad_joints.safetensors.*\"observation.joints\" \[4\] is not a string"):
            b.joint_names
        with pytest.raises(hdc.FormatError, match=r"\"observation.goal\" is 'hands' \(expected 3point or full\)"):
            b.goal


def test_forward():
    with hdc.Model(TINY) as m:
        rng = np.random.default_rng(0)
        obs = rng.standard_normal((2, 7)).astype(np.float32)
        noisy = rng.standard_normal((4, 3))  # float64: converted
        levels = [2, 4, 6, 8]
        a, b = m.forward(obs, noisy, levels), m.forward(obs, noisy, levels)
        assert a.shape == (4, 3) and a.dtype == np.float32 and np.isfinite(a).all()
        assert np.array_equal(a, b)
        assert not np.array_equal(a, m.forward(obs, noisy, [8, 8, 8, 8]))
        with pytest.raises(hdc.InvalidArgumentError, match=r"levels\[3\] = 9") as e:
            m.forward(obs, noisy, [2, 4, 6, 9])
        assert e.value.status == hdc.E_INVALID_ARGUMENT and e.value.message == hdc.last_error()
        with pytest.raises(hdc.ShapeError, match="obs has 13 values, expected 14"):
            m.forward(obs.ravel()[:13], noisy, levels)
        obs[1, 3] = np.nan
        with pytest.raises(hdc.NonFiniteError, match=r"obs\[10\] is not finite"):
            m.forward(obs, noisy, levels)


def test_errors_raise_with_the_library_message():
    with pytest.raises(hdc.IoError) as e:
        hdc.Model("/nonexistent/m.safetensors")
    assert e.value.status == hdc.E_IO and "/nonexistent/m.safetensors" in str(e.value)
    assert e.value.message == hdc.last_error()
    assert isinstance(e.value, hdc.Error) and isinstance(e.value, OSError)
    with pytest.raises(hdc.FormatError, match="hdc.config"):
        hdc.Model(TINY.replace(".safetensors", ".cases.safetensors"))
    with pytest.raises(hdc.IoError, match="/nonexistent/h1.json"):
        hdc.Robot("/nonexistent/h1.json")

    m = hdc.Model(TINY)
    with pytest.raises(hdc.InvalidArgumentError, match="evals_per_tick"):
        hdc.Controller(m, evals_per_tick=3)  # must divide N / T_a = 2
    with pytest.raises(hdc.InvalidArgumentError, match="obs_clip"):
        hdc.Controller(m, obs_clip=0.0)
    ctl = hdc.Controller(m, seed=1)
    m.close()  # the controller keeps the model alive
    obs = np.linspace(-1, 1, 7)
    with pytest.raises(hdc.StateError, match="hdc_controller_reset"):
        ctl.step(obs)
    ctl.reset(obs)
    first = ctl.step(obs).copy()
    assert np.isfinite(first).all()
    bad = obs.copy()
    bad[2] = np.inf
    with pytest.raises(hdc.NonFiniteError, match="non-finite") as e:
        ctl.step(bad)
    assert e.value.status == hdc.E_NONFINITE
    with pytest.raises(hdc.ShapeError, match="obs has 6 values, expected 7"):
        ctl.step(obs[:6])
    with pytest.raises(hdc.ShapeError, match="out must be"):
        ctl.step(obs, out=np.empty(3, np.float64))
    ctl.close()
    ctl.close()  # twice is fine
    with pytest.raises(hdc.StateError, match="closed"):
        ctl.step(obs)
    with pytest.raises(hdc.StateError, match="closed"):
        m.forward(np.zeros(14), np.zeros(12), [0, 0, 0, 0])


def test_obs_builder_dims_and_layout():
    with hdc.Robot(SPEC) as robot:
        assert robot.num_joints == 19
        assert robot.num_bodies("3point") == 3 and robot.num_bodies("full") == 23
        three, full = hdc.ObsBuilder(robot, "3point"), hdc.ObsBuilder(robot, hdc.BODIES_FULL)
        with pytest.raises(hdc.InvalidArgumentError, match="'hands'"):
            hdc.ObsBuilder(robot, "hands")
        q = HOME_Q
        for b, goal, dim, nb in ((three, "3point", 71, 3), (full, "full", 251, 23)):
            assert b.dim == dim
            home = robot.body_positions(goal, HOME_ROOT_POS, HOME_QUAT, q)
            assert home.shape == (nb, 3)
            obs = b.build(HOME_ROOT_POS, HOME_QUAT, q, np.zeros(19), [0.1, 0.2, 0.3],
                          HOME_QUAT, home, np.zeros((nb, 3)))
            assert obs.shape == (dim,) and obs.dtype == np.float32
            assert np.array_equal(obs[:19], q.astype(np.float32))
            assert np.allclose(obs[38:41], [0.1, 0.2, 0.3]) and np.allclose(obs[41:44], [0, 0, -1])
            assert np.allclose(obs[44:44 + 3 * nb], 0, atol=1e-12)  # the goal is where the bodies are
            with pytest.raises(hdc.ShapeError, match="ref_pos has"):
                b.build(HOME_ROOT_POS, HOME_QUAT, q, np.zeros(19), np.zeros(3), HOME_QUAT,
                        home[:-1], np.zeros((nb, 3)))
            with pytest.raises(hdc.InvalidArgumentError, match="quaternion is zero"):
                b.build(HOME_ROOT_POS, np.zeros(4), q, np.zeros(19), np.zeros(3), HOME_QUAT, home,
                        np.zeros((nb, 3)))
        # A model's own builder, with the optional terms (latency, then the previous action).
        home = robot.body_positions("full", HOME_ROOT_POS, HOME_QUAT, q)
        args = (HOME_ROOT_POS, HOME_QUAT, q, np.zeros(19), [0.1, 0.2, 0.3], HOME_QUAT, home,
                np.zeros((23, 3)))
        with hdc.Model(TERMS_MODEL) as tm:
            lat = hdc.ObsBuilder(robot, model=tm)
            tm.check_obs_builder(lat)
        assert lat.dim == 271 and lat.num_bodies == 23
        assert lat.has_latency and lat.has_prev_action
        assert not (full.has_latency or full.has_prev_action or three.has_latency or three.has_prev_action)
        lat.set_latency(0.04)
        lat.set_prev_action(q + 0.1)
        o = lat.build(*args)
        assert np.array_equal(o[:251], full.build(*args)) and o[251] == np.float32(0.04)
        assert np.array_equal(o[252:], (q + 0.1).astype(np.float32))
        with pytest.raises(hdc.InvalidArgumentError, match=r"outside \[0, 1\] s"):
            lat.set_latency(-0.01)
        with pytest.raises(hdc.StateError, match="no latency term"):
            full.set_latency(0.04)
        with pytest.raises(hdc.StateError, match="no prev_action term"):
            full.set_prev_action(q)
        lat.close()
        three.close()
        full.close()


def test_faults_and_size_check():
    m = hdc.Model(MODEL)
    c = hdc.Controller(m, seed=1)
    obs = np.zeros(m.info.obs_dim, np.float32)
    c.reset(obs)
    a = c.step(obs)
    bad = obs.copy()
    bad[3] = np.nan
    with pytest.raises(hdc.NonFiniteError):
        c.step(bad)
    huge = np.full(m.info.obs_dim, 1e6, np.float32)
    assert np.isfinite(c.step(huge)).all()
    f = c.faults()
    assert f["nonfinite_obs"] == 1 and f["clipped_obs"] == 1 and a.shape == (19,)
    tight = hdc.Controller(m, seed=1, obs_clip=1e-3, action_clip=1e-3)  # every value clipped
    tight.reset(obs)
    for _ in range(3):
        tight.step(huge)
    f = tight.faults()
    assert f["clipped_obs"] == 4 and f["clipped_actions"] == 3
    robot = hdc.Robot(os.path.join(ROOT, "robots", "h1", "h1.json"))
    m.check_obs_builder(hdc.ObsBuilder(robot, "3point"))
    with pytest.raises(hdc.ShapeError, match="obs_dim is 71"):
        m.check_obs_builder(hdc.ObsBuilder(robot, "full"))
    assert hdc.ObsBuilder(robot, model=m).dim == 71  # the plain model's own builder
    with hdc.Model(TERMS_MODEL) as tm, pytest.raises(hdc.ShapeError, match="optional observation terms differ"):
        tm.check_obs_builder(hdc.ObsBuilder(robot, "full"))


def test_schedule_and_log():
    assert hdc.alpha_bar(0, 16) == 1.0
    assert hdc.posterior(5, 0, 16) == (1.0, 0.0, 0.0)
    got = []
    hdc.log_set(lambda level, message: got.append((level, message)))
    try:
        with pytest.raises(hdc.InvalidArgumentError, match="level 17"):
            hdc.alpha_bar(17, 16)
    finally:
        hdc.log_set(None)
    assert len(got) == 1 and got[0][0] == 0 and "level 17" in got[0][1]
    with pytest.raises(hdc.InvalidArgumentError):
        hdc.alpha_bar(17, 16)
    assert len(got) == 1  # removed


def test_api_surface_is_exported_documented_and_bound():
    """Every function of hdc.h: exported by libhdc.so (and nothing else is), documented in the
    header (a comment right above or after it), listed in docs/capi.md and bound here."""
    with open(os.path.join(ROOT, "capi", "hdc.h")) as f:
        header = f.read()
    decls = {}
    for m in re.finditer(r"HDC_API\s[^;]*?\b(hdc_\w+)\s*\([^;]*;(.*)", header):
        before = header[:m.start()].rstrip().splitlines()[-1].strip()
        decls[m.group(1)] = before.endswith("*/") or "/*" in m.group(2)
    assert len(decls) >= 24
    assert [n for n, documented in decls.items() if not documented] == []
    nm = subprocess.run(["nm", "-D", "--defined-only", hdc._lib._name], capture_output=True, text=True, check=True)
    exported = {line.split()[-1] for line in nm.stdout.splitlines() if line.split()[-2:-1] in (["T"], ["W"])}
    assert exported == set(decls)
    with open(os.path.join(ROOT, "docs", "capi.md")) as f:
        reference = f.read()
    assert [n for n in decls if n not in reference] == []
    with open(os.path.join(HERE, "hdc.py")) as f:
        binding = f.read()
    assert [n for n in decls if f'_sig("{n}"' not in binding] == []


def test_threads_share_model_and_robot():
    """The thread contract: one Model and one Robot shared by four threads, each with its own
    controller and obs builder (ctypes drops the GIL in each call, so they run concurrently);
    every thread's actions equal a single-threaded run with its seed."""
    import threading
    with hdc.Model(MODEL) as model, hdc.Robot(SPEC) as robot:
        alone = {seed: example.control_loop(model, robot, 30, seed)[0] for seed in range(4)}
        results, errors = {}, []

        def worker(seed: int) -> None:
            try:
                results[seed] = example.control_loop(model, robot, 30, seed)[0]
            except Exception as e:  # noqa: BLE001 - reported below
                errors.append(e)

        threads = [threading.Thread(target=worker, args=(s,)) for s in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    assert errors == []
    for seed in range(4):
        assert np.array_equal(results[seed].view(np.uint32), alone[seed].view(np.uint32))


def test_example_script():
    script = os.path.join(HERE, "example.py")
    r = subprocess.run([sys.executable, script, MODEL, "--robot", SPEC, "--ticks", "3"], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    last = [s for s in r.stdout.splitlines() if s.startswith("last action:")]
    assert len(last) == 1 and len(last[0].split(":")[1].split()) == 19
    r = subprocess.run([sys.executable, script, "/nonexistent/m.safetensors", "--robot", SPEC], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 1 and r.stderr.count("\n") == 1 and "/nonexistent/m.safetensors" in r.stderr


# ---- issue 27: integers that would wrap in ctypes, embedded NULs in paths -----------------------

WRAPS = [2 ** 32 + 9, -(2 ** 31) - 1, 2 ** 63, 2 ** 64 + 1]


@pytest.mark.parametrize("value", WRAPS)
def test_schedule_integers_are_range_checked_not_wrapped(value):
    # 2**32 + 9 would reach the C API as 9 (a valid level / num_levels) without the check.
    with pytest.raises(ValueError, match=r"level = .* is outside \[-2147483648, 2147483647\]"):
        hdc.alpha_bar(value, 16)
    with pytest.raises(ValueError, match=r"num_levels = .* is outside \[-2147483648, 2147483647\]"):
        hdc.alpha_bar(0, value)
    with pytest.raises(ValueError, match=r"frm = "):
        hdc.posterior(value, 0, 16)
    with pytest.raises(ValueError, match=r"to = "):
        hdc.posterior(5, value, 16)
    with pytest.raises(ValueError, match=r"beta_schedule = "):
        hdc.alpha_bar(0, 16, beta_schedule=value)
    with pytest.raises(hdc.InvalidArgumentError, match="must be an integer"):
        hdc.alpha_bar(1.5, 16)
    assert hdc.alpha_bar(0, 16) == 1.0  # in range: unchanged


def test_controller_seed_and_evals_per_tick_are_range_checked():
    with hdc.Model(TINY) as m:
        for seed in (-1, 2 ** 64, 2 ** 64 + 1):
            with pytest.raises(ValueError, match=r"seed = .* is outside \[0, 18446744073709551615\]"):
                hdc.Controller(m, seed=seed)
        for e in (2 ** 32 + 1, -1, 2 ** 31):  # 2**32 + 1 would wrap to a valid 1
            with pytest.raises(ValueError, match=r"evals_per_tick = .* is outside \[0, 2147483647\]"):
                hdc.Controller(m, evals_per_tick=e)
        with pytest.raises(ValueError, match="seed must be an integer"):
            hdc.Controller(m, seed=1.0)
        hdc.Controller(m, seed=2 ** 64 - 1, evals_per_tick=1).close()  # the bounds themselves are fine


def test_forward_levels_are_range_checked_not_wrapped():
    obs, noisy = np.zeros((2, 7), np.float32), np.zeros((4, 3), np.float32)
    with hdc.Model(TINY) as m:
        good = m.forward(obs, noisy, [2, 4, 6, 8])
        for bad in ([2, 4, 6, 2 ** 32 + 8], np.array([2, 4, 6, 2 ** 32 + 8], np.int64), [2, 4, -(2 ** 31) - 1, 8]):
            with pytest.raises(ValueError, match=r"levels\[[23]\] = .* is outside \[-2147483648, 2147483647\]"):
                m.forward(obs, noisy, bad)
        with pytest.raises(ValueError, match="levels must hold integers"):
            m.forward(obs, noisy, np.array([2.0, 4.0, 6.0, 8.0]))
        assert np.array_equal(good, m.forward(obs, noisy, np.array([2, 4, 6, 8], np.int64)))
        # +-FLT_MAX inputs: the library reports the non-finite output instead of OK.
        fmax = np.finfo(np.float32).max
        big_obs = np.where(np.arange(14) % 2, fmax, -fmax).astype(np.float32)
        big_noisy = np.where(np.arange(12) % 2, -fmax, fmax).astype(np.float32)
        with pytest.raises(hdc.NonFiniteError, match="overflow the network"):
            m.forward(big_obs, big_noisy, [2, 4, 6, 8])
        assert np.array_equal(good, m.forward(obs, noisy, [2, 4, 6, 8]))


def test_latency_outside_its_range_is_refused_and_later_builds_work():
    with hdc.Model(TERMS_MODEL) as m, hdc.Robot(SPEC) as robot, hdc.ObsBuilder(robot, model=m) as b:
        assert b.has_latency
        for v in (1e300, 3.5e38, 1.5, -1e-9, float("nan")):
            with pytest.raises(hdc.InvalidArgumentError, match=r"outside \[0, 1\] s"):
                b.set_latency(v)
        b.set_latency(1.0)


@pytest.mark.parametrize("path", [SPEC + "\0.txt", "\0", os.fsencode(SPEC) + b"\0x"])
def test_paths_with_an_embedded_nul_are_refused_not_truncated(path):
    # SPEC + "\0.txt" truncated at the NUL would load SPEC: it must be an error instead.
    with pytest.raises(ValueError, match="spec_json_path contains a NUL byte"):
        hdc.Robot(path)
    with pytest.raises(ValueError, match="path contains a NUL byte"):
        hdc.Model(path)
    with pytest.raises(ValueError, match="path contains a NUL byte"):
        hdc.Model(MODEL + "\0junk")
