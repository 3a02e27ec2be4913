"""Stage "plan" of the pipeline: the part of the flow the hand holds, and the rigid-grasp plan that
makes the grasped part follow it (paper Sec. III-C, appendix "Rigid-Grasp Dynamics Model").

Robot-side only: flow points, the grasp and the robot model, all in the robot base frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["INTERFACES", "GraspChoice", "grasp_plans", "grasp_rolls", "grasp_tilts", "grasp_window", "hand_contact_frame", "interface_track",
           "model_flow", "plan_flow", "plan_longest", "with_approach"]

INTERFACES = ("flow", "avdc", "rigvid")  # ours, and the paper's two baselines (Sec. IV, Table "Comparisons ...")


def hand_contact_frame(flow_points, flow_visible, thumb, radius: float = 0.05) -> int | None:
    """The first frame at which the thumb comes within ``radius`` of the object's frame-0 points."""
    if thumb is None:
        return None
    p0 = flow_points[0, flow_visible[0]]
    for t, p in enumerate(thumb):
        if np.isfinite(p).all() and len(p0) and np.linalg.norm(p0 - p, axis=1).min() <= radius:
            return t
    return None


def _kabsch(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rigid motion (R, t) taking points ``a`` (n, 3) onto ``b`` best in least squares (Kabsch)."""
    ca, cb = a.mean(axis=0), b.mean(axis=0)
    U, _, Vt = np.linalg.svd((a - ca).T @ (b - cb))
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    R = Vt.T @ D @ U.T
    return R, cb - R @ ca


def _rigid_residual(a: np.ndarray, b: np.ndarray) -> float:
    """Median distance [m] left after the best rigid motion of points ``a`` (n, 3) onto ``b``."""
    R, c = _kabsch(a, b)
    return float(np.median(np.linalg.norm(a @ R.T + c - b, axis=1)))


def grasp_window(flow_points, flow_visible, thumb, t_grasp: int, near: float = np.inf, leave: float = 0.03,
                 rigid_tol: float = 0.008):
    """Frames while the hand holds the object: from its grasp frame until the hand leaves the points
    that were within ``near`` of it (default: all; their median distance to the thumb grows by more
    than ``leave`` m), or those points no longer move as one rigid body (median residual of the best
    rigid fit to the grasp frame above ``rigid_tol`` m; fewer than 3 tracked). The rigid-grasp model
    holds only while the hand holds a rigid part (paper Sec. III-C). Without a ``thumb`` (None) only the
    rigidity test ends it; without ``t_grasp`` it is the whole flow. Returns (start, end), end exclusive."""
    T = flow_points.shape[0]
    if t_grasp is None:
        return 0, T
    has_thumb = thumb is not None and np.isfinite(thumb[t_grasp]).all()
    if not has_thumb:  # no hand to watch: the rigidity test alone ends the window
        thumb, near = None, np.inf
    d0 = np.linalg.norm(flow_points[0] - (thumb[t_grasp] if has_thumb else 0.0), axis=1)
    sel = flow_visible[0] & flow_visible[t_grasp] & (d0 <= near)
    if sel.sum() < 3:
        return t_grasp, T
    ref = np.linalg.norm(flow_points[t_grasp] - thumb[t_grasp], axis=1) if has_thumb else None
    for t in range(t_grasp + 1, T):
        v = sel & flow_visible[t]
        if v.sum() < 3 or _rigid_residual(flow_points[t_grasp, v], flow_points[t, v]) > rigid_tol:
            return t_grasp, t
        if not has_thumb or not np.isfinite(thumb[t]).all():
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


PREFIX_FRACTIONS = (1.0, 0.8, 0.65, 0.5, 0.35)


def seen_prefix(points: np.ndarray, visible: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The flow up to its last frame with a visible point. Frames after it hold nothing to follow (the
    part's tracks all lost or rejected: a door turned away from the camera); planned through, they
    leave the arm to the optimiser's other costs, which turn the wrist at will (paper Sec. III-C: the
    flow cost is what the end effector follows)."""
    seen = np.nonzero(np.asarray(visible).any(axis=1))[0]
    end = int(seen[-1]) + 1 if len(seen) else 1
    return points[:end], visible[:end]


def followed_share(plan, frames: int) -> float:
    """The share of ``frames`` flow frames a `plan_longest` plan follows (its prefix's length)."""
    return float(plan.metadata.get("flow_frames", frames)) / max(1, int(frames))


def grasp_plan_cost(plan, frames: int) -> tuple[float, bool]:
    """How well a grasp's `plan_longest` plan over ``frames`` flow frames does, to choose among grasps:
    100 if it is not ``ok``, plus its mean point error [m], plus 0.1 per share of the flow not followed
    (a plan that follows more of the flow first: 10 cm of point error for the whole flow); and whether
    it is good enough to stop looking (``ok``, within 1 cm, the whole flow)."""
    err = float(np.nanmean(plan.optimisation["mean_point_error"]))
    share = followed_share(plan, frames)
    cost = (0.0 if plan.success else 100.0) + err + 0.1 * (1.0 - share)
    return cost, bool(plan.success and err < 0.01 and share == 1.0)


@dataclass
class GraspChoice:
    """One grasp tried by `grasp_plans`: its TCP pose ``pose`` (4, 4; the candidate or its flip), the
    pre-grasp ``pre`` 10 cm back along its approach, their IK solutions ``q_pre`` and ``q_grasp``, its
    ``index`` in the grasp set, the `plan_longest` plan from ``q_grasp`` (None when the planner refused
    the flow) and the ``cost`` it was ranked by (`grasp_plan_cost` plus 0.01 per rad of the pre-grasp
    from the start)."""

    pose: np.ndarray
    pre: np.ndarray
    q_pre: np.ndarray
    q_grasp: np.ndarray
    index: int
    plan: object
    cost: float

    @property
    def works(self) -> bool:
        """Its flow-following plan is ``ok`` (a cost under 1: 100 is added to a plan that is not)."""
        return self.plan is not None and self.cost < 1.0


LINE_JUMP_RAD = 0.6  # a joint moving more than this between two IK solutions along a TCP line: a flip


def tcp_line_ik(robot, pose_from, pose_to, q_seed, steps: int = 8, q_from=None) -> np.ndarray:
    """Joint configurations along a straight TCP line from ``pose_from`` to ``pose_to`` (the
    orientation of ``pose_to`` throughout), each IK seeded by the previous one (``q_seed`` first):
    (steps, 7), starting with ``q_from`` (default ``q_seed``). Raises ValueError naming the problem
    when a point has no IK solution or a joint jumps more than `LINE_JUMP_RAD` between neighbours
    (a configuration flip: the arm would swing through the scene, not move along the line)."""
    q = np.asarray(q_seed, dtype=np.float64)
    qs = [np.asarray(q if q_from is None else q_from, dtype=np.float64)]
    a, b = np.asarray(pose_from, dtype=np.float64), np.asarray(pose_to, dtype=np.float64)
    for s in np.linspace(0.0, 1.0, int(steps))[1:]:
        T = b.copy()
        T[:3, 3] = (1 - s) * a[:3, 3] + s * b[:3, 3]
        r = robot.ik(T, q)
        if not r.success:
            raise ValueError(f"no IK solution for the TCP at {np.round(T[:3, 3], 3).tolist()}")
        q = np.asarray(r.q)
        qs.append(q)
    qs = np.stack(qs)
    if np.abs(np.diff(qs, axis=0)).max() > LINE_JUMP_RAD:
        raise ValueError("the IK solutions along a straight TCP line jump (a configuration flip)")
    return qs


# IK seeds besides the start and the start with the shoulder turned to the grasp: the wrist and elbow
# elsewhere in their range (the 7th degree of freedom decides how far the wrist can turn with the part)
_SEED_MOVES = ((0, 0, 0, 0.4, 0, -0.8, 0), (0, 0, 0.6, 0, -0.6, -0.5, 0), (0, 0, -0.6, 0, 0.6, -0.5, 0))


def grasp_tilts(degrees=(30.0, -30.0)) -> list[np.ndarray]:
    """Right-multipliers of a grasp pose turning it about its closing axis (the TCP's y) by each of
    ``degrees``: the fingers stay on the same two sides of the handle while the approach leans. Held
    rigidly through a door's arc, a top-down grasp of the oven's bar reaches the arm's joint limits at
    16–42° while the same grasp turned 30° about its closing axis reaches 80° at every arc radius
    (measured with IK along the hinge circle; docs/notes/2026-12-15-interfaces-and-open-oven.md)."""
    out = []
    for d in degrees:
        a = np.radians(d)
        R = np.eye(4)
        R[0, 0], R[0, 2], R[2, 0], R[2, 2] = np.cos(a), np.sin(a), -np.sin(a), np.cos(a)
        out.append(R)
    return out


def grasp_rolls(degrees=(90.0, -90.0)) -> list[np.ndarray]:
    """Right-multipliers of a grasp pose turning it about its TCP x (the handle's length, the fingers
    closing across it) by each of ``degrees``: the fingers stay on two opposite faces of the bar while
    the approach turns about it — a top-down grasp of a door's bar becomes a front grasp (approach
    horizontal, fingers above and below the bar), which a door falling open does not drive into the
    table (the top-down hand's 20 cm width does, at about 60° on the oven)."""
    out = []
    for d in degrees:
        a = np.radians(d)
        R = np.eye(4)
        R[1, 1], R[1, 2], R[2, 1], R[2, 2] = np.cos(a), -np.sin(a), np.sin(a), np.cos(a)
        out.append(R)
    return out


MODEL_MIN_CONFIDENCE = 0.3  # a joint model below this confidence is not followed (the raw flow is)


def trusted_joint(articulation):
    """The flow's joint model when a plan may follow it (revolute or prismatic, confidence at least
    `MODEL_MIN_CONFIDENCE`), else None."""
    if articulation is None or articulation.kind not in ("revolute", "prismatic") or articulation.confidence < MODEL_MIN_CONFIDENCE:
        return None
    return articulation


def model_flow(articulation, flow_points: np.ndarray, *, step_deg: float = 2.0, step_m: float = 0.01,
               max_frames: int = 60):
    """The part's motion under its joint model (`d2f.flow.articulation.Articulation`, revolute or
    prismatic) as a flow to plan from: the part's frame-0 points (of ``flow_points`` (T, n, 3)) moved
    from q = 0 to the model's final opening ``q_final`` in even steps of ``step_deg`` [°] or
    ``step_m`` [m] (at most ``max_frames``), every point visible. The dream's timing is not kept (its
    slow start and the frames after release add nothing to follow); its extent is: the plan follows
    the model to the dream's final opening, also where the tracks were lost or untrusted.

    Returns (points (F, m, 3), visible (F, m), the part's point indices (m,)).
    @throws ValueError a free model (no joint), or a final opening not beyond the start."""
    art = articulation
    if art.kind not in ("revolute", "prismatic"):
        raise ValueError(f"expected a revolute or prismatic joint model, got {art.kind!r}")
    qf = float(art.q_final)
    if not np.isfinite(qf) or qf <= 0.0:
        raise ValueError(f"the joint model's final opening {qf} is not beyond the start: nothing to follow")
    step = np.radians(step_deg) if art.kind == "revolute" else step_m
    F = int(np.clip(np.ceil(qf / step), 2, max_frames - 1)) + 1
    idx = np.nonzero(art.part)[0]
    pts = art.motion(np.asarray(flow_points)[0, idx], np.linspace(0.0, qf, F))
    return pts, np.ones(pts.shape[:2], bool), idx


def grasp_plans(robot, grasps, points, visible, q_start, steps: int, joint_plan: dict, *, want: int = 3,
                tilts=(), tilt_ok=None, clearance=None, approach_ok=None, **options) -> list[GraspChoice]:
    """The grasps to try, best first: for each grasp in ``grasps.order`` (a `d2f.pipeline.grasp.GraspSet`)
    and each IK seed (``q_start``, it with the shoulder turned to the first grasp, and three wrist and
    elbow postures from each) the candidate and its flip whose pre-grasp has an IK solution and whose
    straight way in from it (`tcp_line_ik`, 6 points, as the executor moves it) neither fails nor flips,
    and the `plan_longest` plan of the flow (``points``/``visible``, robot base frame) from the grasp;
    per grasp the cheapest (`grasp_plan_cost`, then the nearer pre-grasp), stopping at one that follows
    the whole flow within 1 cm; no further grasps once ``want`` of them work. ``tilts``: further
    variants of each candidate (right-multipliers, `grasp_tilts`), tried after the candidate and its
    flip, each and its flip. Returns at most ``want``
    choices: those that work, the ones following the most of the flow first (in the order among
    equals), then the others by cost; empty when no grasp in the order is reachable. Used by ``d2f run``
    (`d2f.tasks.run`, which tries them in turn with the fingers' feel) and ``d2f plan``
    (`d2f.pipeline.run.plan_from_grasps`, which takes the first). ``clearance``: a callable (plan →
    the arm's least clearance [m], e.g. `d2f.pipeline.clearance.RobotClearance` above the table)
    ``tilt_ok``: a callable (grasp pose, tilt) → whether that variant applies to that grasp: a plan under 5 mm does not
    work (cost + 100). ``approach_ok``: a callable (TCP pose → bool) that a candidate must pass (e.g.
    approaching from the camera's side, not from inside the part)."""
    from d2f.pipeline.grasp import flipped

    q_start = np.asarray(q_start, dtype=np.float64)
    G0 = np.asarray(grasps.poses[grasps.chosen])
    facing = q_start.copy()
    facing[0] = np.arctan2(G0[1, 3], G0[0, 3])  # the shoulder turned towards the grasp
    seeds = [q_start, facing] + [base + np.asarray(d) for base in (q_start, facing) for d in _SEED_MOVES]
    found: dict[int, GraspChoice] = {}
    # IK from different seeds often lands on the same grasp configuration (27 % of the solves of an oven
    # run): its plan is planned once (keyed by the candidate and the configuration to 1e-4 rad)
    planned: dict[bytes, tuple] = {}
    for gi in grasps.order:
        if sum(f.works for f in found.values()) >= want:
            break  # enough grasps with a working plan to try
        pose = np.asarray(grasps.poses[gi], dtype=np.float64)
        done = False
        for seed_q in seeds:
            variants = [Tm for Tm in tilts if tilt_ok is None or tilt_ok(pose, Tm)]
            for cand in [pose, flipped(pose)] + [v for Tm in variants for v in (pose @ Tm, flipped(pose @ Tm))]:
                if approach_ok is not None and not approach_ok(cand):
                    continue
                pre = cand.copy()
                pre[:3, 3] -= 0.10 * cand[:3, 2]
                r_pre = robot.ik(pre, seed_q)
                if not r_pre.success:
                    continue
                try:  # the way in, as the executor moves it: a straight line that does not flip the arm
                    q_g = tcp_line_ik(robot, pre, cand, np.asarray(r_pre.q), steps=6)[-1]
                except ValueError:
                    continue
                q_pre = np.asarray(r_pre.q)
                key = np.round(cand, 6).tobytes() + np.round(q_g, 4).tobytes()
                if key not in planned:
                    try:
                        trial, _ = plan_longest(robot, q_g, points, visible, steps, joint_plan, **options)
                        plan_cost, done = grasp_plan_cost(trial, len(points))  # the whole flow followed first
                        if clearance is not None and clearance(trial) < 0.005:
                            plan_cost, done = plan_cost + 100.0, False  # the hand would meet the table
                    except ValueError:
                        trial, plan_cost, done = None, np.inf, False
                    planned[key] = (trial, plan_cost, done)
                trial, plan_cost, done = planned[key]
                cost = plan_cost + 0.01 * float(np.abs(q_pre - q_start).sum())  # then the nearer pre-grasp
                if gi not in found or cost < found[gi].cost:
                    found[int(gi)] = GraspChoice(cand, pre, q_pre, q_g, int(gi), trial, cost)
                if done:
                    break
            if done:
                break
    good = [found[gi] for gi in grasps.order if gi in found and found[gi].works]
    good.sort(key=lambda f: -followed_share(f.plan, len(points)))  # stable: the order among equals
    rest = sorted((f for f in found.values() if not f.works), key=lambda f: f.cost)
    return (good + rest)[:want]


def plan_longest(robot, q0, points, visible, steps: int, joint_plan: dict, *, max_error_m: float = 0.015,
                 min_frames: int = 4, planner=None, **options):
    """`plan_flow` over the longest prefix of the flow the arm can follow: the whole flow first, then
    80, 65, 50 and 35 % of its frames, until a plan is ``ok`` with a mean point error under
    ``max_error_m`` (the prefix a wrist at its joint limits cannot follow further is let go there).
    Returns (plan, frames used); the
    whole flow's plan when no prefix does better (its status says why). ``planner``: another planner
    of `plan_flow`'s signature (default `plan_flow`), e.g. `d2f.plan.transforms.plan_playback` with
    ``points``/``visible`` a baseline's transforms (F, 4, 4) and their ``ok`` (F,): the prefixes are
    taken along the first axis all the same."""
    planner = plan_flow if planner is None else planner
    T = int(points.shape[0])
    first = None
    for f in PREFIX_FRACTIONS:
        n = T if f == 1.0 else max(min_frames, int(round(f * T)))
        if n >= T and f != 1.0:
            continue
        try:
            p = planner(robot, q0, points[:n], visible[:n], steps, joint_plan, **options)
        except ValueError:
            if f == 1.0:
                raise
            continue
        err = float(np.nanmean(p.optimisation["mean_point_error"]))
        p.metadata["flow_frames"] = n
        if first is None:
            first = (p, n)
        if p.success and err <= max_error_m:
            if n < T:
                p.metadata["prefix"] = f"the first {n} of {T} flow frames (the rest beyond the arm's reach)"
            return p, n
    return first


def rigid_inliers(points: np.ndarray, visible: np.ndarray, *, tol_m: float = 0.012, hypotheses: int = 64,
                  min_points: int = 6, max_step_deg: float = 45.0, seed: int = 0) -> np.ndarray:
    """visible ∧ (the point moves with the part's dominant rigid motion): per frame, the rigid transform
    from frame 0 with the most points within ``tol_m`` (RANSAC over 3-point Kabsch fits, refit on its
    inliers); points farther from it are invisible there. The rigid-grasp model (paper Sec. III-C) moves
    the grasped part rigidly: a track that slid onto the hand or the background is not of the part.

    A frame whose motion cannot be trusted keeps no point (NovaPlan's switch rule, the anchor of the
    flow-health checks): fewer than ``min_points`` (6) inliers — three to five points fit some rigid
    motion whatever they are — or a rotation more than ``max_step_deg`` (45°) from the last trusted
    frame's. The plan then passes such frames on its smoothness (paper, Real-World Results: "the
    planned end-effector poses smoothly move between areas of high point visibility") and
    `seen_prefix` ends it at the last trusted frame."""
    T, n = visible.shape
    out = visible.copy()
    rng = np.random.default_rng(seed)
    R_last = np.eye(3)
    cos_step = np.cos(np.radians(max_step_deg))
    for t in range(1, T):
        m = np.nonzero(visible[0] & visible[t])[0]
        if len(m) < max(4, min_points):
            out[t] = False
            continue
        a, b = points[0, m], points[t, m]
        best = None
        for _ in range(hypotheses):
            s = rng.choice(len(m), 3, replace=False)
            if np.linalg.matrix_rank(a[s] - a[s].mean(axis=0), tol=1e-4) < 2:
                continue
            R, c = _kabsch(a[s], b[s])
            inl = np.linalg.norm(a @ R.T + c - b, axis=1) <= tol_m
            if best is None or inl.sum() > best.sum():
                best = inl
        if best is None or best.sum() < max(3, min_points):
            out[t] = False
            continue
        R, c = _kabsch(a[best], b[best])
        inl = np.linalg.norm(a @ R.T + c - b, axis=1) <= tol_m
        if inl.sum() < min_points or (np.trace(R @ R_last.T) - 1.0) / 2.0 < cos_step:
            out[t] = False  # too few points to trust, or a jump no part makes in one frame
            continue
        R_last = R
        out[t, m[~inl]] = False
    return out


# minimum-jerk rest-to-rest profile s(τ) = 10τ³ − 15τ⁴ + 6τ⁵: peak speed 1.875 Δ/T, peak acceleration
# (10/√3) Δ/T² — the approach's duration is the shortest that keeps both within the scaled limits
_MINJERK_V, _MINJERK_A = 1.875, 10.0 / np.sqrt(3.0)


def _min_jerk(qa: np.ndarray, qb: np.ndarray, vmax: np.ndarray, amax: np.ndarray, dt: float, min_s: float):
    """(times from 0, waypoints) of a joint-space minimum-jerk move qa → qb, sampled every ≈ ``dt`` s,
    lasting at least ``min_s``, within ``vmax`` and ``amax`` (per joint)."""
    d = np.abs(qb - qa)
    T = max(min_s, float(np.max(_MINJERK_V * d / vmax)), float(np.sqrt(np.max(_MINJERK_A * d / amax))))
    n = max(2, int(np.ceil(T / dt)) + 1)
    tau = np.linspace(0.0, 1.0, n)
    s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
    return tau * T, qa[None] + s[:, None] * (qb - qa)[None]


def with_approach(robot, plan, q0, via=(), *, speed: float = 0.3, acceleration_limits=None, dwell_s: float = 1.0,
                  tol: float = 1e-6, dt: float = 0.02):
    """``plan`` (a `d2f.plan.Plan` that starts at its first waypoint, e.g. the grasp configuration) made
    to start at the arm's current configuration ``q0``: joint-space minimum-jerk moves q0 → each of
    ``via`` (the pre-grasp) → the plan's first waypoint, timed within ``speed`` × the velocity and
    acceleration limits, a rest of ``dwell_s`` there (the gripper closes), then the plan unchanged
    (its times shifted; knots every ``dt`` s). A plan that already starts within ``tol`` [rad] of q0 is returned as it is.
    ``metadata["approach"]`` records the segments' times, so an executor knows when to close the
    gripper. Never a jump: the returned plan's first waypoint is q0 (issue 14)."""
    from d2f import robots
    from d2f.plan import Plan

    q0 = np.asarray(q0, dtype=np.float64)
    start = np.asarray(plan.waypoints[0])
    if q0.shape != start.shape or not np.isfinite(q0).all():
        raise ValueError(f"expected q0 with {start.size} finite values, got {np.ravel(q0).tolist()}")
    if np.max(np.abs(q0 - start)) <= tol:
        return plan
    if acceleration_limits is None:
        acceleration_limits = robots.limits("franka_panda")["acceleration"]
    vmax = np.asarray(robot.velocity_limits, dtype=np.float64) * speed
    amax = np.asarray(acceleration_limits, dtype=np.float64) * speed
    times, qs, marks, t = [0.0], [q0], [], 0.0
    for qb in [*(np.asarray(v, dtype=np.float64) for v in via), start]:
        if np.max(np.abs(qb - qs[-1])) <= tol:
            continue
        ts, seg = _min_jerk(qs[-1], qb, vmax, amax, dt, min_s=0.5)
        times += list(t + ts[1:])
        qs += list(seg[1:])
        t = times[-1]
        marks.append(round(t, 6))
    # at rest at the plan's start while the gripper closes, then the plan. The sampler is one C² spline
    # through all knots; where the pieces meet (rest → the plan's start, whose q̈ ≠ 0) it cannot follow a
    # jump in q̈ exactly, so every piece is given knots every ``dt`` s: the spline then departs from the
    # pieces only over a few ``dt`` near the joins (the plan's own waypoints stay knots, at their times).
    k = max(2, int(np.ceil(dwell_s / dt)))
    times += list(t + np.linspace(0.0, dwell_s, k + 1)[1:])
    qs += [start] * k
    t_follow = times[-1]
    pt = np.asarray(plan.times, dtype=np.float64) - plan.times[0]
    grid = np.union1d(pt, np.arange(0.0, pt[-1], dt))
    grid = grid[np.r_[True, np.diff(grid) > 1e-3]]  # no knots closer than 1 ms
    fq, _, _ = plan.sample(grid + plan.times[0])
    times = np.r_[times, t_follow + grid[1:]]
    qs = np.vstack([np.asarray(qs), fq[1:]])
    tcp = np.stack([robot.fk(q) for q in qs])
    n_pre = len(times) - (len(grid) - 1)
    meta = dict(plan.metadata)
    t_follow = float(t_follow)
    meta["approach"] = {"from_q0": np.round(q0, 6).tolist(), "waypoints": int(n_pre),
                        "segment_ends_s": [float(m) for m in marks], "grasp_at_s": round(t_follow - dwell_s, 6),
                        "close_gripper_s": [round(t_follow - dwell_s, 6), round(t_follow, 6)],
                        "follow_from_s": round(t_follow, 6),
                        "how": "joint-space minimum-jerk moves q0 -> pre-grasp -> grasp within "
                               f"{speed} x the velocity and acceleration limits, then a {dwell_s} s rest"}
    return Plan(times=times, waypoints=qs, tcp_poses=tcp, joint_names=list(plan.joint_names), status=plan.status,
                message=plan.message, optimisation=plan.optimisation, metadata=meta)


def interface_track(interface: str, flow, visible, frames, *, video_frames=None, depth_video=None, obs=None,
                    seed: int = 0):
    """A baseline interface's rigid transforms (`d2f.plan.transforms.TransformTrack`) at ``frames``
    (indices into the video; frame 0 first, the reference): ``"rigvid"`` from the 3D object ``flow``'s
    points with ``visible`` (T, n) (`d2f.plan.rigvid`); ``"avdc"`` from dense optical flow on
    ``video_frames`` inside the flow's mask on I0, lifted with ``depth_video`` (relative, aligned to D0;
    None: rigid mode, PnP against D0) and ``obs``'s D0 and camera (`d2f.plan.avdc`)."""
    frames = np.asarray(frames, dtype=np.int64)
    if interface == "rigvid":
        from d2f.plan.rigvid import rigvid_transforms

        return rigvid_transforms(flow.points[frames], visible[frames], seed=seed)
    if interface == "avdc":
        from d2f.plan.avdc import avdc_transforms

        track = avdc_transforms(video_frames, obs.depth, obs.camera, flow.mask, depth_video, seed=seed)
        return track.select(frames)
    raise ValueError(f"expected interface one of {', '.join(INTERFACES[1:])} (flow plans from the flow itself), got {interface!r}")
