"""Rigid-grasp planning: the C++ optimiser and joint planner behind keyword arguments, and the whole
chain from a 3D object flow to an executable `Plan` (paper Sec. III-C "Real-World Domain", appendix
"Real World Planning Details")."""

from __future__ import annotations

from typing import Any

import numpy as np

from d2f import _core
from d2f._options import make_options
from d2f._arrays import count, real_array
from d2f.plan.align import MAX_STEPS, time_align
from d2f.plan.plan import Plan

__all__ = ["optimize_rigid_grasp", "make_joint_plan", "plan_rigid_grasp"]


def optimize_rigid_grasp(robot, q0, points_tcp, target, visible, **options) -> _core.RigidGraspResult:
    """Optimise q_1..q_H so that points fixed in the TCP frame follow the target flow.

    ``points_tcp`` (n, 3) [m] in the TCP frame; ``target`` (H, n, 3) [m] in the robot frame;
    ``visible`` (H, n) bool. Keyword options are the fields of `RigidGraspOptions` (``w_f=10, w_r=100,
    w_s=1, w_m=0.01`` as in the paper; ``algorithm="lm"`` (the default: the structured Levenberg–Marquardt) or
    an NLopt one — ``"lbfgs"``, ``"slsqp"``, …; ``max_evaluations``, …).
    Raises ValueError on invalid input; other outcomes are the result's ``status``.
    """
    opts = make_options(_core.RigidGraspOptions, options, "optimize_rigid_grasp")
    points_tcp = np.ascontiguousarray(real_array(points_tcp, "points_tcp"))
    if points_tcp.ndim != 2 or points_tcp.shape[1] != 3:
        raise ValueError(f"expected points_tcp of shape (n, 3), got {points_tcp.shape}")
    visible = np.asarray(visible)
    if visible.dtype != np.bool_:
        raise ValueError(f"expected visible as bool, got {visible.dtype}")
    result = _core.optimize_rigid_grasp(robot, real_array(q0, "q0"), points_tcp, real_array(target, "target"), visible, opts)
    if result.status == _core.RigidGraspStatus.invalid_input:
        raise ValueError(result.message)
    return result


def make_joint_plan(robot, q0, tcp_poses, *, acceleration_limits=None, robot_name: str = "franka_panda",
                    min_distance: float = 0.01, min_angle: float = np.radians(20.0), velocity_scale: float = 0.5,
                    acceleration_scale: float = 0.5, max_joint_step: float = 0.5, path=None) -> _core.JointPlan:
    """Spline-fit and resample (paper: 1 cm / 20°) the TCP path from fk(q0) through ``tcp_poses``,
    solve IK along it, and time it within the velocity limits (URDF) and acceleration limits
    (``acceleration_limits`` or the robot's ``limits.json``), scaled by the given fractions. ``path``
    (H, N), the configurations reaching ``tcp_poses`` (the optimiser's q), seeds the IK so the
    waypoints stay on the optimised branch."""
    from d2f import robots

    opts = _core.JointPlanOptions()
    if acceleration_limits is None:
        acceleration_limits = robots.limits(robot_name)["acceleration"]
    opts.acceleration_limits = real_array(acceleration_limits, "acceleration_limits")
    opts.resample = _core.ResampleOptions(min_distance=min_distance, min_angle=min_angle)
    opts.velocity_scale = velocity_scale
    opts.acceleration_scale = acceleration_scale
    opts.max_joint_step = max_joint_step
    path = np.zeros((0, 0)) if path is None else real_array(path, "path")
    plan = _core.make_joint_plan(robot, real_array(q0, "q0"), real_array(tcp_poses, "tcp_poses"), opts, path)
    if plan.status == _core.JointPlanStatus.invalid_input:
        raise ValueError(plan.message)
    return plan


def plan_rigid_grasp(robot, q0, points, visible, *, steps: int = 64, align: str = "uniform",
                     joint_plan: dict[str, Any] | None = None, **options) -> Plan:
    """From a grasp to an executable plan: attach the flow's frame-0 points to the TCP at q0, align the
    flow to ``steps`` plan steps, optimise, resample and time the motion.

    ``points`` (T, n, 3) and ``visible`` (T, n) are the object flow in the robot frame; q0 is the grasp
    configuration (the object held). Points not visible at frame 0 are not attached (their TCP-frame
    position is unknown). ``options`` go to `optimize_rigid_grasp`, ``joint_plan`` to `make_joint_plan`.
    """
    points = real_array(points, "points")
    visible = real_array(visible, "visible", bool)
    if points.ndim != 3 or points.shape[2] != 3 or visible.shape != points.shape[:2]:
        raise ValueError(f"expected points (T, n, 3) and visible (T, n), got {points.shape} and {visible.shape}")
    if points.shape[0] < 2:
        raise ValueError(f"need a flow of at least 2 frames, got {points.shape[0]}")
    count(steps, "steps", 1, MAX_STEPS)
    attached = visible[0].astype(bool)
    if attached.sum() == 0:
        raise ValueError("no flow point is visible at frame 0: nothing can be attached to the gripper")
    q0 = real_array(q0, "q0")
    tcp0 = robot.fk(q0)
    points_tcp = (points[0, attached] - tcp0[:3, 3]) @ tcp0[:3, :3]
    target, target_visible = time_align(points[:, attached], visible[:, attached].astype(bool), steps, align)
    result = optimize_rigid_grasp(robot, q0, points_tcp, target, target_visible, **options)
    jp = make_joint_plan(robot, q0, result.tcp_poses, **{"path": result.q, **(joint_plan or {})})
    return Plan.from_results(robot, q0, result, jp, metadata={"steps": steps, "align": align,
                                                                "attached_points": int(attached.sum())})
