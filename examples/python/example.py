"""A control loop from Python through the ctypes binding: the same loop as examples/c.

The robot is a kinematic stand-in held at the spec's home pose (no simulator) while the goal moves
both hands around a circle; the observation is the one the model was trained with (its goal set and
optional latency / prev_action terms, read from the file). Joint count, home pose, control period
and the hands' body indices come from the library's metadata queries (Robot.home_pose,
Robot.control_dt, Robot.body_names, Model.goal), as in the C example. Without --robot the spec is
robots/h1/h1.json as hdc.data_path finds it ($HDC_DATA_DIR, the installed share/hdc, the source tree).

    HDC_LIBRARY=build/libhdc.so /usr/bin/python3 examples/python/example.py MODEL.safetensors \\
        [--robot SPEC.json] [--ticks N] [--seed S]
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hdc  # noqa: E402

CIRCLE_R = 0.10  # m
CIRCLE_HZ = 0.5
CONTROL_LATENCY_S = 0.02  # the value a latency-term model is told (the C example's)


def goal_at(t: float, home_xyz: np.ndarray, hands: tuple) -> tuple:
    """Reference body positions and velocities at time t (the hands circle in the y-z plane).
    Computed with math.sin / math.cos (the C library's) so that the values equal the C example's."""
    pos, vel = home_xyz.copy(), np.zeros_like(home_xyz)
    w = 2.0 * math.pi * CIRCLE_HZ
    for b in range(2):
        phase = w * t + (0.0 if b == 0 else math.pi)
        i = hands[b]
        pos[i, 1] = home_xyz[i, 1] + CIRCLE_R * math.cos(phase)
        pos[i, 2] = home_xyz[i, 2] + CIRCLE_R * math.sin(phase)
        vel[i, 1] = -CIRCLE_R * w * math.sin(phase)
        vel[i, 2] = CIRCLE_R * w * math.cos(phase)
    return pos, vel


def control_loop(model: hdc.Model, robot: hdc.Robot, ticks: int, seed: int) -> tuple:
    """The loop on an open (possibly shared) model and robot, with this call's own obs builder and
    controller; returns (actions [ticks, action_dim] float32, per-tick latencies in s)."""
    info = model.info
    if info.action_dim != robot.num_joints:
        raise ValueError(f"the model has {info.action_dim} actions, the robot {robot.num_joints} joints")
    with hdc.ObsBuilder(robot, model=model) as builder, hdc.Controller(model, seed=seed) as ctl:
        goal = model.goal  # checked against the robot by ObsBuilder(robot, model=model)
        names = robot.body_names(goal)
        if "left_hand" not in names or "right_hand" not in names:
            raise ValueError(f"the {goal} body set has no left_hand / right_hand to move")
        hands = (names.index("left_hand"), names.index("right_hand"))  # H1: 0, 1 (3-point) or 20, 21 (full)
        # The stand-in state: the spec's home pose at rest; the IMU body gets the pelvis' orientation
        # (true at the H1's home pose, where the torso joint is 0).
        root_pos, root_quat, home_q = robot.home_pose()
        period = robot.control_dt  # 0.02 s for the H1
        if builder.has_latency:  # the model needs the robot's measured latency (here 20 ms)
            builder.set_latency(CONTROL_LATENCY_S)
        has_prev_action = builder.has_prev_action  # q before the first step, then each step's output
        if has_prev_action:
            builder.set_prev_action(home_q)
        home_xyz = robot.body_positions(goal, root_pos, root_quat, home_q)
        qd, gyro = np.zeros(robot.num_joints), np.zeros(3)
        actions = np.empty((ticks, info.action_dim), np.float32)
        latency = np.empty(ticks)
        for i in range(ticks):
            t = period * i
            ref_pos, ref_vel = goal_at(t + period, home_xyz, hands)  # for when the action acts
            t0 = time.perf_counter()
            obs = builder.build(root_pos, root_quat, home_q, qd, gyro, root_quat, ref_pos, ref_vel)
            if i == 0:
                ctl.reset(obs)
            ctl.step(obs, out=actions[i])
            if has_prev_action:
                builder.set_prev_action(actions[i])  # the next tick sees it
            latency[i] = time.perf_counter() - t0
        return actions, latency


def run(model_path: str, robot_path: str, ticks: int, seed: int) -> tuple:
    """Loads the model and robot and runs the loop; returns (actions, latencies, model info)."""
    with hdc.Model(model_path) as model, hdc.Robot(robot_path) as robot:
        actions, latency = control_loop(model, robot, ticks, seed)
        return actions, latency, model.info


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model")
    ap.add_argument("--robot", help="robot spec (default: robots/h1/h1.json found by hdc.data_path)")
    ap.add_argument("--ticks", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    try:
        robot = args.robot or hdc.data_path("robots/h1/h1.json")
        actions, latency, info = run(args.model, robot, args.ticks, args.seed)
    except hdc.Error as e:  # the library's message names the function and the file
        print(f"example.py: {e}", file=sys.stderr)
        return 1
    except ValueError as e:
        print(f"example.py: {args.model}: {e}", file=sys.stderr)
        return 1
    print(f"libhdc {hdc.version()}, model {args.model}: {info}")
    print(f"ticks {args.ticks}, tick latency p50 {1e6 * np.median(latency):.1f} us, max {1e6 * latency.max():.1f} us "
          "(Python + ctypes)")
    print("last action:", " ".join(f"{v:.9g}" for v in actions[-1]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
