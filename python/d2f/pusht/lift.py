"""Planar rigid lifting of the T's 2D tracks (the Push-T flow's default depth stage, issue 12).

The T is rigid and slides on the board, so each frame of the dream is one planar motion of it: a
rotation about the board's normal and a translation along the board (3 DoF). The flow's query points
are lifted once with D0 (the observation's depth); each frame's planar motion is the one that best
reprojects them onto their 2D tracks (robust Gauss–Newton on the reprojection error, Huber weights,
started from the previous frame; tracks beyond ``reproj_px`` of the fit are outliers, the fit is
redone on the inliers). This is rigid mode (PnP against D0, `d2f.flow.rigid_poses`) with the board's
constraint: general 6-DoF PnP of a flat, oblique T confuses depth with tilt and drifts by up to 2 cm
by the dream's end, the planar fit does not. A point is visible in a frame when its track is, it is an
inlier of the fit and its D0 surface normal, moved with the T, still faces the camera. No depth video
is read.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

__all__ = ["planar_lift"]


def _basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(n, a)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(n, e1)


def _rot(n: np.ndarray, theta: float) -> np.ndarray:
    K = np.array([[0.0, -n[2], n[1]], [n[2], 0.0, -n[0]], [-n[1], n[0], 0.0]])
    return np.eye(3) + np.sin(theta) * K + (1.0 - np.cos(theta)) * (K @ K)


def planar_lift(flow, depth0, board, *, reproj_px: float = 3.0, min_points: int = 6, iterations: int = 15,
                min_facing: float = 0.1):
    """A copy of ``flow`` (`d2f.flow.ObjectFlow` of the T) with ``points`` and ``visible`` recomputed by
    planar rigid lifting (see the module doc) from its 2D tracks, D0 (H×W [m]) and the board's plane
    (``board``: ``normal`` (3,) up, as `d2f.pusht.segment.Board`). Frames without ``min_points`` inlier
    tracks have no visible point."""
    from d2f.flow.depth import surface_normals

    cam = flow.camera
    d0 = np.asarray(depth0, dtype=np.float64)
    q = np.asarray(flow.query_px, dtype=np.float64)
    qi = np.round(q).astype(int)
    z0 = d0[qi[:, 1], qi[:, 0]]
    ok0 = z0 > 0
    P = cam.cam_to_robot(cam.backproject(q, np.where(ok0, z0, 1.0)))
    normals = cam.T_robot_cam[:3, :3] @ np.nan_to_num(surface_normals(d0.astype(np.float32), q, cam)).T  # (3, n)
    n = np.asarray(board.normal, dtype=np.float64)
    n = n / np.linalg.norm(n)
    e1, e2 = _basis(n)
    c = P[ok0].mean(axis=0) if ok0.any() else np.zeros(3)
    Rc, tc = cam.T_robot_cam[:3, :3].T, -cam.T_robot_cam[:3, :3].T @ cam.T_robot_cam[:3, 3]  # robot -> camera
    cam_pos = cam.T_robot_cam[:3, 3]
    K = cam.K

    def moved(x, idx):
        R = _rot(n, x[0])
        return (P[idx] - c) @ R.T + c + x[1] * e1 + x[2] * e2

    def project(X):
        pc = X @ Rc.T + tc
        uv = pc @ K.T
        return uv[:, :2] / uv[:, 2:3], pc[:, 2]

    def residual(x, idx, obs):
        uv, zc = project(moved(x, idx))
        r = uv - obs
        r[zc <= 0] = 1e3
        return r

    T, N = flow.tracks_2d.shape[:2]
    points = np.full((T, N, 3), np.nan)
    visible = np.zeros((T, N), bool)
    x = np.zeros(3)
    fitted = np.zeros(T, bool)
    reproj = np.full(T, np.nan)
    for t in range(T):
        obs_all = flow.tracks_2d[t]
        cand = np.nonzero(flow.track_visible[t] & ok0 & np.isfinite(obs_all).all(axis=1))[0]
        if t == 0:
            inl, x = cand, np.zeros(3)
        else:
            if len(cand) < min_points:
                continue
            obs = obs_all[cand]
            idx = cand
            for rnd in range(2):  # fit on all candidates (Huber), then on the inliers
                for _ in range(iterations):
                    r = residual(x, idx, obs).ravel()
                    J = np.empty((len(r), 3))
                    for k in range(3):
                        dx = np.zeros(3)
                        dx[k] = 1e-6
                        J[:, k] = (residual(x + dx, idx, obs).ravel() - r) / 1e-6
                    a = np.abs(r)
                    w = np.where(a <= 1.5, 1.0, 1.5 / np.maximum(a, 1e-12))
                    H = J.T @ (J * w[:, None])
                    step = np.linalg.solve(H + 1e-9 * np.eye(3), -J.T @ (w * r))
                    x = x + step
                    if np.abs(step).max() < 1e-8:
                        break
                e = np.linalg.norm(residual(x, cand, obs_all[cand]), axis=1)
                keep = e < reproj_px
                if keep.sum() < min_points:
                    break
                idx, obs = cand[keep], obs_all[cand[keep]]
            e = np.linalg.norm(residual(x, cand, obs_all[cand]), axis=1)
            inl = cand[e < reproj_px]
            if len(inl) < min_points:
                continue
            reproj[t] = float(np.median(e[e < reproj_px]))
        fitted[t] = True
        X = moved(x, np.arange(N))
        points[t] = X
        nt = _rot(n, x[0]) @ normals  # (3, N) moved normals
        ray = cam_pos[None, :] - X
        facing = (nt.T * ray).sum(axis=1) / np.maximum(np.linalg.norm(ray, axis=1), 1e-12)
        vis = np.zeros(N, bool)
        vis[inl] = True
        vis &= ~(facing < min_facing)  # NaN normals (no depth around the point): not judged
        visible[t] = vis
    visible &= visible[0][None, :]
    points[~visible] = np.nan
    prov = dict(flow.provenance)
    backends = dict(prov.get("backends", {}))
    backends["depth"] = {"backend": "planar-pnp", "frames_with_pose": int(fitted.sum()),
                         "median_reproj_px": float(np.nanmedian(reproj[1:])) if T > 1 and fitted[1:].any() else 0.0,
                         "board_normal": n.round(6).tolist(), "reproj_px": reproj_px}
    prov["backends"] = backends
    prov["visible_fraction"] = float(visible.mean())
    return replace(flow, points=points, visible=visible, provenance=prov)
