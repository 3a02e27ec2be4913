"""Rigid-motion geometry shared by the perception and planning stages: weighted Kabsch fits, RANSAC
over them, axis-angle rotations and the SO(3) angle about a given axis.

Conventions (docs/design.rst): points (N, 3) float64 [m]; rotations 3×3; transforms 4×4 homogeneous.
"""

from __future__ import annotations

import numpy as np

__all__ = ["kabsch", "ransac_rigid", "axis_angle", "angle_about", "rotation_angle", "transform"]


def kabsch(a: np.ndarray, b: np.ndarray, w: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The rigid motion (R, t) taking points ``a`` (n, 3) onto ``b`` best in (``w``-weighted) least
    squares (Kabsch / Umeyama without scale). @pre n ≥ 3 points not all on a line for a unique R."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    w = np.ones(len(a)) if w is None else np.asarray(w, dtype=np.float64)
    w = w / max(w.sum(), 1e-300)
    ca, cb = w @ a, w @ b
    U, _, Vt = np.linalg.svd(((a - ca) * w[:, None]).T @ (b - cb))
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    R = Vt.T @ D @ U.T
    return R, cb - R @ ca


def transform(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The 4×4 homogeneous transform of rotation ``R`` and translation ``t``."""
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, t
    return T


def ransac_rigid(a: np.ndarray, b: np.ndarray, *, tol_m: float, hypotheses: int = 64,
                 rng: np.random.Generator | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The rigid motion with the most point pairs ``a`` → ``b`` within ``tol_m``: RANSAC over 3-point
    Kabsch fits, refit on the inliers and re-scored once. Returns (R, t, inliers) or None when no
    non-degenerate sample exists (fewer than 3 points, or all on a line)."""
    n = len(a)
    if n < 3:
        return None
    rng = rng if rng is not None else np.random.default_rng(0)
    best = None
    for _ in range(hypotheses):
        s = rng.choice(n, 3, replace=False)
        if np.linalg.matrix_rank(a[s] - a[s].mean(axis=0), tol=1e-4) < 2:
            continue
        R, t = kabsch(a[s], b[s])
        inl = np.linalg.norm(a @ R.T + t - b, axis=1) <= tol_m
        if best is None or inl.sum() > best.sum():
            best = inl
    if best is None or best.sum() < 3:
        return None
    R, t = kabsch(a[best], b[best])
    inl = np.linalg.norm(a @ R.T + t - b, axis=1) <= tol_m
    if inl.sum() >= 3:
        R, t = kabsch(a[inl], b[inl])
    return R, t, inl


def axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """The rotation by ``angle`` [rad] about the unit ``axis`` (Rodrigues)."""
    k = np.asarray(axis, dtype=np.float64)
    k = k / np.linalg.norm(k)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


def rotation_angle(R: np.ndarray) -> float:
    """The angle [rad, 0..π] of rotation ``R`` (from its trace, clamped against rounding)."""
    return float(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))


def angle_about(R: np.ndarray, axis: np.ndarray) -> float:
    """The signed angle [rad] of rotation ``R`` about the unit ``axis`` (exact when R turns about it)."""
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / 2.0
    return float(np.arctan2(v @ np.asarray(axis, dtype=np.float64), (np.trace(R) - 1.0) / 2.0))
