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

`--problem FILE` solves one saved problem instead (issue 33: ../shared/bench/pyroki_ref/problem.npz,
keys q0, points_ee, P_ds, V_ds); when a reference_solutions.npz lies beside it (PyRoki's q_paper and
q_official), it also prints both costs term by term — d2f's and PyRoki's with the paper's weights —
at PyRoki's solutions and at d2f's. Target there: lm ≤ 5 ms median, ≤ 0.1 mm.

Run: make bench   (or .venv/bin/python bench/trajopt.py [--repeats 20] [--scipy-repeats 2] [--problem FILE])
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


def reference_problem(path: Path, repeats: int):
    """The saved problem at ``path`` as (name, runs), and its reference solutions {name: (H, N)} if any."""
    with np.load(path) as z:
        p = (z["q0"], np.ascontiguousarray(z["points_ee"]), z["P_ds"], z["V_ds"])
    refs = {}
    ref_path = path.parent / "reference_solutions.npz"
    if ref_path.exists():
        with np.load(ref_path) as z:
            refs = {k: z[k].astype(np.float64) for k in ("q_paper", "q_official") if k in z.files}
    return (path.parent.name, [p] * repeats), refs


def _so3_log(r: np.ndarray) -> np.ndarray:
    angle = np.arccos(np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0))
    w = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    return w * (0.5 if angle < 1e-9 else angle / (2.0 * np.sin(angle)))


def _se3_log(t: np.ndarray) -> np.ndarray:
    """(v, ω) of log(T) (jaxlie's order): v = V(ω)⁻¹ p."""
    w = _so3_log(t[:3, :3])
    angle = np.linalg.norm(w)
    k = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    v_inv = np.eye(3) - 0.5 * k
    if angle > 1e-9:
        v_inv += (1.0 - angle * np.sin(angle) / (2.0 * (1.0 - np.cos(angle)))) / angle**2 * k @ k
    return np.concatenate([v_inv @ t[:3, 3], w])


def pyroki_paper_cost(robot, q, points_tcp, target, visible, w_f=10.0, w_r=100.0, w_s=1.0, w_m=0.01) -> dict:
    """PyRoki's cost with the paper's weights, as the reference run built it (jaxls: each weight scales
    its residual, cost = Σ r²): flow w_f·(x̂ − P̃) per visible point, limits w_r·hinge, SE(3) pose
    smoothness w_s·log(T_{t−1}⁻¹ T_t) between consecutive steps, manipulability w_m / (m + 1e-6) with m
    the translational Yoshikawa measure. Returns the terms and their total."""
    c = dict(flow=0.0, reachability=0.0, smoothness=0.0, manipulability=0.0)
    poses = [robot.fk(qt) for qt in q]
    for t, (qt, pose) in enumerate(zip(q, poses)):
        xh = points_tcp @ pose[:3, :3].T + pose[:3, 3]
        c["flow"] += w_f**2 * float((((xh - target[t]) ** 2).sum(axis=1))[visible[t]].sum())
        hinge = np.maximum(0.0, robot.lower - qt) + np.maximum(0.0, qt - robot.upper)
        c["reachability"] += w_r**2 * float(hinge @ hinge)
        jp = robot.jacobian(qt)[:3]
        m = np.sqrt(max(0.0, np.linalg.det(jp @ jp.T)))
        c["manipulability"] += (w_m / (m + 1e-6)) ** 2
        if t > 0:
            xi = _se3_log(np.linalg.inv(poses[t - 1]) @ pose)
            c["smoothness"] += w_s**2 * float(xi @ xi)
    c["total"] = sum(c.values())
    return c


def d2f_cost(robot, q, p) -> dict:
    """d2f's cost (default options) at q, term by term: one objective per term with the other weights 0."""
    defaults = _core.RigidGraspOptions()
    c = {}
    for term, weight in (("flow", "w_f"), ("reachability", "w_r"), ("smoothness", "w_s"), ("manipulability", "w_m")):
        opts = _core.RigidGraspOptions()
        for other in ("w_f", "w_r", "w_s", "w_m"):
            setattr(opts, other, getattr(defaults, other) if other == weight else 0.0)
        obj = _core.RigidGraspObjective(robot, *p, opts)
        c[term] = obj.evaluate(np.ascontiguousarray(q, dtype=np.float64).ravel())[0]
    c["total"] = sum(c.values())
    return c


def print_costs(robot, p, refs: dict) -> None:
    """Both costs term by term at the reference solutions and at d2f's (lm, default options)."""
    q_d2f = np.asarray(plan.optimize_rigid_grasp(robot, *p).q)
    print("# costs term by term (d2f: its objective, default options; pyroki: the paper's costs as PyRoki's "
          "jaxls residuals, bench/trajopt.py pyroki_paper_cost)")
    print(f"{'solution':<14}{'mean err mm':>12}  {'cost':<8}{'flow':>12}{'reach':>10}{'smooth':>10}{'manip':>10}{'total':>11}")
    for name, q in list(refs.items()) + [("d2f lm", q_d2f)]:
        err = mean_error(robot, q.ravel(), p[1], p[2], p[3]) * 1e3
        for label, c in (("d2f", d2f_cost(robot, q, p)), ("pyroki", pyroki_paper_cost(robot, q, p[1], p[2], p[3]))):
            print(f"{name:<14}{err:12.4f}  {label:<8}{c['flow']:12.5g}{c['reachability']:10.4g}{c['smoothness']:10.5g}"
                  f"{c['manipulability']:10.5g}{c['total']:11.6g}")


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
    parser.add_argument("--problem", type=Path, help="solve this saved problem only (keys q0, points_ee, P_ds, V_ds), "
                        "and print both costs at its reference solutions when reference_solutions.npz lies beside it")
    args = parser.parse_args()

    robot = d2f.RobotModel.from_urdf(d2f.robots.path("franka_panda"), "panda_link0", "panda_grasptarget")
    try:
        import scipy  # noqa: F401
        have_scipy = args.scipy_repeats > 0
    except ImportError:
        have_scipy = False
        print("# SciPy absent: no least_squares reference (pip install scipy)")
    what = (f"{args.problem}" if args.problem is not None else
            f"synthetic: T = {args.frames} frames -> H = {args.steps} steps, n = {args.points} points, 30 % invisible")
    print(f"# d2f trajopt benchmark — {what}; {args.repeats} solves per row (SciPy: {args.scipy_repeats if have_scipy else 0})")
    print(f"# machine: {describe()}")
    refs = {}
    if args.problem is not None:
        problem, refs = reference_problem(args.problem, args.repeats)
        problem_list = [problem]
    else:
        problem_list = problems(robot, args.repeats, args.frames, args.steps, args.points)
    print(f"{'problem':<28}{'solver':<16}{'median ms':>10}{'p90 ms':>9}{'evals':>7}{'mean err mm':>13}{'cost':>12}{'status':>11}")
    for name, runs in problem_list:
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
    if refs:
        print_costs(robot, runs[0], refs)


if __name__ == "__main__":
    main()
