"""``d2f robot``: describe a shipped robot and check a configuration's FK."""

from __future__ import annotations

import argparse

import numpy as np

from d2f.cli import finite


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("robot", help="describe a robot shipped with d2f and print the FK of a configuration")
    p.add_argument("name", nargs="?", default="franka_panda")
    p.add_argument("--tip", default="panda_grasptarget")
    p.add_argument("--base", default="panda_link0")
    p.add_argument("--q", type=finite, nargs="+", help="joint configuration [rad]; default: mid-range")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import d2f

    robot = d2f.RobotModel.from_urdf(d2f.robots.path(args.name), args.base, args.tip)
    q = np.asarray(args.q if args.q else (robot.lower + robot.upper) / 2)
    pose = robot.fk(q)  # checks q before anything is printed
    print(f"{robot.name}: {robot.dof} joints, {robot.base} -> {robot.tip}")
    for name, lo, hi, v in zip(robot.joint_names, robot.lower, robot.upper, robot.velocity_limits):
        print(f"  {name:<22} [{lo:+.4f}, {hi:+.4f}] rad, {v:.3f} rad/s")
    np.set_printoptions(precision=4, suppress=True)
    print(f"FK({q.tolist()}):\n{pose}")
    return 0
