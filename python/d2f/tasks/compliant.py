"""Compliant, closed-loop pulling of an articulated part about its estimated joint (issue 28 item 4).

The rigid joint-space plan makes the hand follow the *estimated* arc exactly; a hinge a few millimetres
off that estimate then fights the grasp (on the oven the bar wedges the fingers open and the hand lets
go at 45-55 deg). Robots that open doors well pull compliantly and re-estimate as they go (Jain & Kemp,
"Pulling open doors and drawers", 2010; FlowBot3D): here the arm is torque-controlled by the C
controller's Cartesian impedance law (``d2f_cartesian_impedance_torque``, `<d2f/control.h>`) — stiff
along the estimated arc, soft across it, the force limited — so the hand slides onto the part's true
path; the hand's measured path (proprioception: forward kinematics of the joint encoders) refits the
axis as it moves; the reference advances at most ``lead`` ahead of the measured progress, so a part that
stops (a joint limit, the table) stops the pull (a stall) instead of loading the grasp; and the gripper's
width tells a slip. Nothing here reads the simulator's state of the part.

The paper (Sec. III-C) executes the optimised joint trajectory open loop; this is our deviation for
articulated parts, stated in docs/notes/2026-12-25-compliant-door-opening.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field, asdict

import numpy as np

from d2f import _core
from d2f.geometry import axis_angle
from d2f.plan.compliance import PullGains

__all__ = ["PullGains", "PullResult", "PushStart", "fit_circle_axis", "plan_push", "plan_regrasp", "pull_about_joint"]


@dataclass
class PullResult:
    """How a pull ended: ``status`` "reached" (the goal progress), "stalled" (the part stopped moving
    against the force limit), "slipped" (the fingers' width changed: the grasp let go) or "timeout";
    ``progress`` the hand's measured progress about the final axis [rad or m]; ``refits`` the axis
    updates from the hand's path; ``axis``/``origin`` the final estimate (base frame); the largest
    commanded force [N]; ``seconds`` of pulling."""

    status: str
    progress: float
    goal: float
    refits: int
    axis: list
    origin: list
    max_force_n: float
    seconds: float
    clamped_share: float
    notes: list = field(default_factory=list)

    def to_dict(self) -> dict:
        d = asdict(self)
        for k in ("progress", "goal", "max_force_n", "seconds", "clamped_share"):
            d[k] = round(float(d[k]), 4)
        d["axis"] = [round(float(v), 5) for v in self.axis]
        d["origin"] = [round(float(v), 5) for v in self.origin]
        return d


def _rotvec(R: np.ndarray) -> np.ndarray:
    """The rotation vector of a rotation matrix (log map)."""
    c = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    th = float(np.arccos(c))
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if th < 1e-9:
        return 0.5 * w
    if np.pi - th < 1e-6:  # near a half turn: the axis from R + I
        M = R + np.eye(3)
        a = M[:, int(np.argmax(np.linalg.norm(M, axis=0)))]
        return th * a / np.linalg.norm(a)
    return th / (2.0 * np.sin(th)) * w


def fit_circle_axis(path: np.ndarray, axis0: np.ndarray, max_tilt_deg: float = 10.0):
    """A revolute joint from a hand path (k, 3) (Jain & Kemp's circle fit, in 3D): the plane of the path
    (its normal the axis, sign as ``axis0``; ``axis0`` kept when the plane tilts more than
    ``max_tilt_deg`` from it, as on short arcs), then the least-squares circle (Kasa) in that plane.
    Returns (axis, centre, radius, rms residual) or None for a degenerate path."""
    P = np.asarray(path, dtype=np.float64)
    if len(P) < 5:
        return None
    a0 = np.asarray(axis0, dtype=np.float64) / np.linalg.norm(axis0)
    c = P.mean(axis=0)
    _, s, Vt = np.linalg.svd(P - c)
    if s[1] < 1e-4:  # a straight path: no circle
        return None
    n = Vt[2] * np.sign(Vt[2] @ a0 or 1.0)
    a = n if np.degrees(np.arccos(np.clip(n @ a0, -1, 1))) <= max_tilt_deg else a0
    u = np.cross(a, [1.0, 0, 0] if abs(a[0]) < 0.9 else [0, 1.0, 0])
    u /= np.linalg.norm(u)
    v = np.cross(a, u)
    x, y = (P - c) @ u, (P - c) @ v
    A = np.c_[x, y, np.ones_like(x)]
    sol, *_ = np.linalg.lstsq(A, x * x + y * y, rcond=None)
    cx, cy = sol[0] / 2, sol[1] / 2
    r2 = sol[2] + cx * cx + cy * cy
    if not np.isfinite(r2) or r2 <= 0:
        return None
    r = float(np.sqrt(r2))
    res = float(np.sqrt(np.mean((np.hypot(x - cx, y - cy) - r) ** 2)))
    return a, c + cx * u + cy * v, r, res


class _Joint:
    """The pull's current joint estimate: progress of a point about it and the motion by an amount."""

    def __init__(self, kind, axis, origin):
        self.kind, self.axis, self.origin = kind, np.asarray(axis, float) / np.linalg.norm(axis), np.asarray(origin, float)

    def motion(self, s: float) -> np.ndarray:
        T = np.eye(4)
        if self.kind == "revolute":
            R = axis_angle(self.axis, s)
            T[:3, :3], T[:3, 3] = R, self.origin - R @ self.origin
        else:
            T[:3, 3] = s * self.axis
        return T

    def progress(self, p0, p) -> float:
        if self.kind == "prismatic":
            return float((p - p0) @ self.axis)
        r0, r = p0 - self.origin, p - self.origin
        r0 = r0 - (r0 @ self.axis) * self.axis
        r = r - (r @ self.axis) * self.axis
        return float(np.arctan2(np.cross(r0, r) @ self.axis, r0 @ r))

    def frame(self, p) -> np.ndarray:
        """Columns: along the motion at p, across it (radial or sideways), along the axis."""
        if self.kind == "revolute":
            radial = p - self.origin
            radial -= (radial @ self.axis) * self.axis
            nr = np.linalg.norm(radial)
            radial = radial / nr if nr > 1e-6 else np.cross(self.axis, [1.0, 0, 0])
            t = np.cross(self.axis, radial)
            t /= np.linalg.norm(t)
            return np.c_[t, np.cross(self.axis, t), self.axis]
        t = self.axis
        u = np.cross(t, [0, 0, 1.0] if abs(t[2]) < 0.9 else [1.0, 0, 0])
        u /= np.linalg.norm(u)
        return np.c_[t, u, np.cross(t, u)]

    def velocity(self, p, rate: float) -> np.ndarray:
        if self.kind == "revolute":
            return np.r_[rate * np.cross(self.axis, p - self.origin), rate * self.axis]
        return np.r_[rate * self.axis, np.zeros(3)]


def pull_about_joint(driver, articulation, goal: float, *, posture=None, gains: PullGains | None = None,
                     until_stopped: bool = False, time_limit: float | None = None, holding: bool = True) -> PullResult:
    """Pulls the grasped part about ``articulation`` (a `d2f.flow.Articulation`, base frame) by ``goal``
    [rad or m] from where it is now, compliantly and in closed loop (module docstring). ``posture``: a
    callable fraction in [0, 1] → (7,) joint posture for the null space (the rigid plan's configuration
    at that stage), default the start configuration. ``until_stopped``: go on past ``goal`` (by half of it
    at most) while the part still moves — a drawer pulled to its stop. The arm is back under its
    position motors, holding where it ended, when this returns. ``holding`` False: a push with closed
    fingers (no slip to feel; the hand meets the part on the way).

    @pre the gripper holds the part; the articulation is revolute or prismatic with ``goal`` > 0.
    @throws ValueError on a free articulation, a goal that is not finite and positive, or a NaN state."""
    if articulation.kind not in ("revolute", "prismatic"):
        raise ValueError(f"a compliant pull needs a revolute or prismatic joint, got {articulation.kind!r}")
    if not (np.isfinite(goal) and goal > 0):
        raise ValueError(f"the pull's goal must be finite and > 0, got {goal}")
    g = gains or PullGains()
    w, robot = driver.world, driver.robot
    dt = float(w.timestep)
    revolute = articulation.kind == "revolute"
    joint = _Joint(articulation.kind, articulation.axis, articulation.origin)
    radius0 = None
    speed, lead = (g.speed_rad, g.lead_rad) if revolute else (g.speed_m, g.lead_m)
    far = goal * (1.5 if until_stopped else 1.0)
    limit = time_limit if time_limit is not None else 2.0 * far / speed + 4.0
    q = np.asarray(w.robot_q, dtype=np.float64)
    T_start = np.asarray(robot.fk(q))
    q_start = q.copy()
    lo, hi = np.asarray(robot.lower, dtype=np.float64), np.asarray(robot.upper, dtype=np.float64)
    p_anchor, T_anchor = T_start[:3, 3].copy(), T_start.copy()  # the reference moves this pose by the joint
    done_before = 0.0   # progress made before the last refit (the anchor moved to the reference there)
    s_ref = 0.0         # the reference's progress since the anchor
    width0 = float(w.gripper_width)
    path, path_t = [T_start[:3, 3].copy()], [0.0]
    refits, max_f, clamped, n = 0, 0.0, 0, 0
    status, notes = "timeout", []
    window = int(round(0.6 / dt))
    hist: list[float] = []
    last_refit = 0.0
    steps = int(np.ceil(limit / dt))
    try:
        for k in range(steps):
            t = (k + 1) * dt
            q, qd = np.asarray(w.robot_q, dtype=np.float64), np.asarray(w.robot_qd, dtype=np.float64)
            if not (np.isfinite(q).all() and np.isfinite(qd).all()):
                raise FloatingPointError("the simulation became unstable during the pull")
            T, J = robot.fk_jacobian(q)
            T, J = np.asarray(T), np.asarray(J)
            p = T[:3, 3]
            made = done_before + joint.progress(p_anchor, p)
            hist.append(made)
            # the hand's path (every 20 ms), and the joint refit from it (Jain & Kemp) every 0.25 s
            if t - path_t[-1] >= 0.02:
                path.append(p.copy())
                path_t.append(t)
            if t - last_refit >= 0.25 and len(path) >= 8:
                last_refit = t
                new = _refit(joint, np.asarray(path), revolute, radius0)
                if new is not None:
                    if radius0 is None and revolute:
                        radius0 = float(np.linalg.norm(np.cross(joint.axis, p_anchor - joint.origin)))
                    # the reference continues from where it is, about the new estimate
                    T_ref = joint.motion(s_ref) @ T_anchor
                    done_before += s_ref
                    joint = new
                    T_anchor, p_anchor, s_ref = T_ref, T_ref[:3, 3].copy(), 0.0
                    made = done_before + joint.progress(p_anchor, p)
                    refits += 1
            # the reference: ahead of the measured progress by at most `lead`, up to the goal
            target = far if until_stopped else goal
            ahead = min(done_before + s_ref + speed * dt, made + lead, target)
            rate = (ahead - done_before - s_ref) / dt
            s_ref = max(s_ref, ahead - done_before)
            Td = joint.motion(s_ref) @ T_anchor
            e = np.r_[Td[:3, 3] - p, _rotvec(Td[:3, :3] @ T[:3, :3].T)]
            de = joint.velocity(Td[:3, 3], max(rate, 0.0)) - J @ qd
            frac = min(1.0, max(0.0, made / goal))
            q_null = np.asarray(posture(frac), dtype=np.float64) if posture is not None else q_start
            imp = g.impedance(joint.frame(p), len(q), slide=not revolute)
            tau, cl = imp.torque(J, e, de, q, qd, q_null)
            # the joint limits: a spring from inside the margin (the law's null space alone lets the
            # impedance drive the elbow or wrist into a limit where the arc needs it elsewhere)
            tau = tau + g.limit_stiffness * (np.maximum(0.0, lo + g.limit_margin - q) - np.maximum(0.0, q - (hi - g.limit_margin)))
            clamped += int(cl)
            n += 1
            f = np.linalg.norm(_force(g, joint.frame(p), e, de, slide=not revolute))
            max_f = max(max_f, f)
            w.set_robot_torques(tau)
            driver.step(1)
            # endings: the goal, a stall against the force limit, a slip
            width = float(w.gripper_width)
            if holding and (width - width0 > g.slip_width_m or width < 0.004):  # forced open, or closed on nothing
                status = "slipped"
                notes.append(f"gripper width {1000 * float(w.gripper_width):.1f} mm, closed at {1000 * width0:.1f} mm")
                break
            if made >= (goal if not until_stopped else far) - (0.01 if revolute else 0.002):
                status = "reached"
                break
            if len(hist) > window and made - hist[-window] < (0.017 if revolute else 0.003) and ahead >= min(target, made + 0.8 * lead) - 1e-9:
                status = "reached" if made >= goal - (0.02 if revolute else 0.004) else "stalled"
                if status == "reached":
                    notes.append("the part stopped past the goal")
                break
    finally:
        qe = np.asarray(w.robot_q, dtype=np.float64)
        if np.isfinite(qe).all():
            w.set_robot_targets(qe, np.zeros(len(qe)))  # hold here under the position motors: no jump
    p_end = np.asarray(robot.fk(np.asarray(w.robot_q)))[:3, 3]
    made = done_before + joint.progress(p_anchor, p_end)
    return PullResult(status=status, progress=made, goal=goal, refits=refits, axis=joint.axis.tolist(),
                      origin=joint.origin.tolist(), max_force_n=max_f, seconds=n * dt,
                      clamped_share=clamped / max(1, n), notes=notes)


def _force(g: PullGains, R, e, de, slide: bool = False) -> np.ndarray:
    """The commanded force (clamped) of the law, for the report."""
    k = np.asarray(g.slide_stiffness if slide else g.stiffness)
    d = np.asarray(g.slide_damping if slide else g.damping)
    f = R @ (k * (R.T @ e[:3]) + d * (R.T @ de[:3]))
    nf = np.linalg.norm(f)
    return f * min(1.0, g.force_limit / nf) if nf > 0 else f


def _refit(joint: _Joint, path: np.ndarray, revolute: bool, radius0):
    """A new joint estimate from the hand's path, or None while the path is too short or disagrees."""
    if revolute:
        span = abs(joint.progress(path[0], path[-1]))
        if span < np.radians(12.0):
            return None
        got = fit_circle_axis(path, joint.axis)
        if got is None:
            return None
        a, c, r, res = got
        r_model = float(np.linalg.norm(np.cross(joint.axis, path[0] - joint.origin)))
        # a circle through the hand's path within reason of the estimate: its radius within 30 %,
        # its centre within 4 cm, the path on it within 3 mm
        off = np.linalg.norm(np.cross(joint.axis, c - joint.origin))
        if res > 0.003 or not (0.7 * r_model <= r <= 1.3 * r_model) or off > 0.04:
            return None
        # the axis line through c (the point nearest the old origin), trusted by the arc's span: a
        # short arc's centre is poorly determined, so it is blended with the estimate (all of it by 60°)
        w = min(1.0, span / np.radians(60.0))
        o_fit = c + ((joint.origin - c) @ a) * a
        a_new = (1 - w) * joint.axis + w * a
        return _Joint("revolute", a_new / np.linalg.norm(a_new), (1 - w) * joint.origin + w * o_fit)
    d = path[-1] - path[0]
    if np.linalg.norm(d) < 0.03:
        return None
    c = path.mean(axis=0)
    _, _, Vt = np.linalg.svd(path - c)
    a = Vt[0] * np.sign(Vt[0] @ joint.axis or 1.0)
    if np.degrees(np.arccos(np.clip(a @ joint.axis, -1, 1))) > 10.0:
        return None
    return _Joint("prismatic", a, joint.origin)


@dataclass
class PushStart:
    """Where a push finish starts: the TCP pose ``start`` (base frame, the closed fingertips ``gap``
    behind the part's surface, pointing along its motion), the pre-push ``pre`` farther back, their IK
    solutions, the contact point's radius about the axis [m] and the opening the push is planned to."""

    start: np.ndarray
    pre: np.ndarray
    q_start: np.ndarray
    q_pre: np.ndarray
    radius: float
    gap: float
    to: float


def plan_push(robot, articulation, opening: float, goal: float, part_points0: np.ndarray, q_seed, *,
              clearance=None, gap: float = 0.07, step_deg: float = 4.0, min_gain_deg: float = 8.0) -> PushStart | None:
    """A push finish for a revolute part left open at ``opening`` [rad] short of ``goal``: the closed
    fingers on the part's inner face (the side its motion leaves behind), pushed about the axis. Contact
    points are tried from mid-radius outwards (the part's frame-0 points ``part_points0`` posed at
    ``opening``: radii at 45-85 % of the part's reach from the axis, near its middle along the axis), the
    hand's width along the hinge or across it; the first whose start, pre-push and every pose along the
    arc to ``goal`` have IK solutions without a jump, with ``clearance`` (callable (K, N) configurations
    → least height above the table [m]) at least 5 mm, is returned; else the one reaching farthest
    (``to``), at least ``min_gain_deg`` on; None when none does."""
    if articulation.kind != "revolute":
        return None
    a = np.asarray(articulation.axis, dtype=np.float64)
    a = a / np.linalg.norm(a)  # the contact frames below are built from it: exactly unit
    o = np.asarray(articulation.origin, dtype=np.float64)
    P = np.asarray(part_points0, dtype=np.float64)
    P = P[np.isfinite(P).all(axis=1)]
    if len(P) < 10 or not goal > opening:
        return None
    joint = _Joint("revolute", a, o)
    Pn = P @ joint.motion(opening)[:3, :3].T + joint.motion(opening)[:3, 3]
    rel = Pn - o
    h = rel @ a
    r = np.linalg.norm(rel - np.outer(h, a), axis=1)
    r_max = float(np.quantile(r, 0.95))
    h_mid, h_span = float(np.median(h)), float(np.quantile(h, 0.9) - np.quantile(h, 0.1))
    seeds = [np.asarray(q_seed, dtype=np.float64)]
    seeds += [seeds[0] + np.asarray(d) for d in ((0, 0, 0, 0.4, 0, -0.8, 0), (0, 0.3, 0, 0.3, 0, 0.3, 0),
                                                   (0, 0, 0.6, 0, -0.6, -0.5, 0), (0, 0, -0.6, 0, 0.6, -0.5, 0))]
    thetas = np.arange(0.0, goal - opening + 1e-9, np.radians(step_deg))[1:]
    best = None
    for frac in (0.55, 0.7, 0.45, 0.85):
        for dh in (0.0, 0.2, -0.2):
            near = np.abs(r - frac * r_max) < 0.08 * r_max
            near &= np.abs(h - (h_mid + dh * h_span)) < 0.15 * h_span + 0.01
            if near.sum() < 3:
                continue
            c = Pn[near].mean(axis=0)
            rc = c - o
            rc -= (rc @ a) * a
            radius = float(np.linalg.norm(rc))
            if radius < 0.03:
                continue
            t = np.cross(a, rc) / radius  # the motion's direction at the contact
            for y in (a, -a, np.cross(t, a), -np.cross(t, a)):
                R = np.c_[np.cross(y, t), y, t]
                start = np.eye(4)
                start[:3, :3], start[:3, 3] = R, c - gap * t
                pre = start.copy()
                pre[:3, 3] -= 0.08 * t
                for q_pre, q_s in _ik_approaches(robot, pre, start, seeds):
                    reached = opening + _arc_reach(robot, joint, start, q_s, thetas, clearance, offset=gap / radius)
                    if reached - opening < np.radians(min_gain_deg):
                        continue
                    if clearance is not None and clearance(q_s[None]) < 0.005:
                        continue
                    cand = PushStart(start, pre, q_s, q_pre, radius, gap, float(reached))
                    if best is None or cand.to > best.to + 1e-9:
                        best = cand
                    if reached >= goal - 1e-6:
                        return best
    return best


def _seeds(q_seed) -> list[np.ndarray]:
    q = np.asarray(q_seed, dtype=np.float64)
    return [q] + [q + np.asarray(d) for d in ((0, 0, 0, 0.4, 0, -0.8, 0), (0, 0.3, 0, 0.3, 0, 0.3, 0),
                                              (0, 0, 0.6, 0, -0.6, -0.5, 0), (0, 0, -0.6, 0, 0.6, -0.5, 0),
                                              (0, 0, 0, 0, 0, 0, 2.5), (0, 0, 0, 0, 0, 0, -2.5))]


def _ik_approaches(robot, pre: np.ndarray, pose: np.ndarray, seeds):
    """Per IK seed whose pre-pose and pose both have solutions, the pose's from the pre-pose's with no
    joint moving more than 0.6 rad between them: (q_pre, q_pose)."""
    for sd in seeds:
        r_pre = robot.ik(pre, sd)
        if not r_pre.success:
            continue
        q_pre = np.asarray(r_pre.q)
        r = robot.ik(pose, q_pre)
        if r.success and np.abs(np.asarray(r.q) - q_pre).max() <= 0.6:
            yield q_pre, np.asarray(r.q)


def _arc_reach(robot, joint: "_Joint", start: np.ndarray, q_start: np.ndarray, thetas, clearance, offset: float = 0.0):
    """How far along ``thetas`` (rad, increasing) the TCP pose ``start`` moved about ``joint`` stays
    reachable from ``q_start`` (IK without a jump, ``clearance`` ≥ 5 mm): the last theta reached (0: none)."""
    q, reached = q_start, 0.0
    for th in thetas:
        r = robot.ik(joint.motion(th + offset) @ start, q)
        if not r.success or np.abs(np.asarray(r.q) - q).max() > 0.5:
            break
        if clearance is not None and clearance(np.asarray(r.q)[None]) < 0.005:
            break
        q, reached = np.asarray(r.q), float(th)
    return reached


def plan_regrasp(robot, articulation, opening: float, goal: float, grasp_pose: np.ndarray, q_seed, *,
                 clearance=None, step_deg: float = 4.0, min_gain_deg: float = 8.0) -> PushStart | None:
    """A second pull for a part left open at ``opening`` short of ``goal``: the TCP pose that held the
    handle when it was let go (``grasp_pose``, the hand's own forward kinematics, the part at ``opening``),
    as it is, turned half-way and all the way back to the first grasp about the handle (its TCP x) and each turned 180° about its approach (a parallel gripper's
    equal grasp, the wrist's other half-range) — the one whose pull on to ``goal`` the arm can follow
    farthest (at least ``min_gain_deg``), as a `PushStart` (``start`` the grasp, ``pre`` 10 cm back along
    its approach, ``gap`` 0), or None."""
    if articulation.kind != "revolute" or not goal > opening:
        return None
    joint = _Joint("revolute", articulation.axis, articulation.origin)
    G = np.asarray(grasp_pose, dtype=np.float64)
    thetas = np.arange(0.0, goal - opening + 1e-9, np.radians(step_deg))[1:]
    flip = np.diag([-1.0, -1.0, 1.0, 1.0])
    best = None
    for back in (0.0, 0.5, 1.0):
        # the turn about the handle that brings the approach back towards the first grasp's
        for sign in (1.0, -1.0):
            a = sign * back * opening
            R = np.eye(4)
            R[1, 1], R[1, 2], R[2, 1], R[2, 2] = np.cos(a), -np.sin(a), np.sin(a), np.cos(a)
            if back == 0.0 and sign < 0:
                continue  # no turn: one sign is enough
            for F in (np.eye(4), flip):
                cand = G @ R @ F
                pre = cand.copy()
                pre[:3, 3] -= 0.10 * cand[:3, 2]
                for q_pre, q_g in _ik_approaches(robot, pre, cand, _seeds(q_seed)):
                    reached = _arc_reach(robot, joint, cand, q_g, thetas, clearance)
                    if reached < np.radians(min_gain_deg):
                        continue
                    c = PushStart(cand, pre, q_g, q_pre, 0.0, 0.0, float(opening + reached))
                    if best is None or c.to > best.to + 1e-9:
                        best = c
                    if c.to >= goal - 1e-6:
                        return best
    return best
