"""Trajectory-optimisation benchmark (issue 3): T = 192 video frames aligned to H = 64 steps, n = 200
points, 30 % of entries invisible. Prints the median solve time over repeated solves (one thread; the
optimiser is single-threaded), evaluations and the final mean point error. Target: ≤ 20 ms median.

Run: make bench   (or .venv/bin/python bench/trajopt.py)
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import d2f
from d2f import plan
from d2f.plan.synthetic import rigid_flow

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import describe  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--frames", type=int, default=192)
    parser.add_argument("--steps", type=int, default=64)
    parser.add_argument("--points", type=int, default=200)
    args = parser.parse_args()

    robot = d2f.RobotModel.from_urdf(d2f.robots.path("franka_panda"), "panda_link0", "panda_grasptarget")
    print(f"# d2f trajopt benchmark — T = {args.frames} frames -> H = {args.steps} steps, n = {args.points} "
          f"points, 30 % invisible, {args.repeats} solves per row")
    print(f"# machine: {describe()}")
    print(f"{'initialisation':<16}{'algorithm':<12}{'median ms':>10}{'p90 ms':>9}{'evals':>7}{'mean err mm':>13}{'status':>12}")
    for init in ("rigid_ik", "hold"):
        for algorithm in ("lbfgs", "variable_metric") if init == "rigid_ik" else ("lbfgs",):
            times, evals, errs, status = [], [], [], set()
            for seed in range(args.repeats):
                flow = rigid_flow(robot, frames=args.frames, n=args.points, hidden=0.3, seed=seed)
                target, vis = plan.time_align(flow.points, flow.visible, args.steps)
                t0 = time.perf_counter()
                r = plan.optimize_rigid_grasp(robot, flow.q[0], flow.points_tcp, target, vis,
                                              initialisation=init, algorithm=algorithm)
                times.append(time.perf_counter() - t0)
                evals.append(r.iterations)
                errs.append(np.nanmean(r.mean_point_error))
                status.add(r.status.name)
            print(f"{init:<16}{algorithm:<12}{np.median(times) * 1e3:10.2f}{np.percentile(times, 90) * 1e3:9.2f}"
                  f"{int(np.median(evals)):7d}{np.median(errs) * 1e3:13.3f}{'/'.join(sorted(status)):>12}")
    print("# 'mean err' is the optimised mean distance of visible points to their targets (median over solves)")


if __name__ == "__main__":
    main()
