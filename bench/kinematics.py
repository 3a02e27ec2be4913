"""Kinematics benchmark: d2f RobotModel against Pinocchio on the same configurations.

Prints the median time per call of FK, FK+Jacobian and IK: through Python for both libraries, and
d2f's C++ engine alone (the bench_kinematics binary). Targets (issue 2, in C++): FK+Jacobian ≤ 2 µs,
IK ≤ 100 µs median. Pinocchio has no IK of its own; its column times the closed-loop IK loop of
Pinocchio's documentation (damped pseudo-inverse on log6) written in Python, on the same problems.

Run: make bench   (installs pin==4.1.0, a benchmark-only dependency)
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import d2f

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import describe  # noqa: E402

N_CONFIGS = 1000
REPEATS = 7


def median_per_call(fn, items, repeats=REPEATS) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for x in items:
            fn(x)
        times.append((time.perf_counter() - t0) / len(items))
    return float(np.median(times))


def median_single_call(fn, items) -> float:
    """Median over individual calls (IK time varies per problem: restarts make a long tail)."""
    times = []
    for x in items:
        t0 = time.perf_counter()
        fn(x)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def pinocchio_timings(urdf: Path, qs: np.ndarray, targets, seeds) -> dict[str, float] | None:
    try:
        import pinocchio as pin
    except ImportError:
        print("pinocchio is not installed (pip install pin==4.1.0): its column is left empty", file=sys.stderr)
        return None
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    frame = model.getFrameId("panda_grasptarget")
    # Our chain has 7 joints; the URDF's finger joints follow them in Pinocchio's q.
    nq = model.nq

    def full(q):
        out = pin.neutral(model)
        out[:7] = q
        return out

    fq = [full(q) for q in qs]

    def fk(q):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacement(model, data, frame)
        return data.oMf[frame]

    def fk_jac(q):
        pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
        return data.oMf[frame]

    lower, upper = model.lowerPositionLimit, model.upperPositionLimit

    def clik(problem):  # Pinocchio documentation's CLIK loop, with limit clamping
        target, seed = problem
        q = full(seed)
        target = pin.SE3(target[:3, :3], target[:3, 3])
        for _ in range(200):
            pin.forwardKinematics(model, data, q)
            pin.updateFramePlacement(model, data, frame)
            err = pin.log6(data.oMf[frame].actInv(target)).vector
            if np.linalg.norm(err) < 1e-6:
                break
            J = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL)
            v = J.T @ np.linalg.solve(J @ J.T + 1e-10 * np.eye(6), err)
            q = np.clip(pin.integrate(model, q, v), lower, upper)
        return q

    assert nq >= 7
    return {
        "fk": median_per_call(fk, fq),
        "fk_jacobian": median_per_call(fk_jac, fq),
        "ik": median_single_call(clik, list(zip(targets[:300], seeds[:300]))),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build-dir", default="build", help="CMake build folder holding bench/bench_kinematics")
    args = parser.parse_args()

    urdf = d2f.robots.path("franka_panda")
    robot = d2f.RobotModel.from_urdf(urdf, "panda_link0", "panda_grasptarget")
    rng = np.random.default_rng(0)
    qs = rng.uniform(robot.lower, robot.upper, size=(N_CONFIGS, 7))
    targets = [robot.fk(q) for q in qs]
    seeds = [q + rng.normal(0.0, 0.3, 7) for q in qs]

    ours = {
        "fk": median_per_call(robot.fk, qs),
        "fk_jacobian": median_per_call(robot.fk_jacobian, qs),
        "ik": median_single_call(lambda p: robot.ik(*p), list(zip(targets, seeds)) * 3),
    }
    ik_ok = sum(robot.ik(t, s).success for t, s in zip(targets, seeds))

    cpp: dict[str, float] = {}
    binary = Path(args.build_dir) / "bench" / "bench_kinematics"
    if binary.is_file():
        with tempfile.NamedTemporaryFile("w", suffix=".txt") as f:
            np.savetxt(f, qs)
            f.flush()
            out = subprocess.run([str(binary), str(urdf), f.name], capture_output=True, text=True, check=True).stdout
        for line in out.splitlines():
            key, value = line.split()
            if key.endswith("_ns"):
                cpp[key[:-3]] = float(value) * 1e-9
    else:
        print(f"{binary} not found (build with `make`): the C++ column is left empty", file=sys.stderr)

    pin_t = pinocchio_timings(urdf, qs, targets, seeds)

    def us(x):
        return f"{x * 1e6:9.2f}" if x is not None else "        —"

    print(f"# d2f kinematics benchmark — Franka Panda, {N_CONFIGS} random in-limit configurations")
    print(f"# machine: {describe()}")
    print(f"# d2f IK: {ik_ok}/{N_CONFIGS} converged from seeds perturbed by N(0, 0.3 rad)")
    print("# µs per call: FK and FK+Jacobian, median of 7 runs over all configurations; IK, median of single")
    print("# calls (Pinocchio's IK on the first 300 problems). ratio = Pinocchio (Python) / d2f (Python)")
    print(f"{'operation':<14}{'d2f C++':>10}{'d2f Python':>12}{'Pinocchio':>11}{'ratio':>8}  target (C++)")
    rows = [("FK", "fk", "—"), ("FK+Jacobian", "fk_jacobian", "≤ 2 µs"), ("IK", "ik", "≤ 100 µs")]
    for label, key, target in rows:
        p = pin_t[key] if pin_t else None
        ratio = f"{p / ours[key]:8.2f}" if p else "       —"
        print(f"{label:<14}{us(cpp.get(key)):>10}{us(ours[key]):>12}{us(p):>11}{ratio}  {target}")
    if "ik_p99" in cpp:
        print(f"# d2f C++ IK p99: {cpp['ik_p99'] * 1e6:.1f} µs (random restarts)")


if __name__ == "__main__":
    main()
