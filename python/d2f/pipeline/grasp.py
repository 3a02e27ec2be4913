"""Stage "grasp" of the pipeline: candidates on the observed object and the paper's choice among them
(appendix "Grasp Selection"), from the observation and the flow only (issue 12).

- :func:`movable_part_mask` — the part of the object mask whose nearest flow query moves (the
  paper's movable-part filter, appendix "Movable Part Flow Filtering", carried from the queries to
  the pixels): the part to grasp on an articulated object, found without part labels.
- :func:`propose_grasps` — parallel-jaw candidates on D0 inside the grasp mask (`d2f.cloud.grasp_candidates`:
  up to 20 from the camera's view, 20 from straight down), collision-checked against the obstacles and
  the supporting plane of `d2f.pipeline.scene`.
- :func:`rank_grasps` — the thumb's grasp first (within 2 cm, earliest frame), else the grasp nearest
  the movable points; the rest in the order to try them.
- :func:`pinch_grasps` — a cloth (Cover Bowl): top-down pinches where the flow moves first (the
  grasped corner), the fingertips just above the supporting plane.
- :class:`GraspSet` — the candidates and the choice, saved as ``grasps.json`` (robot base frame).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["GraspSet", "early_movers", "flipped", "grasp_set", "movable_part_mask", "pinch_grasps", "pinch_region",
           "propose_grasps", "rank_grasps", "static_share"]

GRASPS_FORMAT = "d2f.grasps/1"


@dataclass
class GraspSet:
    """Candidates (G, 4, 4) TCP poses [m, robot base frame], their widths (G,) [m], scores and views;
    ``order``: indices in the order to try them (the first is the chosen one), with ``reasons``."""

    poses: np.ndarray
    widths: np.ndarray
    scores: np.ndarray
    views: list[str]
    order: list[int]
    reasons: list[str]
    robot: str = "franka_panda"
    frame: str = "robot_base"
    info: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return int(len(self.poses))

    @property
    def chosen(self) -> int:
        return int(self.order[0])

    def to_dict(self) -> dict:
        return {"format": GRASPS_FORMAT, "robot": self.robot, "frame": self.frame,
                "candidates": [{"pose": np.asarray(p).round(6).tolist(), "width_m": round(float(w), 5),
                                "score": round(float(s), 4), "view": v}
                               for p, w, s, v in zip(self.poses, self.widths, self.scores, self.views)],
                "order": [int(i) for i in self.order], "reasons": list(self.reasons), "chosen": self.chosen,
                "info": self.info}

    def save(self, path: str | Path) -> None:
        from d2f._json import write_json_atomic

        write_json_atomic(path, self.to_dict())

    @classmethod
    def load(cls, path: str | Path, robot: str | None = None) -> "GraspSet":
        """Reads ``grasps.json``; ValueError naming the file for another format or (with ``robot``)
        another robot's grasps."""
        from d2f._json import read_json

        path = Path(path)
        d = read_json(path, "grasp file")
        if not isinstance(d, dict) or d.get("format") != GRASPS_FORMAT:
            raise ValueError(f"{path}: not a d2f grasp file (expected format {GRASPS_FORMAT!r})")
        if robot is not None and d.get("robot") != robot:
            raise ValueError(f"{path}: grasps for the robot {d.get('robot')!r}, not for {robot!r}")
        cands = d.get("candidates") or []
        if not isinstance(cands, list) or not all(isinstance(c, dict) for c in cands):
            raise ValueError(f"{path}: expected the candidates as a list of objects")
        if not cands:
            raise ValueError(f"{path}: no grasp candidates")
        try:
            poses = np.array([c["pose"] for c in cands], dtype=np.float64)
            widths = np.array([c["width_m"] for c in cands], dtype=np.float64)
            scores = np.array([c.get("score", 0.0) for c in cands], dtype=np.float64)
        except (KeyError, TypeError, ValueError, OverflowError) as e:
            raise ValueError(f"{path}: malformed candidate ({type(e).__name__}: {e})") from None
        if poses.shape[1:] != (4, 4) or widths.shape != (len(cands),) or scores.shape != (len(cands),) \
                or not np.isfinite(poses).all() or not np.isfinite(widths).all() or not np.isfinite(scores).all():
            raise ValueError(f"{path}: expected finite 4x4 candidate poses, widths and scores")
        order = d.get("order", list(range(len(cands))))
        if not isinstance(order, list) or not order or any(isinstance(i, bool) or not isinstance(i, int) or not 0 <= i < len(cands)
                                                           for i in order):
            raise ValueError(f"{path}: expected the grasp order as a list of candidate indices, got {order!r}"[:300])
        reasons = d.get("reasons", ["given"] * len(order))
        views = [c.get("view", "?") for c in cands]
        info = d.get("info", {})
        for name, value, ok in (("reasons", reasons, isinstance(reasons, list) and all(isinstance(r, str) for r in reasons)),
                                ("views", views, all(isinstance(v, str) for v in views)),
                                ("info", info, isinstance(info, dict)),
                                ("robot", d.get("robot", "franka_panda"), isinstance(d.get("robot", "franka_panda"), str)),
                                ("frame", d.get("frame", "robot_base"), isinstance(d.get("frame", "robot_base"), str))):
            if not ok:
                raise ValueError(f"{path}: malformed {name}: {value!r}"[:300])
        return cls(poses, widths, scores, views, order, reasons, d.get("robot", "franka_panda"),
                   d.get("frame", "robot_base"), info)


def flipped(T: np.ndarray) -> np.ndarray:
    """The same parallel-jaw grasp turned 180° about its approach (fingers swapped)."""
    return np.asarray(T) @ np.diag([-1.0, -1.0, 1.0, 1.0])


def movable_part_mask(flow, mask: np.ndarray, radius_px: float = 12.0) -> np.ndarray:
    """(H, W) bool: the pixels of ``mask`` whose nearest flow query (in I0) is a movable one and lies
    within ``radius_px`` — the movable part, from the flow alone."""
    from d2f import cloud

    m = np.asarray(mask, bool)
    q = np.asarray(flow.query_px, dtype=np.float64)
    mov = np.asarray(flow.movable, bool)
    vs, us = np.nonzero(m)
    if len(q) == 0 or not mov.any() or len(us) == 0:
        return np.zeros_like(m)
    pix = np.c_[us, vs, np.zeros(len(us))].astype(np.float64)
    idx, dist = cloud.knn(np.ascontiguousarray(np.c_[q, np.zeros(len(q))]), np.ascontiguousarray(pix), 1)
    idx, dist = np.asarray(idx)[:, 0], np.asarray(dist)[:, 0]
    keep = mov[idx] & (dist <= radius_px)
    out = np.zeros_like(m)
    out[vs[keep], us[keep]] = True
    return out


def _extent_centre(points: np.ndarray) -> np.ndarray:
    """The middle of the points' extent across (along their horizontal principal axes, 2–98 %
    percentiles) at their mean height: unlike the mean, not drawn towards the side the camera sees
    most densely."""
    p = np.asarray(points, dtype=np.float64)
    xy = p[:, :2] - p[:, :2].mean(axis=0)
    if len(p) < 3:
        return p.mean(axis=0)
    _, V = np.linalg.eigh(np.cov(xy.T))
    proj = xy @ V
    lo, hi = np.percentile(proj, [2, 98], axis=0)
    mid = V @ (0.5 * (lo + hi)) + p[:, :2].mean(axis=0)
    return np.r_[mid, p[:, 2].mean()]


def propose_grasps(obs, scene, *, solid_below_surface: bool = True, seeds: int = 600, seed: int = 0) -> list:
    """`d2f.cloud.grasp_candidates` on ``scene.object_points`` seen from ``obs``'s camera, against
    ``scene.obstacles`` and the supporting plane's height (list of `GraspCandidate`, robot base frame)."""
    from d2f import cloud

    cam = np.asarray(obs.camera.T_robot_cam)[:3, 3]
    obstacles = scene.obstacles if len(scene.obstacles) else None
    return cloud.grasp_candidates(scene.object_points, camera_position=cam, obstacles=obstacles,
                                  table_height=float(scene.table_height), solid_below_surface=solid_below_surface,
                                  seeds=seeds, seed=seed)


def rank_grasps(centers: np.ndarray, flow, *, articulated: bool, scores=None, approaches=None, closings=None,
                movable_points=None, object_points=None, radius: float = 0.02, limit: int = 8) -> tuple[list[int], list[str], int | None]:
    """Indices of grasp candidates (TCP positions ``centers`` (G, 3) [m]) in the order to try them,
    their reasons, and the thumb's frame when the thumb decided (paper appendix "Grasp Selection").

    With a thumb track (``flow.thumb``) that comes within ``radius`` (2 cm) of a grasp: that grasp at
    the earliest frame, then the others within ``radius`` of the thumb there, nearest first. Otherwise
    the paper's fallback: the grasp nearest the movable points (visible at frame 0); candidates within
    ``radius`` of that distance tie. Among them (ours), for an articulated part the grasps whose
    fingers close along the direction the part starts to move (``closings`` (G, 3), within 45°: they
    hold it by its shape, not by friction) come first among those within 2 cm of the farthest along that
    direction (its leading feature, where handles are), then those farthest along it (to 1 cm), then
    where the flow moves the most (farthest from its hinge); for a rigid object, grasps whose
    approach (``approaches`` (G, 3), the TCP z axes) is within 30° of straight down first, then those
    nearest the object's centre across (to 1 cm), nearest its mid-height (to 5 mm), best antipodal ``scores``
    (centre and height from ``object_points``, the observed object, when given).
    Raises ValueError without candidates or movable points.
    """
    from d2f.tasks.grasp_selection import select_grasp

    g = np.asarray(centers, dtype=np.float64)
    if g.ndim != 2 or g.shape[1] != 3 or len(g) == 0:
        raise ValueError(f"expected grasp positions of shape (G, 3) with G >= 1, got {g.shape}")
    if flow is None:  # no flow yet (``d2f grasp`` alone): the object's points are the movable ones
        movable = np.asarray(movable_points, dtype=np.float64)
        thumb, articulated = None, False
    else:
        vis0 = flow.visible[0] & flow.movable
        movable = flow.points[0, vis0]
        thumb = None if flow.thumb is None else np.asarray(flow.thumb, dtype=np.float64)
    choice = select_grasp(g, thumb=thumb, movable_points=movable if len(movable) else None, radius=radius)
    if choice.reason == "thumb":
        d = np.linalg.norm(g - thumb[choice.timestep], axis=1)
        rest = [int(i) for i in np.argsort(d) if d[i] <= radius and i != choice.index][: limit - 1]
        order = [choice.index] + rest
        return order, ["thumb"] * len(order), choice.timestep
    d = np.linalg.norm(g[:, None, :] - movable[None, :, :], axis=2).min(axis=1)
    tied = np.nonzero(d <= d.min() + radius)[0]
    if articulated:
        # ours (the paper's rule leaves the choice among the part's grasps open): the part's leading
        # side first — the grasps farthest along the direction its points start to move (a drawer's
        # front, a door's handle standing off it: where a hand pulls), to 1 cm; then where the flow
        # moves the most (farthest from a hinge)
        P, V = flow.points, flow.visible
        disp = np.where((V & vis0[None, :])[..., None], P - P[0][None], np.nan)
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            mean_disp = np.nanmean(disp, axis=1)  # (T, 3): the part's mean displacement per frame
            size = np.linalg.norm(mean_disp, axis=1)
            early = np.nonzero(size >= 0.03)[0]
            direction = mean_disp[early[0]] if len(early) else mean_disp[int(np.nanargmax(np.where(np.isfinite(size), size, -1)))]
            reach = np.nanmax(np.where(np.isnan(disp[..., 0]), -np.inf, np.linalg.norm(np.nan_to_num(disp), axis=2)), axis=0)
        reach[~np.isfinite(reach)] = np.nan
        d_hat = direction / max(float(np.linalg.norm(direction)), 1e-9) if np.all(np.isfinite(direction)) else np.zeros(3)
        lead = -np.round((g @ d_hat) / 0.01)
        # fingers that close along the pull hold the part by its shape (one finger behind the handle);
        # across it, by friction only
        along = np.zeros(len(g)) if closings is None else \
            -(np.abs(np.asarray(closings, dtype=np.float64) @ d_hat) >= np.cos(np.radians(45.0))).astype(float)
        key = []
        for i in tied:
            near = np.isfinite(reach) & vis0 & (np.linalg.norm(flow.points[0] - g[i], axis=1) <= 0.03)
            key.append(-float(np.nanmedian(reach[near])) if near.any() else 0.0)
        # the leading feature first (within 2 cm of the farthest forward: a handle standing off a
        # door, not the panel's edge behind it, which a side-hinged door's frame may hide), and on it
        # the fingers closing along the pull
        ahead = g[tied] @ d_hat
        behind = (ahead < ahead.max() - 0.02).astype(float)
        tied = tied[np.lexsort((np.asarray(key), lead[tied], along[tied], behind))]
    else:
        # a rigid object: "typically fine to grasp at any stable position". Vertical grasps first (the
        # paper adds its top-down virtual camera for them: on a table they hold against gravity), then
        # those nearest the object's centre across (to 1 cm: the least torque when it is lifted), then
        # the TCP nearest its mid-height (to 5 mm: fingers around its middle, not pinching a rounded
        # top), then the best antipodal score (AnyGrasp's own order).
        body = movable if object_points is None or len(object_points) < 3 else np.asarray(object_points, dtype=np.float64)
        c = _extent_centre(body)  # of the whole observed object: the flow keeps the points that moved, often one side
        lo, hi = np.percentile(body[:, 2], [2, 98])
        sc = np.zeros(len(g)) if scores is None else np.asarray(scores, dtype=np.float64)
        up = np.zeros(len(g)) if approaches is None else -np.asarray(approaches, dtype=np.float64)[:, 2]
        vertical = (up > np.cos(np.radians(30.0))).astype(float)
        across = np.round(np.linalg.norm(g[:, :2] - c[:2], axis=1) / 0.01)
        mid = np.round(np.abs(g[:, 2] - 0.5 * (lo + hi)) / 0.005)
        tied = tied[np.lexsort((-sc[tied], mid[tied], across[tied], -vertical[tied]))]
    order = [int(i) for i in tied[:limit]]
    rest = [int(i) for i in np.argsort(d) if int(i) not in order][: max(0, limit - len(order))]
    order += rest
    return order, ["movable_part"] * len(order), None


ARTICULATED_STATIC_SHARE = 0.15  # a flow whose tracked points stay still at least this often: a part moves, the rest not


def static_share(flow, moved_px: float = 5.0) -> float:
    """The share of the flow's points seen while the object moves that the movable-part filter finds
    static. "While it moves": frames where the movable tracks' median displacement from frame 0 exceeds
    ``moved_px``; a point lost before then (under the hand) says nothing about what moves."""
    tracks, vis, mov = np.asarray(flow.tracks_2d), np.asarray(flow.track_visible, bool), np.asarray(flow.movable, bool)
    if not mov.any():
        return 1.0
    disp = np.where(vis[:, mov], np.linalg.norm(tracks[:, mov] - tracks[0, mov][None], axis=2), np.nan)
    with np.errstate(all="ignore"):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            moving = np.nanmedian(disp, axis=1) > moved_px
    known = vis[moving].any(axis=0) if moving.any() else np.zeros(vis.shape[1], bool)
    return float((~mov & known).sum() / known.sum()) if known.any() else 0.0


def grasp_set(obs, flow, mask: np.ndarray, *, articulated: bool | None = None, grasp_mask: np.ndarray | None = None,
              obstacle_mask: np.ndarray | None = None, solid_below_surface: bool | None = None, seed: int = 0) -> GraspSet:
    """Candidates on the object and their order (paper appendix "Grasp Selection"), from ``obs``, the
    object's ``mask`` on I0 and its ``flow`` (None: no flow yet — a rigid object, ordered as one).

    ``articulated`` (default: from the flow — at least `ARTICULATED_STATIC_SHARE` of its tracked
    points static): the grasp cloud is then the moving part's pixels (`movable_part_mask`) and the
    object's other pixels are obstacles, the part hollow behind its seen surface. ``grasp_mask`` /
    ``obstacle_mask`` override what is grasped and what is avoided (``--oracle``: segmentation).
    ValueError when no collision-free candidate exists.
    """
    from d2f.pipeline.scene import perceive_scene

    share = static_share(flow) if flow is not None else 0.0
    if articulated is None:
        articulated = flow is not None and share >= ARTICULATED_STATIC_SHARE
    if grasp_mask is None:
        grasp_mask = movable_part_mask(flow, mask) if articulated else np.asarray(mask, bool)
        if articulated and grasp_mask.sum() < 20:
            raise ValueError("the flow's moving part covers fewer than 20 pixels of the object: nothing to grasp")
    scene = perceive_scene(obs, mask, grasp_mask=grasp_mask, seed=seed)
    if obstacle_mask is not None:
        from d2f import cloud

        pts, uv = obs.points(obstacle_mask)
        scene.obstacles = pts[cloud.voxel_downsample(pts, 0.01, seed=seed)] if len(pts) else np.zeros((0, 3))
    solid = (not articulated) if solid_below_surface is None else bool(solid_below_surface)
    cands = propose_grasps(obs, scene, solid_below_surface=solid, seed=seed)
    if not cands:
        raise ValueError("no collision-free grasp candidate on the object")
    centers = np.array([np.asarray(g.pose)[:3, 3] for g in cands])
    order, reasons, t = rank_grasps(centers, flow, articulated=articulated, scores=[float(g.score) for g in cands],
                                    approaches=[np.asarray(g.pose)[:3, 2] for g in cands],
                                    closings=[np.asarray(g.pose)[:3, 1] for g in cands], movable_points=scene.object_points,
                                    object_points=scene.object_points)
    return GraspSet(poses=np.array([np.asarray(g.pose) for g in cands]), widths=np.array([float(g.width) for g in cands]),
                    scores=np.array([float(g.score) for g in cands]), views=[str(g.view.name) for g in cands],
                    order=order, reasons=reasons,
                    info={"articulated": bool(articulated), "static_share": round(share, 3), "timestep": t,
                          "solid_below_surface": solid, "grasp_pixels": int(np.asarray(grasp_mask).sum()),
                          "scene": scene.to_dict(),
                          "thumb_frames": 0 if flow is None or flow.thumb is None else int(np.isfinite(flow.thumb[:, 0]).sum())})


PINCH_TIP_CLEARANCE = 0.005  # [m] the closed fingertips above the supporting plane (a cloth pinch)
FINGERTIP_BELOW_TCP = 0.0074  # [m] franka_panda: the fingertips below panda_grasptarget along the approach


def early_movers(flow, *, moved_m: float = 0.03, hold: int = 3) -> tuple[np.ndarray, int]:
    """The flow's points that move first: each point's first frame from which it stays at least
    ``moved_m`` from its frame-0 position for ``hold`` visible frames (a one-frame outlier does not
    count); returns (their indices, that frame). Where a hand takes a cloth, the points near its
    fingers move first. ValueError when no point moves that far."""
    P, V = np.asarray(flow.points), np.asarray(flow.visible, bool)
    T, n = V.shape
    far = V & V[0][None] & (np.linalg.norm(P - P[0][None], axis=2) >= moved_m)
    first = np.full(n, T)
    for i in range(n):
        seen = np.nonzero(V[:, i])[0]
        run = far[seen, i]
        for k in range(len(seen) - hold + 1):
            if run[k:k + hold].all():
                first[i] = seen[k]
                break
    if (first >= T).all():
        raise ValueError(f"no flow point moves {100 * moved_m:.0f} cm for {hold} frames: nowhere the object is taken")
    t = int(first.min())
    return np.nonzero(first <= t + 1)[0], t


def pinch_grasps(obs, flow, mask: np.ndarray, *, seed: int = 0, yaws: int = 4, reach: float = 0.05) -> GraspSet:
    """Top-down pinches of a cloth (Cover Bowl; paper Sec. III-C: the flow of the grasped region drives
    the rigid-grasp plan) where the flow moves most early on. The video's hand hides the very spot it
    holds, so the spot is found from the motion around it: a frame after the first points move
    (`early_movers`), the displacement of the points within ``reach`` of the farthest moved one is fitted
    by a cone d_i = a − b·|x_i − p| (largest at the pinch p, falling off with distance across the
    table), p searched on a 2 mm grid over the cloth D0 shows there (the mask's points). Straight down,
    the TCP so that the closed fingertips are `PINCH_TIP_CLEARANCE` above the supporting plane
    (`d2f.pipeline.scene`, RANSAC on D0), ``yaws`` turns about the vertical (the arm's reach decides
    among them). From the observation and the flow only. ValueError when the flow shows no such motion."""
    from d2f import cloud
    from d2f.pipeline.scene import perceive_scene

    movers, t_first = early_movers(flow)
    P, V = np.asarray(flow.points), np.asarray(flow.visible, bool)
    t = min(t_first + 1, len(P) - 1)
    both = V[0] & V[t]
    disp = np.where(both, np.linalg.norm(P[t] - P[0], axis=1), -np.inf)
    top = int(np.argmax(np.where(np.isin(np.arange(len(disp)), movers), disp, -np.inf)))
    start = P[0, top].copy()
    at = start.copy()
    near = both & (np.linalg.norm(P[0, :, :2] - start[:2], axis=1) <= reach)
    cloth, _ = obs.points(np.asarray(mask, bool))
    if near.sum() >= 6 and len(cloth):
        g = np.arange(-reach, reach + 1e-9, 0.002)
        cand = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2) + start[:2]
        cand = cand[np.linalg.norm(cand - start[:2], axis=1) <= reach]
        flat = lambda xy: np.ascontiguousarray(np.c_[xy, np.zeros(len(xy))])  # noqa: E731
        _, dist = cloud.knn(flat(cloth[:, :2]), flat(cand), 1)
        cand = cand[np.asarray(dist)[:, 0] <= 0.004]  # on the cloth as D0 shows it
        x, d = P[0, near, :2], disp[near]
        best = np.inf
        for c in cand:
            r = np.linalg.norm(x - c, axis=1)
            A = np.c_[np.ones(len(r)), -r]
            coef, *_ = np.linalg.lstsq(A, d, rcond=None)
            err = float(np.sum((A @ coef - d) ** 2)) if coef[1] > 0 else np.inf
            if err < best:
                best, at[:2] = err, c
    scene = perceive_scene(obs, mask, seed=seed)
    z = float(scene.table_height) + PINCH_TIP_CLEARANCE + FINGERTIP_BELOW_TCP
    poses = []
    for k in range(int(yaws)):
        a = np.pi * k / int(yaws)
        T = np.eye(4)
        # TCP z down (the approach), y the closing axis at angle a in the table plane
        T[:3, :3] = np.array([[-np.sin(a), np.cos(a), 0.0], [np.cos(a), np.sin(a), 0.0], [0.0, 0.0, -1.0]])
        T[:3, 3] = [at[0], at[1], z]
        poses.append(T)
    n = len(poses)
    return GraspSet(poses=np.array(poses), widths=np.full(n, 0.04), scores=np.zeros(n), views=["top"] * n,
                    order=list(range(n)), reasons=["moved_first"] * n,
                    info={"articulated": False, "deformable": True, "timestep": None, "first_moved_frame": t_first,
                          "first_movers": int(len(movers)), "top_mover": np.round(start, 4).tolist(),
                          "pinch_point": np.round(at, 4).tolist(), "scene": scene.to_dict()})


def pinch_region(flow, at, *, radii=(0.04, 0.05, 0.06), min_points: int = 3) -> tuple[np.ndarray, np.ndarray, tuple[int, int]]:
    """The grasped region of a pinched cloth and its motion, what the rigid-grasp plan follows (paper
    Sec. III-C): the flow's points within a radius (across the table) of the pinch ``at`` (3,) [m] at
    frame 0, moved by their median displacement per frame. The radius: the smallest of ``radii`` whose
    region stays seen (below) for at least 90 % as many frames as the largest's (the tracks nearest the
    video's hand are the likeliest to be lost under it). A pinch holds a point of the cloth, not an
    orientation: the region turns because it deforms (it hangs from the fingers), so only its
    translation is followed — the region's frame-0 points translated, a pure translation the plan
    reproduces with the gripper kept as it grasped. Returns (points (T, m, 3), visible (T, m), (0, end)):
    end exclusive, after the last frame with ``min_points`` of the region seen (the release: the
    corner falls and its tracks end); frames with fewer are invisible. ValueError with fewer than
    ``min_points`` region points at frame 0."""
    P, V = np.asarray(flow.points), np.asarray(flow.visible, bool)
    at = np.asarray(at, dtype=np.float64)
    r0 = np.linalg.norm(P[0, :, :2] - at[:2], axis=1)

    def end(radius):
        ok = (V & (V[0] & (r0 <= radius))[None]).sum(axis=1) >= min_points
        return int(np.nonzero(ok)[0][-1]) + 1 if ok[0] else 0

    ends = [end(r) for r in radii]
    radius = next(r for r, e in zip(radii, ends) if e >= 0.9 * max(ends))
    region = V[0] & (r0 <= radius)
    if region.sum() < min_points:
        raise ValueError(f"{int(region.sum())} flow points within {100 * radius:.0f} cm of the pinch at frame 0: "
                         f"expected at least {min_points}")
    R0 = P[0, region]
    seen = V[:, region]
    ok = seen.sum(axis=1) >= min_points
    points = np.repeat(R0[None], len(P), axis=0)
    for t in np.nonzero(ok)[0]:
        points[t] += np.median(P[t, region][seen[t]] - R0[seen[t]], axis=0)
    visible = np.repeat(ok[:, None], len(R0), axis=1)
    return points, visible, (0, int(np.nonzero(ok)[0][-1]) + 1)
