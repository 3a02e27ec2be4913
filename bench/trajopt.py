"""Trajectory-optimisation benchmark (issues 3 and 19): the rigid-grasp flow-tracking problem solved by
d2f's structured Levenberg–Marquardt (``lm``), by NLopt L-BFGS (``lbfgs``, the earlier default) and —
when SciPy is installed — by SciPy's ``least_squares`` (trust-region reflective, ``trf``) on the same
residuals and Jacobian (`d2f.RigidGraspObjective.residuals`), an independent reference solver.

Problems: the synthetic benchmark (T = 192 video frames aligned to H = 64 steps, n = 200 points, 30 %
of entries invisible, a smooth motion about mid-range; 20 seeds), the same about the scenes' ready
pose, and three problems recorded from `d2f run` (bench/data/trajopt_<task>.npz, written by
bench/record_trajopt.py: non-oracle perception, the paper's weights). Prints per problem and solver
the median and p90 wall time of one call (one thread: the solvers are single-threaded), the
evaluations, the final mean point error and cost. Targets: lm ≤ 5 ms median and ≤ 0.1 mm on the
synthetic benchmark.

Run: make bench   (or .venv/bin/python bench/trajopt.py [--repeats 20] [--scipy-repeats 2])
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

import d2f
from d2f import _core, plan
from d2f.plan.synthetic import rigid_flow

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import describe  # noqa: E402

DATA = Path(__file__).resolve().parent / "data"
READY = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, np.pi / 4])  # scenes/*.yaml robot q
TASKS = ("bread_in_bowl", "open_oven", "open_drawer")


def problems(robot, repeats: int, frames: int, steps: int, points: int):
    """(name, list of (q0, points_tcp, target, visible)) — one entry per timed solve."""
    for name, center in (("synthetic", None), ("synthetic-ready", READY)):
        runs = []
        for seed in range(repeats):
            flow = rigid_flow(robot, frames=frames, n=points, hidden=0.3, seed=seed, center=center)
            target, vis = plan.time_align(flow.points, flow.visible, steps)
            runs.append((flow.q[0], flow.points_tcp, target, vis))
        yield name, runs
    for task in TASKS:
        path = DATA / f"trajopt_{task}.npz"
        if not path.exists():
            print(f"# {task}: {path.name} absent (bench/record_trajopt.py writes it); skipped")
            continue
        with np.load(path) as z:
            meta = json.loads(str(z["meta"]))
            p = (z["q0"], z["points_tcp"], z["target"], z["visible"])
        yield f"{task} (seed {meta['seed']})", [p] * repeats


def mean_error(robot, x, points_tcp, target, visible) -> float:
    """Mean over steps of the mean distance of visible grasped points to their targets [m]."""
    q = x.reshape(target.shape[0], -1)
    errs = []
    for t, qt in enumerate(q):
        if not visible[t].any():
            continue
        pose = robot.fk(qt)
        xh = points_tcp[visible[t]] @ pose[:3, :3].T + pose[:3, 3]
        errs.append(np.linalg.norm(xh - target[t, visible[t]], axis=1).mean())
    return float(np.mean(errs))


def solve_d2f(robot, p, algorithm):
    t0 = time.perf_counter()
    r = plan.optimize_rigid_grasp(robot, *p, algorithm=algorithm)
    return time.perf_counter() - t0, r.iterations, float(np.nanmean(r.mean_point_error)), r.cost.total, r.status.name


def solve_scipy(robot, p):
    from scipy.optimize import least_squares

    q0, points_tcp, target, visible = p
    t0 = time.perf_counter()
    obj = _core.RigidGraspObjective(robot, q0, points_tcp, target, visible, _core.RigidGraspOptions())
    x0 = obj.initial_guess()
    h = obj.steps
    lb, ub = np.tile(robot.lower, h), np.tile(robot.upper, h)
    x0 = np.clip(x0, lb, ub)
    res = least_squares(lambda x: obj.residuals(x), x0, jac=lambda x: obj.residuals(x, True)[1], bounds=(lb, ub),
                        method="trf", x_scale="jac")
    dt = time.perf_counter() - t0
    cost = float(res.fun @ res.fun)
    return dt, int(res.nfev), mean_error(robot, res.x, points_tcp, target, visible), cost, "converged" if res.status > 0 else "failed"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--scipy-repeats", type=int, default=2, help="SciPy solves per problem (seconds each); 0 = none")
    parser.add_argument("--frames", type=int, default=192)
    parser.add_argument("--steps", type=int, default=64)
    parser.add_argument("--points", type=int, default=200)
    args = parser.parse_args()

    robot = d2f.RobotModel.from_urdf(d2f.robots.path("franka_panda"), "panda_link0", "panda_grasptarget")
    try:
        import scipy  # noqa: F401
        have_scipy = args.scipy_repeats > 0
    except ImportError:
        have_scipy = False
        print("# SciPy absent: no least_squares reference (pip install scipy)")
    print(f"# d2f trajopt benchmark — synthetic: T = {args.frames} frames -> H = {args.steps} steps, n = {args.points} "
          f"points, 30 % invisible; {args.repeats} solves per row (SciPy: {args.scipy_repeats if have_scipy else 0})")
    print(f"# machine: {describe()}")
    print(f"{'problem':<28}{'solver':<16}{'median ms':>10}{'p90 ms':>9}{'evals':>7}{'mean err mm':>13}{'cost':>12}{'status':>11}")
    for name, runs in problems(robot, args.repeats, args.frames, args.steps, args.points):
        solvers = [("d2f lm", lambda p: solve_d2f(robot, p, "lm")), ("d2f lbfgs", lambda p: solve_d2f(robot, p, "lbfgs"))]
        if have_scipy:
            solvers.append(("scipy trf", lambda p: solve_scipy(robot, p)))
        for label, solve in solvers:
            chosen = runs[: args.scipy_repeats] if label.startswith("scipy") else runs
            rows = [solve(p) for p in chosen]
            times = [r[0] for r in rows]
            status = "/".join(sorted({r[4] for r in rows}))
            print(f"{name:<28}{label:<16}{np.median(times) * 1e3:10.2f}{np.percentile(times, 90) * 1e3:9.2f}"
                  f"{int(np.median([r[1] for r in rows])):7d}{np.median([r[2] for r in rows]) * 1e3:13.4f}"
                  f"{np.median([r[3] for r in rows]):12.5g}{status:>11}")
    print("# 'mean err': optimised mean distance of visible grasped points to their targets (median over solves);")
    print("# 'evals': objective evaluations (lm: linearisations; scipy: residual evaluations); all from the same")
    print("# rigid-IK initialisation, which the d2f times include.")


if __name__ == "__main__":
    main()
