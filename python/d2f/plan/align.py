"""Time alignment of video flow to plan steps (paper Sec. III-A: "a time-aligned target P̃_t derived
from the video object flow (e.g., via uniform time-warping or nearest-shape matching)").

Convention: plan step h = 1..H follows q_h; step 0 is the start (video frame 0, q_0), so the H
targets cover frames (0, T−1], the last target being the last frame.
"""

from __future__ import annotations

import numpy as np

from d2f._arrays import real_array

__all__ = ["time_align", "nearest_frame"]

METHODS = ("uniform", "nearest_shape")
MAX_STEPS = 10_000  # plan steps: more is a mistake (the optimiser's problem grows with steps x points)


def _check_flow(points: np.ndarray, visible: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    points = real_array(points, "points")
    visible = np.asarray(visible)
    if points.ndim != 3 or points.shape[2] != 3:
        raise ValueError(f"expected points of shape (T, n, 3), got {points.shape}")
    if visible.shape != points.shape[:2]:
        raise ValueError(f"expected visible of shape {points.shape[:2]} to match points, got {visible.shape}")
    if visible.dtype != np.bool_:
        raise ValueError(f"expected visible as bool, got {visible.dtype}")
    if points.shape[0] < 2:
        raise ValueError(f"need a flow of at least 2 frames, got {points.shape[0]}")
    if points.shape[1] == 0:
        raise ValueError("the flow has no points")
    if not np.isfinite(points[visible]).all():
        raise ValueError("points must be finite where visible")
    return points, visible


def time_align(points, visible, steps: int, method: str = "uniform") -> tuple[np.ndarray, np.ndarray]:
    """Video flow (T, n, 3) + visibility (T, n) → plan targets (H, n, 3) + visibility (H, n).

    ``uniform``: time-warping — step h samples the flow at s = h (T − 1) / H, linearly interpolated
    between frames; an entry is visible when both frames it mixes are.
    ``nearest_shape``: step h takes the frame whose cumulative shape change (mean displacement of the
    points visible in consecutive frames) is nearest to h / H of the total, so plan steps are spread
    evenly over the object's motion rather than over video time; falls back to uniform without motion.
    Invisible target entries are NaN.
    """
    points, visible = _check_flow(points, visible)
    if isinstance(steps, (bool, np.bool_)) or not isinstance(steps, (int, np.integer)) or not 1 <= steps <= MAX_STEPS:
        raise ValueError(f"steps must be a positive integer of at most {MAX_STEPS}, got {steps!r}")
    if method not in METHODS:
        raise ValueError(f"unknown time-alignment method {method!r}; expected one of {METHODS}")
    t = points.shape[0]
    if method == "nearest_shape":
        both = visible[1:] & visible[:-1]
        step = np.linalg.norm(np.diff(points, axis=0), axis=2)
        counts = both.sum(axis=1)
        disp = np.where(counts > 0, np.where(both, step, 0.0).sum(axis=1) / np.maximum(counts, 1), 0.0)
        arc = np.concatenate([[0.0], np.cumsum(disp)])
        if arc[-1] > 0.0:
            goals = arc[-1] * np.arange(1, steps + 1) / steps
            frames = np.abs(arc[None, :] - goals[:, None]).argmin(axis=1)
            frames = np.maximum.accumulate(np.maximum(frames, 1))
            frames[-1] = t - 1
            target = np.where(visible[frames][..., None], points[frames], np.nan)
            return target, visible[frames].copy()
    s = np.arange(1, steps + 1) * (t - 1) / steps
    i0 = np.minimum(np.floor(s).astype(int), t - 1)
    i1 = np.minimum(i0 + 1, t - 1)
    alpha = (s - i0)[:, None, None]
    exact = alpha[:, 0, 0] == 0.0
    vis = np.where(exact[:, None], visible[i0], visible[i0] & visible[i1])
    with np.errstate(invalid="ignore"):
        target = (1.0 - alpha) * points[i0] + alpha * np.where(exact[:, None, None], points[i0], points[i1])
    target = np.where(vis[..., None], target, np.nan)
    return target, vis


def nearest_frame(points, visible, current, start: int = 0) -> int:
    """t*: the frame ≥ ``start`` whose visible points are closest (mean distance) to ``current`` (n, 3)
    (paper Sec. III-C, Push-T and Open Door: "the timestep with the closest particle positions")."""
    points, visible = _check_flow(points, visible)
    current = np.asarray(current, dtype=np.float64)
    if current.shape != points.shape[1:]:
        raise ValueError(f"expected current of shape {points.shape[1:]}, got {current.shape}")
    if not 0 <= start < points.shape[0]:
        raise ValueError(f"start must lie in [0, {points.shape[0]}), got {start}")
    d = np.linalg.norm(points[start:] - current[None], axis=2)
    counts = visible[start:].sum(axis=1)
    mean = np.where(counts > 0, np.where(visible[start:], d, 0.0).sum(axis=1) / np.maximum(counts, 1), np.inf)
    if not np.isfinite(mean).any():
        raise ValueError("no frame has a visible point")
    return int(start + np.argmin(mean))
