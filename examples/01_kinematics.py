"""Load the Franka Panda, move it through a few poses, and print FK and IK results.

Run: `make demo` (or `.venv/bin/python examples/01_kinematics.py` after `make`).
"""

from __future__ import annotations

import numpy as np

import d2f


def main() -> None:
    robot = d2f.RobotModel.from_urdf(d2f.robots.path("franka_panda"), base="panda_link0", tip="panda_grasptarget")
    print(f"{robot.name}: {robot.dof} joints, {robot.base} -> {robot.tip}")
    print("  limits [rad]:", " ".join(f"[{lo:+.2f},{hi:+.2f}]" for lo, hi in zip(robot.lower, robot.upper)))

    poses = {
        "ready": [0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4],
        "reach forward": [0.0, 0.3, 0.0, -1.6, 0.0, 1.9, np.pi / 4],
        "reach left": [0.9, -0.2, 0.2, -2.0, 0.1, 1.8, 0.5],
        "low right": [-0.8, 0.5, -0.3, -2.2, 0.2, 2.6, 1.2],
    }
    rng = np.random.default_rng(0)
    print(f"\n{'pose':<14} {'TCP position [m]':<26} {'manip.':>7}  {'IK from perturbed seed':<40}")
    for name, q in poses.items():
        q = np.asarray(q)
        tcp = robot.fk(q)
        seed = np.clip(q + rng.normal(0.0, 0.3, robot.dof), robot.lower, robot.upper)
        result = robot.ik(tcp, seed)
        dp, da = d2f.pose_distance(robot.fk(result.q), tcp)
        ik = f"{result.status.name}, {result.iterations} it, {dp * 1e3:.1e} mm, {np.degrees(da):.1e} deg"
        pos = np.array2string(tcp[:3, 3], precision=3, floatmode="fixed", suppress_small=True)
        print(f"{name:<14} {pos:<26} {robot.manipulability(q):7.4f}  {ik}")
        if not result.success:
            raise SystemExit(f"IK failed for pose {name!r}: {result}")

    far = np.eye(4)
    far[:3, 3] = [1.5, 0.0, 0.5]
    result = robot.ik(far, np.asarray(poses["ready"]))
    print(f"\nA target 1.5 m away: {result.status.name} after {result.iterations} iterations "
          f"(residual {result.position_error:.3f} m) — a status, not an exception.")


if __name__ == "__main__":
    main()
