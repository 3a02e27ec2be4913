"""The articulation of the moving part, estimated from its 3D object flow: a joint model (revolute,
prismatic or free) that completes the part's motion where its tracks are lost or cannot be trusted.

The paper follows raw point tracks (Sec. III-C); tracks end where a door turns its tracked face away
from the camera (the oven's at about 40°, while the dream opens it to 72°). Robots that open doors
well estimate the joint and move about it (FlowBot3D, Jain & Kemp's door opener, ArtiPoint), so d2f
does the same, from the flow alone — nothing here reads a scene file or the simulator:

1. per frame, the part's rigid transform from frame 0 by RANSAC over 3-point Kabsch fits on its
   visible points, refit on the inliers; a frame is *trusted* under NovaPlan's switch rule (at least
   ``min_points`` inliers, no rotation step over 45°), as `d2f.pipeline.plan.rigid_inliers`;
2. a joint model by linear least squares over all trusted frames: revolute (the axis as the common
   null vector of Rₜ − I, a point on it from (I − Rₜ)p = tₜ stacked over frames, θ(t) the angle of
   each Rₜ about it) or prismatic (the direction as the part's mean displacements' principal axis,
   d(t) along it), with every inlier point's residual under the model;
3. the model chosen by a stated criterion (`CRITERION`);
4. the joint value in the frames after the trusted ones from whatever evidence the video still
   holds: the part's few remaining points, each turned about the fitted axis (its radius and height
   along the axis must agree with frame 0), and the dream's depth video, searched over θ for the
   turned part's frame-0 surface (its pixels must show it, not what lies behind it); for a flat
   part (a door) the plane of its surface in the depth video, which needs only the axis's direction
   and either face of the door, overrides both from where it can be followed; the final opening is the
   value at the last frame with evidence (a median of three votes).

`fit_articulation` returns an `Articulation` (a typed value, saved in ``flow.npz``'s provenance under
``"articulation"`` and read back by `ObjectFlow.articulation`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from d2f.geometry import angle_about, axis_angle, ransac_rigid, rotation_angle, transform

__all__ = ["Articulation", "ArticulationError", "CRITERION", "axis_consistency", "fit_articulation", "opening_from_depth"]

KINDS = ("revolute", "prismatic", "free")
EVIDENCE = ("fit", "points", "depth", "plane")  # the q sources that are evidence (not interpolated or held)

CRITERION = ("revolute when the part turns at least 0.15 rad (8.6°) over the trusted frames and the "
             "revolute model explains its points within 1.5 cm (median); else prismatic when it turns "
             "under 0.1 rad, moves at least 1 cm and the prismatic model explains it within 1.5 cm; "
             "else free (per-frame rigid transforms, no joint)")

_MIN_TURN_RAD = 0.15
_MAX_PRISMATIC_TURN_RAD = 0.10
_MIN_MOVE_M = 0.01
_MAX_RESIDUAL_M = 0.015


class ArticulationError(ValueError):
    """The flow cannot give a joint model: too few points on the part, or no motion."""


@dataclass
class Articulation:
    """The moving part's joint, in the robot base frame.

    - ``kind``: ``"revolute"``, ``"prismatic"`` or ``"free"``.
    - ``axis`` (3,): the unit rotation axis (q > 0 turns the part as the video does, right hand) or
      the unit sliding direction; ``origin`` (3,): for a revolute joint the point of the axis nearest
      the part's frame-0 centroid; for a prismatic one that centroid.
    - ``q`` (T,): the joint value at each frame relative to frame 0 [rad or m], NaN where unknown;
      ``q_source`` (T,): where each came from — ``"fit"`` (a trusted rigid frame), ``"points"`` (the
      part's few remaining points about the axis), ``"depth"`` (the depth video searched over q),
      ``"plane"`` (a flat part's surface plane in the depth video, `_plane_track`), ``"interpolated"``,
      ``"held"`` (after the last evidence: the final value), ``""`` (unknown).
    - ``q_final``: the dream's final joint value (at the last frame with evidence, robust to one wild value).
    - ``part`` (n,) bool: the flow points taken as the moving part; ``trusted`` (T,) bool.
    - ``residual_m``: the model's median point residual over the trusted frames; ``residual_free_m``:
      the per-frame rigid fits' (the floor any joint model can reach); ``turn_rad``/``move_m``: the
      largest rotation and centroid displacement over the trusted frames.
    - ``confidence`` in [0, 1]; ``criterion``: why this kind (`CRITERION`'s rule as it applied).
    - ``transforms`` (T, 4, 4): the trusted frames' rigid transforms from frame 0 (NaN elsewhere);
      ``q_fit`` (T,): the joint value the rigid fits give in the trusted frames (NaN elsewhere), before
      any other source overrides ``q`` there.
    """

    kind: str
    axis: np.ndarray
    origin: np.ndarray
    q: np.ndarray
    q_source: list
    q_final: float
    part: np.ndarray
    trusted: np.ndarray
    residual_m: float
    residual_free_m: float
    turn_rad: float
    move_m: float
    confidence: float
    criterion: str
    transforms: np.ndarray = field(repr=False, default=None)
    q_fit: np.ndarray = field(repr=False, default=None)  # the rigid fits' own θ(t)/d(t) (trusted frames; NaN elsewhere)

    def pose(self, q: float) -> np.ndarray:
        """The part's 4×4 transform from frame 0 at joint value ``q`` (revolute or prismatic)."""
        if self.kind == "revolute":
            R = axis_angle(self.axis, q)
            return transform(R, self.origin - R @ self.origin)
        if self.kind == "prismatic":
            return transform(np.eye(3), q * self.axis)
        raise ValueError("a free part has no joint to pose: use its per-frame transforms")

    def motion(self, points0: np.ndarray, q: np.ndarray | None = None) -> np.ndarray:
        """Frame-0 points (m, 3) moved by the joint through ``q`` (default: the completed ``q``,
        unknown frames at the nearest known value): (len(q), m, 3)."""
        qs = self.completed_q() if q is None else np.asarray(q, dtype=np.float64)
        p = np.asarray(points0, dtype=np.float64)
        out = np.empty((len(qs), len(p), 3))
        for t, qt in enumerate(qs):
            T = self.pose(float(qt))
            out[t] = p @ T[:3, :3].T + T[:3, 3]
        return out

    def completed_q(self) -> np.ndarray:
        """``q`` with unknown frames filled: interpolated between known ones, the first known before."""
        q = np.asarray(self.q, dtype=np.float64)
        known = np.isfinite(q)
        if not known.any():
            return np.zeros_like(q)
        t = np.arange(len(q))
        return np.interp(t, t[known], q[known])

    @property
    def last_evidence(self) -> int:
        """The last frame whose q came from the video (fit, points or depth); -1 when none."""
        idx = [t for t, s in enumerate(self.q_source) if s in EVIDENCE]
        return idx[-1] if idx else -1

    def to_dict(self) -> dict:
        f = lambda a: [None if not np.isfinite(v) else round(float(v), 6) for v in np.ravel(a)]  # noqa: E731
        return {"format": "d2f.Articulation", "kind": self.kind, "axis": f(self.axis), "origin": f(self.origin),
                "q": f(self.q), "q_source": list(self.q_source), "q_final": float(self.q_final),
                "part": np.nonzero(self.part)[0].tolist(), "n": int(len(self.part)),
                "trusted": np.nonzero(self.trusted)[0].tolist(), "residual_m": float(self.residual_m),
                "residual_free_m": float(self.residual_free_m), "turn_rad": float(self.turn_rad),
                "move_m": float(self.move_m), "confidence": float(self.confidence), "criterion": self.criterion,
                **({} if self.q_fit is None else {"q_fit": f(self.q_fit)})}

    @classmethod
    def from_dict(cls, d: dict) -> "Articulation":
        if not isinstance(d, dict) or d.get("format") != "d2f.Articulation":
            raise ValueError("expected a d2f.Articulation record")
        if d.get("kind") not in KINDS:
            raise ValueError(f"expected an articulation kind in {KINDS}, got {d.get('kind')!r}")
        g = lambda k: np.array([np.nan if v is None else v for v in d[k]], dtype=np.float64)  # noqa: E731
        q = g("q")
        part = np.zeros(int(d["n"]), bool)
        part[np.asarray(d["part"], dtype=int)] = True
        trusted = np.zeros(len(q), bool)
        trusted[np.asarray(d["trusted"], dtype=int)] = True
        axis = g("axis")
        if d["kind"] != "free":  # saved to 6 decimals: unit again, or the poses it gives are not rigid to 1e-6
            n_axis = float(np.linalg.norm(axis))
            if not (np.isfinite(n_axis) and n_axis > 0.5):
                raise ValueError(f"a {d['kind']} articulation needs a unit axis, got {d['axis']}")
            axis = axis / n_axis
        return cls(d["kind"], axis, g("origin"), q, list(d["q_source"]), float(d["q_final"]), part, trusted,
                   float(d["residual_m"]), float(d["residual_free_m"]), float(d["turn_rad"]), float(d["move_m"]),
                   float(d["confidence"]), str(d["criterion"]), q_fit=g("q_fit") if "q_fit" in d else None)


# --- 1. per-frame rigid transforms -------------------------------------------------------------------
def _frame_transforms(points, visible, part, *, tol_m, min_points, max_step_deg, seed):
    """(T, 4, 4) transforms from frame 0 (NaN where untrusted), trusted (T,), inliers (T, n)."""
    T, n = visible.shape
    rng = np.random.default_rng(seed)
    Ts = np.full((T, 4, 4), np.nan)
    Ts[0] = np.eye(4)
    ok = np.zeros(T, bool)
    ok[0] = True
    inl_all = np.zeros((T, n), bool)
    inl_all[0] = part & visible[0]
    R_last = np.eye(3)
    cos_step = np.cos(np.radians(max_step_deg))
    for t in range(1, T):
        m = np.nonzero(part & visible[0] & visible[t])[0]
        if len(m) < min_points:
            continue
        fit = ransac_rigid(points[0, m], points[t, m], tol_m=tol_m, rng=rng)
        if fit is None:
            continue
        R, c, inl = fit
        if inl.sum() < min_points or (np.trace(R @ R_last.T) - 1.0) / 2.0 < cos_step:
            continue
        R_last = R
        Ts[t] = transform(R, c)
        ok[t] = True
        inl_all[t, m[inl]] = True
    return Ts, ok, inl_all


# --- 2. joint models ---------------------------------------------------------------------------------
def _revolute_init(Ts, ok, centroid):
    Rs = Ts[ok][1:, :3, :3]
    ts = Ts[ok][1:, :3, 3]
    A = np.concatenate([R - np.eye(3) for R in Rs])
    axis = np.linalg.svd(A)[2][-1]
    B = np.concatenate([np.eye(3) - R for R in Rs])
    p = np.linalg.lstsq(B, ts.reshape(-1), rcond=None)[0]
    p = p + axis * (axis @ (centroid - p))
    thetas = np.array([angle_about(R, axis) for R in Rs])
    if np.nanmean(thetas) < 0:  # q > 0 is the way the video turns it
        axis, thetas = -axis, -thetas
    return axis, p, thetas


def _basis(axis):
    """Two unit vectors completing ``axis`` to a right-handed frame."""
    a = axis / np.linalg.norm(axis)
    h = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(a, h)
    u /= np.linalg.norm(u)
    return u, np.cross(a, u)


def _unit_from(axis0, ab):
    u, v = _basis(axis0)
    a = axis0 + ab[0] * u + ab[1] * v
    return a / np.linalg.norm(a)


def _fit_revolute(points, inl, ok, axis, p, th):
    """The revolute model's point residuals [m] over every inlier of every trusted frame (the model:
    the closed-form axis, point and angles of `_revolute_init`). A nonlinear refinement over all
    points (scipy's least_squares) was tried and made the axis worse on noisy synthetic doors (errors
    in the frame-0 points as well as frame t's): the per-frame Kabsch fits already average the points."""
    frames = np.nonzero(ok)[0][1:]
    r = [np.linalg.norm((points[0, inl[t]] - p) @ axis_angle(axis, th[k]).T + p - points[t, inl[t]], axis=1)
         for k, t in enumerate(frames)]
    return axis, p, th, np.concatenate(r)


def _fit_prismatic(points, inl, ok, Ts):
    frames = np.nonzero(ok)[0][1:]
    ts = np.array([(points[t, inl[t]] - points[0, inl[t]]).mean(axis=0) for t in frames])
    d = np.linalg.svd(ts - 0.0, full_matrices=False)[2][0]
    if d @ ts[np.argmax(np.linalg.norm(ts, axis=1))] < 0:
        d = -d
    ds = ts @ d
    r = np.concatenate([np.linalg.norm(points[0, inl[t]] + ds[k] * d - points[t, inl[t]], axis=1)
                        for k, t in enumerate(frames)])
    return d, ds, r


# --- 4. the joint value beyond the trusted frames -------------------------------------------------------
def _q_from_points(art_axis, origin, p0, pt, tol_m):
    """θ from the part's points still seen: each turned about the axis, its radius and height along the
    axis within ``tol_m`` of frame 0's; the median angle of the consistent ones (None: fewer than 2)."""
    a = art_axis
    r0, rt = p0 - origin, pt - origin
    h0, ht = r0 @ a, rt @ a
    q0, qt = r0 - np.outer(h0, a), rt - np.outer(ht, a)
    n0, nt = np.linalg.norm(q0, axis=1), np.linalg.norm(qt, axis=1)
    good = (np.abs(h0 - ht) <= tol_m) & (np.abs(n0 - nt) <= tol_m) & (n0 > 0.03)
    if good.sum() < 2:
        return None
    ang = np.arctan2(np.einsum("ij,ij->i", np.cross(q0[good], qt[good]), np.broadcast_to(a, (good.sum(), 3))),
                     np.einsum("ij,ij->i", q0[good], qt[good]))
    return float(np.median(ang))


def _q_from_depth(art, p0, depth, depth0, camera, grid, tol_m):
    """The q in ``grid`` whose moved frame-0 part surface the depth image shows best: per q, the share
    of the moved points whose pixel's depth agrees within ``tol_m`` where the scene changed since
    frame 0 (``depth0``: a moved point on the unchanged background — a door turned into the table's
    plane — is no evidence), minus the share that depth shows to lie clearly behind them (the part is
    not there). Points hidden by something in front (the hand) count for neither. Returns
    (q, agreeing share) or None."""
    H, W = depth.shape
    best = None
    for q in grid:
        T = art.pose(float(q))
        pr = p0 @ T[:3, :3].T + T[:3, 3]
        pc = camera.robot_to_cam(pr)
        z = pc[:, 2]
        front = z > 0.05
        if front.sum() < 5:
            continue
        uv = camera.project(pc[front])
        ui, vi = np.round(uv[:, 0]).astype(int), np.round(uv[:, 1]).astype(int)
        inside = (ui >= 0) & (ui < W) & (vi >= 0) & (vi < H)
        if inside.sum() < 5:
            continue
        d = depth[vi[inside], ui[inside]]
        d0 = depth0[vi[inside], ui[inside]]
        zz = z[front][inside]
        valid = d > 0
        agree = valid & (np.abs(d - zz) <= tol_m) & ~((d0 > 0) & (np.abs(d - d0) <= tol_m))
        behind = valid & (d > zz + tol_m)
        score = (agree.sum() - behind.sum()) / max(1, len(p0))
        if best is None or score > best[1]:
            best = (float(q), float(score), float(agree.sum() / max(1, len(p0))))
    if best is None:
        return None
    return best[0], best[2]


def opening_from_depth(art: "Articulation", part_points0: np.ndarray, depth, depth0, camera, *,
                       q_range: tuple[float, float] | None = None, step: float | None = None,
                       tol_m: float = 0.018) -> tuple[float, float] | None:
    """The part's joint value seen in one depth image (an observation after the robot moved it): the q
    over ``q_range`` (default: 0 to 2.2 rad, or -0.1 to 0.6 m) whose posed frame-0 part points
    ``part_points0`` the image shows best where the scene changed since ``depth0`` (the observation
    before), as the depth video is searched past the tracks. Returns (q, the share of points agreeing)
    or None (the part not in view)."""
    P = np.asarray(part_points0, dtype=np.float64)
    P = P[np.isfinite(P).all(axis=1)]
    if len(P) > 400:
        P = P[np.linspace(0, len(P) - 1, 400).astype(int)]
    if art.kind == "revolute":
        lo, hi = q_range or (0.0, 2.2)
        st = step or np.radians(1.0)
    elif art.kind == "prismatic":
        lo, hi = q_range or (-0.1, 0.6)
        st = step or 0.002
    else:
        raise ValueError(f"a {art.kind!r} part has no joint value to observe")
    got = _q_from_depth(art, P, np.asarray(depth, dtype=np.float64), np.asarray(depth0, dtype=np.float64), camera,
                        np.arange(lo, hi + 1e-9, st), tol_m)
    return None if got is None or got[1] < 0.1 else got


def fit_articulation(points: np.ndarray, visible: np.ndarray, part: np.ndarray, *, depth_video=None, camera=None,
                     tol_m: float = 0.012, min_points: int = 6, max_step_deg: float = 45.0, seed: int = 0,
                     q_range_rad: tuple[float, float] = (-np.pi / 2, 2.2)) -> Articulation:
    """The joint model of the part ``part`` (n,) bool of a flow ``points`` (T, n, 3) [m, robot frame] /
    ``visible`` (T, n). ``depth_video`` (T, H, W) [m, aligned to D0] with its ``camera``
    (`d2f.flow.Camera`): the evidence of the frames after the trusted ones (optional).

    @throws ArticulationError fewer than ``min_points`` part points at frame 0, fewer than two
            trusted frames (nothing to fit), or no motion (the part moves under 1 cm and turns under
            0.1 rad over the trusted frames).
    """
    P = np.asarray(points, dtype=np.float64)
    V = np.asarray(visible, dtype=bool)
    part = np.asarray(part, dtype=bool)
    if P.ndim != 3 or P.shape[2] != 3 or V.shape != P.shape[:2] or part.shape != (P.shape[1],):
        raise ValueError(f"expected points (T, n, 3), visible (T, n) and part (n,), got {P.shape}, {V.shape}, {part.shape}")
    T = P.shape[0]
    part = part & V[0] & np.isfinite(P[0]).all(axis=1)
    if part.sum() < min_points:
        raise ArticulationError(f"too few points on the moving part for a joint model: {int(part.sum())} at frame 0, "
                                f"need {min_points}")
    Ts, ok, inl = _frame_transforms(P, V, part, tol_m=tol_m, min_points=min_points, max_step_deg=max_step_deg, seed=seed)
    if ok.sum() < 2:
        raise ArticulationError("no frame after the first has a trusted rigid motion of the part: nothing to fit a joint to")
    centroid = P[0, part].mean(axis=0)
    frames = np.nonzero(ok)[0]
    turns = np.array([rotation_angle(Ts[t, :3, :3]) for t in frames])
    moves = np.array([np.linalg.norm(Ts[t, :3, :3] @ centroid + Ts[t, :3, 3] - centroid) for t in frames])
    turn, move = float(turns.max()), float(moves.max())
    free_res = np.concatenate([np.linalg.norm(P[0, inl[t]] @ Ts[t, :3, :3].T + Ts[t, :3, 3] - P[t, inl[t]], axis=1)
                               for t in frames[1:]])
    free_m = float(np.median(free_res))
    if turn < _MAX_PRISMATIC_TURN_RAD and move < _MIN_MOVE_M:
        raise ArticulationError(f"the part does not move in the trusted frames (turns {np.degrees(turn):.1f}°, "
                                f"moves {100 * move:.1f} cm): a degenerate fit")
    q = np.full(T, np.nan)
    src = [""] * T
    q[0], src[0] = 0.0, "fit"
    kind, axis, origin, res_m = "free", np.full(3, np.nan), centroid.copy(), free_m
    why = "free: "
    if turn >= _MIN_TURN_RAD and len(frames) >= 3:
        a0, p0, th0 = _revolute_init(Ts, ok, centroid)
        a, p, th, r = _fit_revolute(P, inl, ok, a0, p0, th0)
        res = float(np.median(r))
        if res <= _MAX_RESIDUAL_M:
            kind, axis, origin, res_m = "revolute", a, p, res
            q[frames[1:]] = th
            why = f"revolute: turns {np.degrees(turn):.1f}° ≥ 8.6°, residual {1000 * res:.1f} mm ≤ 15 mm"
        else:
            why += f"turns {np.degrees(turn):.1f}° but the revolute residual is {1000 * res:.1f} mm > 15 mm; "
    elif turn < _MAX_PRISMATIC_TURN_RAD and move >= _MIN_MOVE_M:
        d, ds, r = _fit_prismatic(P, inl, ok, Ts)
        res = float(np.median(r))
        if res <= _MAX_RESIDUAL_M:
            kind, axis, res_m = "prismatic", d, res
            q[frames[1:]] = ds
            why = f"prismatic: turns {np.degrees(turn):.1f}° < 5.7°, moves {100 * move:.1f} cm, residual {1000 * res:.1f} mm ≤ 15 mm"
        else:
            why += f"slides {100 * move:.1f} cm but the prismatic residual is {1000 * res:.1f} mm > 15 mm; "
    else:
        why += f"turns {np.degrees(turn):.1f}° and moves {100 * move:.1f} cm: neither rule applies; "
    for t in frames[1:]:
        src[t] = "fit"
    art = Articulation(kind, axis, origin, q, src, float("nan"), part, ok, res_m, free_m, turn, move, 0.0,
                       why if kind != "free" else why.rstrip("; "), Ts)
    if kind == "free":
        art.q_final = float("nan")
        art.confidence = 0.0
        return art
    art.q_fit = np.where(ok, art.q, np.nan)
    _extend(art, P, V, depth_video, camera, tol_m, q_range_rad)
    if _plane_track(art, P, depth_video, camera, seed=seed):
        _refit_line(art, P, V)
    _finish(art)
    return art


def _extend(art: Articulation, P, V, depth_video, camera, tol_m, q_range):
    """Fills q after the last trusted frame from the part's remaining points and the depth video."""
    T = len(art.q)
    last = int(np.nonzero(art.trusted)[0][-1])
    # each part point's frame-0 position averaged over the trusted frames (moved back by the model):
    # frame 0's own noise would otherwise bias every later angle the point gives
    ref = np.zeros_like(P[0])
    cnt = np.zeros(len(ref))
    for t in np.nonzero(art.trusted)[0]:
        m = art.part & V[t] & np.isfinite(P[t]).all(axis=1)
        Tinv = np.linalg.inv(art.pose(float(art.q[t])))
        ref[m] += P[t, m] @ Tinv[:3, :3].T + Tinv[:3, 3]
        cnt[m] += 1
    ref = np.where(cnt[:, None] > 0, ref / np.maximum(cnt, 1)[:, None], P[0])
    p0_all = P[0, art.part]
    sub = p0_all if len(p0_all) <= 400 else p0_all[np.linspace(0, len(p0_all) - 1, 400).astype(int)]
    step = np.radians(1.0) if art.kind == "revolute" else 0.002
    for t in range(last + 1, T):
        if art.kind == "revolute":
            m = art.part & V[0] & V[t]
            qp = _q_from_points(art.axis, art.origin, ref[m], P[t, m], tol_m) if m.sum() >= 2 else None
        else:
            m = art.part & V[0] & V[t]
            qp = None
            if m.sum() >= 2:
                d = (P[t, m] - ref[m]) @ art.axis
                off = np.linalg.norm((P[t, m] - ref[m]) - np.outer(d, art.axis), axis=1)
                good = off <= tol_m
                qp = float(np.median(d[good])) if good.sum() >= 2 else None
        qd = None
        if depth_video is not None and camera is not None:
            prev = art.q[t - 1] if np.isfinite(art.q[t - 1]) else art.q[last]
            lo, hi = (q_range if art.kind == "revolute" else (-0.6, 0.6))
            # a part moves on from where it was: no more than 8 steps back or 20 on in one frame
            grid = np.arange(max(lo, prev - 8 * step), min(hi, prev + 20 * step) + 1e-9, step)
            got = _q_from_depth(art, sub, np.asarray(depth_video[t], dtype=np.float64),
                                np.asarray(depth_video[0], dtype=np.float64), camera, grid, 1.5 * tol_m)
            if got is not None and got[1] >= 0.15:
                qd = got[0]
        if qp is not None and qd is not None and abs(qp - qd) <= 8 * step:
            art.q[t], art.q_source[t] = qd, "depth"
        elif qd is not None:
            art.q[t], art.q_source[t] = qd, "depth"
        elif qp is not None:
            art.q[t], art.q_source[t] = qp, "points"


PLANE_MIN_TURN_RAD = np.radians(10.0)  # the part's plane is tracked from the first trusted frame turned this far
PLANE_GATE_RAD = np.radians(8.0)  # a plane more than this from the predicted angle is not the part's
PLANE_MAX_GAP = 4  # frames without the plane (the door edge-on to the camera) before the track is let go
PLANE_MIN_SHARE = 0.5  # of the part's frame-0 points on one plane (within 6 mm): a flat part (a door)


def _plane_track(art: Articulation, P, depth_video, camera, seed: int = 0) -> int:
    """θ(t) of a flat revolute part (a door) from the plane of its surface in the depth video: per
    frame, the pixels where something came in front of what frame 0 showed (the part swinging out, not
    the background it reveals) inside the part's swept volume about the axis, their largest plane
    (RANSAC, PCL) within `PLANE_GATE_RAD` of the angle predicted from the last ones (constant velocity,
    the median of the last three steps; never back by more than half the gate from the last one: a
    plane falling back is another surface), and θ the turn of its normal about the axis from frame 0's
    plane. Up to `PLANE_MAX_GAP` frames without it are bridged (a door edge-on to the camera), the gate
    widening with the gap. It needs the axis's direction only, not where its line is, and either face
    of a thin door gives the same plane. Measured on the oven's dreams: the posed-surface search
    (`_q_from_depth`) ended 2–8° short with a good line and 23° short where the fitted line was 8 cm
    off; the plane within 0.5°. Started at the first trusted frame turned `PLANE_MIN_TURN_RAD` (before,
    the hand is most of what moved); overrides the other sources where it holds ("plane").
    Returns the number of frames set."""
    from d2f import cloud

    if art.kind != "revolute" or depth_video is None or camera is None:
        return 0
    a, o = art.axis / np.linalg.norm(art.axis), np.asarray(art.origin, dtype=np.float64)
    p0 = P[0, art.part]
    p0 = p0[np.isfinite(p0).all(axis=1)]
    if len(p0) < 10:
        return 0
    plane0 = cloud.fit_plane(p0, 0.006, seed=seed)
    if len(plane0.inliers) < PLANE_MIN_SHARE * len(p0):
        return 0
    n0 = np.asarray(plane0.normal, dtype=np.float64)
    n0 = n0 - (n0 @ a) * a
    if np.linalg.norm(n0) < 0.5:  # the part's plane holds the axis' normal: turning does not tilt it
        return 0
    n0 /= np.linalg.norm(n0)
    r0 = p0 - o
    h = r0 @ a
    r_max = float(np.linalg.norm(r0 - np.outer(h, a), axis=1).max()) + 0.03
    h_lo, h_hi = float(h.min()) - 0.02, float(h.max()) + 0.02
    D0 = np.asarray(depth_video[0], dtype=np.float64)
    H, W = D0.shape
    vv, uu = np.mgrid[0:H, 0:W]
    prev, vel, tracking, n_set, gap, steps = 0.0, 0.0, False, 0, 0, []
    for t in range(1, len(art.q)):
        if not tracking and not (art.trusted[t] and abs(art.q[t]) >= PLANE_MIN_TURN_RAD):
            continue
        Dt = np.asarray(depth_video[t], dtype=np.float64)
        came = (Dt > 0) & (Dt < D0 - 0.015)
        base = prev + (gap + 1) * max(0.0, vel) if tracking else float(art.q[t])
        gate = PLANE_GATE_RAD * (1.0 + 0.5 * gap)  # wider after frames without a plane (a door seen edge-on)
        th = None
        if came.sum() >= 50:
            X = camera.cam_to_robot(camera.backproject(np.c_[uu[came], vv[came]].astype(np.float64), Dt[came]))
            r = X - o
            hh = r @ a
            inside = (hh >= h_lo) & (hh <= h_hi) & (np.linalg.norm(r - np.outer(hh, a), axis=1) <= r_max)
            X = X[inside]
            if len(X) > 4000:
                X = X[np.linspace(0, len(X) - 1, 4000).astype(int)]
            if len(X) >= 50:
                pl = cloud.fit_plane(X, 0.006, seed=seed, axis=axis_angle(a, base) @ n0,
                                     max_angle_deg=float(np.degrees(gate)))
                if len(pl.inliers) >= max(50, 0.15 * len(X)):
                    n = np.asarray(pl.normal, dtype=np.float64)
                    n = n - (n @ a) * a
                    n /= np.linalg.norm(n)
                    got = float(np.arctan2(np.cross(n0, n) @ a, n0 @ n))
                    got = min((got, got - np.pi, got + np.pi), key=lambda x: abs(x - base))  # either face
                    if abs(got - base) <= gate and (not tracking or got >= prev - 0.5 * PLANE_GATE_RAD):
                        th = got
        if th is None:
            if tracking:
                gap += 1
                if gap > PLANE_MAX_GAP:
                    break  # lost: the frames after keep the other sources' values
            continue
        if tracking:
            steps.append((th - prev) / (gap + 1))
            vel = float(np.median(steps[-3:]))  # one edge-on frame's error does not throw the prediction
        prev, tracking, gap = th, True, 0
        art.q[t], art.q_source[t] = th, "plane"
        n_set += 1
    return n_set


def _refit_line(art: Articulation, P, V, min_frames: int = 3, huber_m: float = 0.006) -> bool:
    """The revolute axis's line again, from the trusted frames whose θ the plane gave (`_plane_track`):
    with the direction and θ(t) fixed, (I − Rₜ) p = xₜ − Rₜ x₀ for every inlier point is linear in
    the point p (iteratively reweighted, Huber at ``huber_m``). Per-frame rigid fits turn about a line
    poorly when only the handle's points remain (they lie along it): the oven's line was 8 cm off on
    one dream, 1.2 cm after this. Returns whether the line was refit."""
    frames = [t for t in range(1, len(art.q)) if art.trusted[t] and art.q_source[t] == "plane"]
    if art.kind != "revolute" or len(frames) < min_frames:
        return False
    a = art.axis / np.linalg.norm(art.axis)
    A, b = [], []
    for t in frames:
        R = axis_angle(a, float(art.q[t]))
        m = art.part & V[0] & V[t] & np.isfinite(P[t]).all(axis=1)
        A.append(np.tile(np.eye(3) - R, (int(m.sum()), 1)))
        b.append((P[t, m] - P[0, m] @ R.T).reshape(-1))
    A, b = np.concatenate(A), np.concatenate(b)
    if len(b) < 3 * 6:
        return False
    w = np.ones(len(b))
    for _ in range(5):
        sw = np.sqrt(w)
        x = np.linalg.lstsq(A * sw[:, None], b * sw, rcond=None)[0]
        r = np.abs(A @ x - b)
        w = np.where(r <= huber_m, 1.0, huber_m / np.maximum(r, 1e-12))
    c = P[0, art.part].mean(axis=0)
    art.origin = x + a * (a @ (c - x))  # the point of the line nearest the part's centroid
    return True


def _finish(art: Articulation):
    """The final value (the last frame with evidence, by a median of three votes: it, the one before,
    and the one before continued by the last step — robust to one wild value, no lag while the part
    still moves), the gaps filled, the confidence."""
    q = art.q
    ev = [t for t, s in enumerate(art.q_source) if s in EVIDENCE]
    if len(ev) >= 3:
        a, b, c = q[ev[-3]], q[ev[-2]], q[ev[-1]]
        art.q_final = float(np.median([c, b, 2 * b - a]))
    else:
        art.q_final = float(q[ev[-1]])
    known = np.isfinite(q)
    t = np.arange(len(q))
    filled = np.interp(t, t[known], q[known])
    for k in range(len(q)):
        if not known[k]:
            art.q_source[k] = "interpolated" if k < ev[-1] else "held"
    art.q = filled
    art.q[ev[-1] + 1:] = art.q_final
    scale = 0.3 if art.kind == "revolute" else 0.05
    span = art.turn_rad if art.kind == "revolute" else art.move_m
    excess = max(0.0, art.residual_m - art.residual_free_m)  # what the joint explains worse than free rigid fits
    art.confidence = float(np.clip(min(1.0, span / scale) * np.exp(-excess / 0.003)
                                   * min(1.0, art.trusted.sum() / 6.0), 0.0, 1.0))


# A hinge: the second half's motion, explained as a turn about the FIRST half's axis instead of its own
# free rigid fit, may cost at most AXIS_OFFSET_MAX_MM_PER_DEG of median point error per degree turned (at the
# second half's largest turn, by its own fit): how far, at the part, the axis it really turns about lies from the first
# half's. Measured on the oven's dreams (non-oracle, development seeds): clean dreams 1000-1029
# 0.01-0.27 mm/deg (the halves' own axes differ by 0.7-10° there, and by 52.5° on seed 1023, whose
# second half turns about the first half's axis as well as about its own: the split angle of a half
# that turns 9-20° is not a measurement of a wrong axis); wrong_axis dreams (a hinge tilted 30° and
# shifted 5 cm from the middle on, seeds 1000-1019) 0.74-1.94 mm/deg, except two whose trusted tracks end
# before the wrong turn begins (0 mm/deg: they cannot be told from their tracks): 18 of 20 refused where
# the halves' angle (at most 12°) refused 16 and one clean dream. 0.5 mm/deg between.
AXIS_OFFSET_MAX_MM_PER_DEG = 0.5
# A slide: the two halves' directions may differ by at most AXIS_SPLIT_MAX_DEG (reported for a hinge).
AXIS_SPLIT_MAX_DEG = 12.0
# the second half must turn this much (by its own fit) for the offset to be measured [rad]: a wrong
# axis's second half turned 4.7° on seed 1004 (1.38 mm/deg); the clean dreams' second halves turn 8-26°
AXIS_OFFSET_MIN_TURN = np.radians(4.0)


def _turn_about(X: np.ndarray, Y: np.ndarray, a: np.ndarray, p: np.ndarray) -> tuple[float, np.ndarray]:
    """The turn θ about the line (unit ``a`` through ``p``) that best maps points ``X`` onto ``Y`` (m, 3)
    (least squares in the plane across the line) and each point's error after it [m]."""
    x, y = X - p, Y - p
    xp, yp = x - np.outer(x @ a, a), y - np.outer(y @ a, a)
    th = float(np.arctan2(np.sum(np.cross(xp, yp) @ a), np.sum(xp * yp)))
    return th, np.linalg.norm(x @ axis_angle(a, th).T + p - Y, axis=1)


def axis_consistency(points: np.ndarray, visible: np.ndarray, art: Articulation, *, tol_m: float = 0.012,
                     min_points: int = 6, seed: int = 0) -> dict:
    """Does the part move about one joint throughout? The trusted frames split in two halves in time;
    each half's motion relative to its own first frame gives an axis (revolute: the common null vector
    of Rₜ − I and a point on it; prismatic: the mean displacement's direction). A slide's two directions
    must agree within `AXIS_SPLIT_MAX_DEG`; a hinge's second half must be explained by a turn about the
    first half's axis within `AXIS_OFFSET_MAX_MM_PER_DEG` of point error per degree beyond its own rigid fit
    (the halves' angle and lines' distance are reported: a half turning 10° places its own axis too
    poorly to judge by). The paper's Wan and Kling failure, "revolving around the wrong axis" (Sec. IV),
    turns the part about another axis partway. Returns {"angle_deg", "distance_m", "offset_mm_per_deg",
    "consistent", "reason"}; ``consistent`` None when a half turns or moves too little to be judged."""
    P, V = np.asarray(points, dtype=np.float64), np.asarray(visible, bool)
    frames = np.nonzero(art.trusted)[0]
    out = {"angle_deg": None, "distance_m": None, "offset_mm_per_deg": None, "consistent": None,
           "reason": "too few trusted frames to split"}
    if art.kind not in ("revolute", "prismatic") or len(frames) < 6:
        return out
    # split where the joint has gone half its trusted way (the motion, not the clock, is what is halved),
    # by the rigid fits' own values (a door's θ may come from its plane since: `_plane_track`)
    q = art.q if art.q_fit is None else np.where(np.isfinite(art.q_fit), art.q_fit, art.q)
    qs = np.abs(q[frames])
    mid = frames[int(np.searchsorted(qs, 0.5 * qs.max()))] if qs.max() > 0 else frames[len(frames) // 2]
    halves = [frames[frames <= mid], frames[frames >= mid]]
    rng = np.random.default_rng(seed)
    axes = []
    for h in halves:
        if len(h) < 3:
            return {**out, "reason": "a half of the trusted frames has fewer than 3 frames"}
        ref = h[0]
        Rs, ts, fits = [], [], []  # fits: (frame, its inlier tracks) for the second half's test below
        for t in h[1:]:
            m = np.nonzero(art.part & V[ref] & V[t])[0]
            if len(m) < min_points:
                continue
            fit = ransac_rigid(P[ref, m], P[t, m], tol_m=tol_m, rng=rng)
            if fit is None or fit[2].sum() < min_points:
                continue
            Rs.append(fit[0])
            ts.append(fit[1])
            fits.append((t, m[fit[2]]))
        if len(Rs) < 2:
            return {**out, "reason": "a half has fewer than 2 rigid frames"}
        c = P[ref, art.part & V[ref]].mean(axis=0)
        if art.kind == "revolute":
            turn = max(rotation_angle(R) for R in Rs)
            if turn < np.radians(5.0):
                return {**out, "reason": f"a half turns only {np.degrees(turn):.1f}°: no axis of its own"}
            A = np.concatenate([R - np.eye(3) for R in Rs])
            a = np.linalg.svd(A)[2][-1]
            B = np.concatenate([np.eye(3) - R for R in Rs])
            p = np.linalg.lstsq(B, np.concatenate(ts), rcond=None)[0]
            axes.append((a, p + a * (a @ (c - p))))
        else:
            d = np.mean([(P[t, art.part & V[ref] & V[t]] - P[ref, art.part & V[ref] & V[t]]).mean(axis=0)
                         for t in h[1:] if (art.part & V[ref] & V[t]).sum() >= min_points], axis=0)
            if np.linalg.norm(d) < 0.005:
                return {**out, "reason": "a half slides under 5 mm: no direction of its own"}
            axes.append((d / np.linalg.norm(d), c))
    (a1, p1), (a2, p2) = axes
    ang = float(np.degrees(np.arccos(np.clip(abs(a1 @ a2), 0.0, 1.0))))
    if art.kind != "revolute":
        ok = ang <= AXIS_SPLIT_MAX_DEG
        reason = (f"the part's direction in the second half of its motion is {ang:.1f}° from the first half's"
                  + (" (consistent)" if ok else f": it moves along the wrong direction (at most {AXIS_SPLIT_MAX_DEG:.0f}°)"))
        return {**out, "angle_deg": round(ang, 2), "consistent": bool(ok), "reason": reason}
    w = p2 - p1
    dist = float(np.linalg.norm(w - (w @ a1) * a1))
    # the second half about the first half's axis, at its largest turn (by its own rigid fits, the
    # ones its axis came from), against that free fit
    ref, best = halves[1][0], None
    for R, tr, (t, idx) in zip(Rs, ts, fits):
        X, Y = P[ref, idx], P[t, idx]
        turn = rotation_angle(R)
        _, err = _turn_about(X, Y, a1, p1)
        free = float(np.median(np.linalg.norm(X @ R.T + tr - Y, axis=1)))
        if best is None or turn > best[0]:
            best = (turn, float(np.median(err)) - free)
    base = {**out, "angle_deg": round(ang, 2), "distance_m": round(dist, 4)}
    if best is None or best[0] < AXIS_OFFSET_MIN_TURN:
        turned = 0.0 if best is None else np.degrees(best[0])
        return {**base, "reason": f"the second half turns only {turned:.1f}°: not judged"}
    per_deg = 1000.0 * max(0.0, best[1]) / float(np.degrees(best[0]))  # [mm per degree]
    ok = per_deg <= AXIS_OFFSET_MAX_MM_PER_DEG
    reason = (f"the part's second half, turned {np.degrees(best[0]):.1f}° (its own fit), about the first half's axis is off "
              f"by {per_deg:.2f} mm per degree beyond its own fit (its own axis {ang:.1f}° and {100 * dist:.1f} cm away)"
              + (" (consistent)" if ok else f": it turns about the wrong axis (at most "
                 f"{AXIS_OFFSET_MAX_MM_PER_DEG:.1f} mm per degree)"))
    return {**base, "offset_mm_per_deg": round(per_deg, 3), "consistent": bool(ok), "reason": reason}
