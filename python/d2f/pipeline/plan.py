"""Stage "plan" of the pipeline: the part of the flow the hand holds, and the rigid-grasp plan that
makes the grasped part follow it (paper Sec. III-C, appendix "Rigid-Grasp Dynamics Model").

Robot-side only: flow points, the grasp and the robot model, all in the robot base frame.
"""

from __future__ import annotations

import numpy as np

__all__ = ["grasp_window", "hand_contact_frame", "plan_flow"]


def hand_contact_frame(flow_points, flow_visible, thumb, radius: float = 0.05) -> int | None:
    """The first frame at which the thumb comes within ``radius`` of the object's frame-0 points."""
    if thumb is None:
        return None
    p0 = flow_points[0, flow_visible[0]]
    for t, p in enumerate(thumb):
        if np.isfinite(p).all() and len(p0) and np.linalg.norm(p0 - p, axis=1).min() <= radius:
            return t
    return None


def _rigid_residual(a: np.ndarray, b: np.ndarray) -> float:
    """Median distance [m] left after the best rigid motion of points ``a`` (n, 3) onto ``b``."""
    ca, cb = a - a.mean(axis=0), b - b.mean(axis=0)
    U, _, Vt = np.linalg.svd(ca.T @ cb)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    R = Vt.T @ D @ U.T
    return float(np.median(np.linalg.norm(cb - ca @ R.T, axis=1)))


def grasp_window(flow_points, flow_visible, thumb, t_grasp: int, near: float = np.inf, leave: float = 0.03,
                 rigid_tol: float = 0.008):
    """Frames while the hand holds the object: from its grasp frame until the hand leaves the points
    that were within ``near`` of it (default: all; their median distance to the thumb grows by more
    than ``leave`` m), or those points no longer move as one rigid body (median residual of the best
    rigid fit to the grasp frame above ``rigid_tol`` m; fewer than 3 tracked). The rigid-grasp model
    holds only while the hand holds a rigid part (paper Sec. III-C). Returns (start, end), end exclusive."""
    T = flow_points.shape[0]
    if thumb is None or t_grasp is None or not np.isfinite(thumb[t_grasp]).all():
        return 0, T
    d0 = np.linalg.norm(flow_points[0] - thumb[t_grasp], axis=1)
    sel = flow_visible[0] & flow_visible[t_grasp] & (d0 <= near)
    if sel.sum() < 3:
        return t_grasp, T
    ref = np.linalg.norm(flow_points[t_grasp] - thumb[t_grasp], axis=1)
    for t in range(t_grasp + 1, T):
        v = sel & flow_visible[t]
        if v.sum() < 3 or _rigid_residual(flow_points[t_grasp, v], flow_points[t, v]) > rigid_tol:
            return t_grasp, t
        if not np.isfinite(thumb[t]).all():
            continue
        grow = np.linalg.norm(flow_points[t, v] - thumb[t], axis=1) - ref[v]
        if float(np.median(grow)) > leave:
            return t_grasp, t
    return t_grasp, T


def plan_flow(robot, q0, points, visible, steps: int, joint_plan: dict, **options):
    """``d2f.plan.plan_rigid_grasp``; where only its resampling IK fails (a branch jump) while the
    optimisation converged, the plan is timed through the optimiser's own configurations instead
    (continuous by construction; each step within ``joint_plan['velocity_scale']`` of the limits)."""
    from d2f import plan as d2fplan

    p = d2fplan.plan_rigid_grasp(robot, q0, points, visible, steps=steps, joint_plan=joint_plan, **options)
    if p.status != "ik_failed":
        return p
    qs = np.vstack([np.asarray(q0)[None], np.asarray(p.optimisation["q"])])
    dq = np.abs(np.diff(qs, axis=0))
    if dq.max() > 0.35 or not robot.within_limits(qs[-1]):
        return p
    vmax = np.asarray(robot.velocity_limits) * joint_plan.get("velocity_scale", 0.5)
    dt = np.maximum((dq / vmax).max(axis=1) * 1.5, 0.04)
    times = np.r_[0.0, np.cumsum(dt)]
    tcp = np.stack([robot.fk(q) for q in qs])
    meta = dict(p.metadata, joint_plan="the optimiser's configurations (the resampled IK jumped: " + p.message + ")")
    return d2fplan.Plan(times=times, waypoints=qs, tcp_poses=tcp, joint_names=list(robot.joint_names), status="ok",
                        message="", optimisation=p.optimisation, metadata=meta)
