"""Stage 7, filter: which tracks belong to the moving part, and which lifted points to trust.

- :func:`movable_tracks` — paper appendix "Movable Part Flow Filtering": a track belongs to the
  movable part if it moves at least 1 px per frame on average.
- :func:`apply_part_masks` — per-frame part masks (paper appendix: a tracked point outside the part's
  mask in a frame is invalid there).
- :func:`reject_outliers_3d` — a point whose displacement from frame 0 departs from that of its
  neighbours (k nearest at t = 0) by more than a robust bound is invisible in that frame.
- :func:`reject_jumps` — a point whose lifted position jumps between visible frames far more than the
  flow moves in that frame has slid off its surface (onto a face behind, or the background): it is
  invisible from then on, as a lost 2D track is.
- :func:`smooth_temporal` — optional centred moving average over each visible run.
"""

from __future__ import annotations

import numpy as np

# paper appendix "Movable Part Flow Filtering": ≥ 1 px/frame average motion = movable
MOVABLE_PX_PER_FRAME = 1.0


def mean_motion_px(tracks: np.ndarray, visible: np.ndarray) -> np.ndarray:
    """Average 2D displacement per frame [px/frame] of each track over its consecutive visible frames."""
    step = np.linalg.norm(np.diff(tracks, axis=0), axis=2)  # (T-1, n)
    both = visible[1:] & visible[:-1]
    step = np.where(both, step, 0.0)
    count = both.sum(axis=0)
    return np.where(count > 0, step.sum(axis=0) / np.maximum(count, 1), 0.0)


def movable_tracks(tracks: np.ndarray, visible: np.ndarray, threshold_px: float = MOVABLE_PX_PER_FRAME) -> np.ndarray:
    """(n,) bool: tracks moving ≥ ``threshold_px`` per frame on average (paper appendix)."""
    return mean_motion_px(tracks, visible) >= threshold_px


def apply_part_masks(tracks: np.ndarray, visible: np.ndarray, part_masks: np.ndarray) -> np.ndarray:
    """visible ∧ (track inside the frame's part mask); ``part_masks`` (T×H×W) bool."""
    T, n = visible.shape
    pm = np.asarray(part_masks, bool)
    if pm.ndim != 3 or pm.shape[0] != T:
        raise ValueError(f"expected part masks of shape ({T}, H, W), got {pm.shape}")
    H, W = pm.shape[1:]
    out = visible.copy()
    uv = np.round(np.nan_to_num(tracks, nan=-1)).astype(int)
    inside = (uv[..., 0] >= 0) & (uv[..., 0] < W) & (uv[..., 1] >= 0) & (uv[..., 1] < H)
    t_idx = np.repeat(np.arange(T)[:, None], n, axis=1)
    hit = np.zeros((T, n), bool)
    hit[inside] = pm[t_idx[inside], uv[..., 1][inside], uv[..., 0][inside]]
    return out & hit


def reject_outliers_3d(points: np.ndarray, visible: np.ndarray, *, k: int = 8, min_dev_m: float = 0.02,
                       mad_factor: float = 5.0) -> np.ndarray:
    """visible ∧ (the point's displacement since t = 0 agrees with its neighbours').

    Neighbours: the ``k`` nearest points at t = 0. A point is rejected at frame t when
    |d_i − median_j d_j| > max(``min_dev_m``, ``mad_factor`` · MAD over the frame).
    """
    T, n = visible.shape
    if n < 3:
        return visible.copy()
    import warnings

    p0 = np.where(visible[0][:, None], points[0], 0.0)
    ok0 = visible[0]
    out = visible.copy()
    if ok0.sum() < 3:
        return out
    k = min(k, int(ok0.sum()) - 1)
    d2 = np.sum((p0[:, None, :] - p0[None, :, :]) ** 2, axis=2)
    d2[:, ~ok0] = np.inf
    np.fill_diagonal(d2, np.inf)
    nbrs = np.argpartition(d2, k - 1, axis=1)[:, :k]  # (n, k): nearest at t = 0 (any order)
    for t in range(1, T):
        vis = out[t] & ok0
        if vis.sum() < 3:
            continue
        disp = np.where(vis[:, None], points[t] - p0, np.nan)  # (n, 3)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN neighbourhoods give NaN: not rejected
            med = np.nanmedian(disp[nbrs], axis=1)
        dev = np.linalg.norm(disp - med, axis=1)
        fin = np.isfinite(dev) & vis
        if not fin.any():
            continue
        bound = max(min_dev_m, mad_factor * 1.4826 * float(np.median(dev[fin])))
        out[t, fin & (dev > bound)] = False
    return out


def reject_jumps(points: np.ndarray, visible: np.ndarray, *, min_jump_m: float = 0.03, factor: float = 5.0) -> np.ndarray:
    """visible, with each point hidden from its first jump on.

    A jump: |P_t − P_s| (s its previous visible frame) > max(``min_jump_m``, ``factor`` · the median
    step of all points visible in both frames).
    """
    T, n = visible.shape
    out = visible.copy()
    last = np.where(visible[0][:, None], points[0], np.nan)
    lost = np.zeros(n, bool)
    for t in range(1, T):
        vis = out[t] & ~lost
        both = vis & np.isfinite(last[:, 0])
        if both.any():
            step = np.linalg.norm(points[t] - last, axis=1)
            bound = max(min_jump_m, factor * float(np.median(step[both])))
            lost |= both & (step > bound)
        vis &= ~lost
        out[t] = vis
        last[vis] = points[t, vis]
    return out


def smooth_temporal(points: np.ndarray, visible: np.ndarray, window: int = 5) -> np.ndarray:
    """Centred moving average of ``window`` frames over each point's visible frames (NaN elsewhere)."""
    if window <= 1:
        return points.copy()
    T = points.shape[0]
    h = window // 2
    out = np.full_like(points, np.nan)
    p = np.where(visible[..., None], points, 0.0)
    w = visible.astype(np.float64)
    cp = np.concatenate([np.zeros((1,) + p.shape[1:]), np.cumsum(p, axis=0)])
    cw = np.concatenate([np.zeros((1,) + w.shape[1:]), np.cumsum(w, axis=0)])
    lo = np.clip(np.arange(T) - h, 0, T)
    hi = np.clip(np.arange(T) + h + 1, 0, T)
    s = cp[hi] - cp[lo]
    c = cw[hi] - cw[lo]
    avg = s / np.maximum(c, 1)[..., None]
    out[visible] = avg[visible]
    return out
