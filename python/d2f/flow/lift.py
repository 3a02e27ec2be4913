"""Stage 6, lift: 2D tracks + metric depth → points (T×n×3) [m] in the robot frame (paper Sec. III-A).

visible = track visibility ∧ valid depth under the point ∧ no depth discontinuity under the point.
Depth is read bilinearly from the 2×2 pixels around the sub-pixel track; a point whose 3×3 pixel
neighbourhood holds a hole or spans more than ``discontinuity_m`` is not lifted (it may straddle the
object's edge and the background behind it).
"""

from __future__ import annotations

import numpy as np

from d2f.flow.camera import Camera


def sample_depth(depth: np.ndarray, uv: np.ndarray, discontinuity_m: float = 0.02,
                 discontinuity_rel: float = 0.02) -> tuple[np.ndarray, np.ndarray]:
    """Depth at sub-pixel ``uv`` (n×2) in ``depth`` (H×W) → (z (n,) [m], ok (n,) bool).

    A point is ok when its 3×3 neighbourhood is all valid and spans at most
    ``discontinuity_m + discontinuity_rel · z``.
    """
    H, W = depth.shape
    uv = np.asarray(uv, dtype=np.float64)
    n = len(uv)
    z = np.full(n, np.nan)
    ok = np.all(np.isfinite(uv), axis=1)
    ok &= (uv[:, 0] >= 0) & (uv[:, 0] <= W - 1) & (uv[:, 1] >= 0) & (uv[:, 1] <= H - 1)
    if not ok.any():
        return z, ok
    i = np.nonzero(ok)[0]
    u, v = uv[i, 0], uv[i, 1]
    u0 = np.clip(np.floor(u).astype(int), 0, W - 2)
    v0 = np.clip(np.floor(v).astype(int), 0, H - 2)
    fu, fv = u - u0, v - v0
    d00, d01 = depth[v0, u0], depth[v0, u0 + 1]
    d10, d11 = depth[v0 + 1, u0], depth[v0 + 1, u0 + 1]
    zi = (1 - fv) * ((1 - fu) * d00 + fu * d01) + fv * ((1 - fu) * d10 + fu * d11)
    # 3×3 neighbourhood of the nearest pixel
    uc = np.clip(np.round(u).astype(int), 1, W - 2)
    vc = np.clip(np.round(v).astype(int), 1, H - 2)
    nb = np.stack([depth[vc + dv, uc + du] for dv in (-1, 0, 1) for du in (-1, 0, 1)], axis=1)
    good = np.all(nb > 0, axis=1) & (zi > 0)
    span = nb.max(axis=1) - nb.min(axis=1)
    good &= span <= discontinuity_m + discontinuity_rel * zi
    z[i[good]] = zi[good]
    ok[i] = good
    return z, ok


def lift_tracks(tracks: np.ndarray, visible: np.ndarray, depth_video: np.ndarray, camera: Camera, *,
                discontinuity_m: float = 0.02) -> tuple[np.ndarray, np.ndarray]:
    """Tracks (T×n×2) [px], visibility (T×n), depth (T×H×W) [m] → points (T×n×3) [m, robot], visible (T×n).

    Invisible entries are NaN.
    """
    T, n = visible.shape
    points = np.full((T, n, 3), np.nan)
    vis = np.zeros((T, n), bool)
    for t in range(T):
        idx = np.nonzero(visible[t])[0]
        if not idx.size:
            continue
        z, ok = sample_depth(depth_video[t], tracks[t, idx], discontinuity_m)
        idx, z = idx[ok], z[ok]
        points[t, idx] = camera.cam_to_robot(camera.backproject(tracks[t, idx], z))
        vis[t, idx] = True
    return points, vis
