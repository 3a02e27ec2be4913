"""Plan a rigid-grasp motion that makes held points follow a 3D object flow.

A known smooth joint motion is turned into the flow of 200 points held by the gripper (30 % of the
entries hidden, as a tracker would lose them); the planner recovers a motion from the grasp
configuration alone, resamples it (1 cm / 20°), solves IK along it and times it within the Panda's
limits. Run: `.venv/bin/python examples/04_plan_rigid_grasp.py` after `make`.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

import d2f
from d2f import plan
from d2f.plan.synthetic import rigid_flow


def main() -> None:
    robot = d2f.RobotModel.from_urdf(d2f.robots.path("franka_panda"), "panda_link0", "panda_grasptarget")
    flow = rigid_flow(robot, frames=192, n=200, hidden=0.3, seed=1)
    print(f"flow: {flow.points.shape[0]} frames x {flow.points.shape[1]} points, "
          f"{100 * (1 - flow.visible.mean()):.0f} % hidden")

    p = plan.plan_rigid_grasp(robot, flow.q[0], flow.points, flow.visible, steps=64)
    opt = p.optimisation
    print(f"optimisation: {opt['status']} after {opt['iterations']} evaluations in {opt['solve_time'] * 1e3:.1f} ms, "
          f"mean point error {np.nanmean(opt['mean_point_error']) * 1e3:.2f} mm")
    print(f"joint plan: {p.status}, {len(p.times)} waypoints, {p.duration:.2f} s")
    true_end = robot.fk(flow.q[-1])
    dp, da = d2f.pose_distance(robot.fk(p.waypoints[-1]), true_end)
    print(f"final TCP vs. the true motion's: {dp * 1e3:.2f} mm, {np.degrees(da):.2f} deg")

    q, qd, _ = p.sample(np.linspace(0.0, p.duration, 5))
    for t, qt, vt in zip(np.linspace(0.0, p.duration, 5), q, qd):
        print(f"  t = {t:5.2f} s  q = {np.array2string(qt, precision=2, suppress_small=True)}  "
              f"|qd|max = {np.abs(vt).max():.2f} rad/s")

    with tempfile.TemporaryDirectory() as tmp:
        path = p.save(Path(tmp) / "plan.npz")
        assert plan.Plan.load(path).waypoints.shape == p.waypoints.shape
        print(f"saved and reloaded {path.name}")
    if not p.success:
        raise SystemExit(f"planning failed: {p.message}")


if __name__ == "__main__":
    main()
