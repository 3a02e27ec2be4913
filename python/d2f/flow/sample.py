"""Stage 3, sample: n query pixels on the object mask, spread out in 3D (paper Sec. III-B).

Erode the mask (keeps queries off the object's silhouette, where depth mixes object and background),
keep pixels with valid D0 (holes never enter the sampling — docs/design.rst, Pitfalls), lift them with D0 and
pick n by farthest-point sampling in 3D from a seeded start.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from d2f.flow.camera import Camera

MAX_POINTS = 1024
FRACTION = 0.01


def default_num_points(mask_pixels: int) -> int:
    """n = min(ceil(1 % of the mask's pixels), 1024)."""
    return max(1, min(math.ceil(FRACTION * mask_pixels), MAX_POINTS))


def farthest_point_sampling(points: np.ndarray, n: int, seed: int) -> np.ndarray:
    """Indices of n of ``points`` (N×3), each the farthest from those before; the first one seeded."""
    N = len(points)
    if n >= N:
        return np.arange(N)
    rng = np.random.default_rng(seed)
    p = np.ascontiguousarray(points, dtype=np.float64)
    p = p - p.mean(axis=0)
    x, y, z = (np.ascontiguousarray(p[:, k]) for k in range(3))
    chosen = np.empty(n, dtype=np.int64)
    chosen[0] = rng.integers(N)
    d2 = np.full(N, np.inf)
    tmp, acc = np.empty(N), np.empty(N)
    for i in range(n):
        if i:
            chosen[i] = int(np.argmax(d2))
        c = p[chosen[i]]
        np.subtract(x, c[0], out=tmp); np.multiply(tmp, tmp, out=acc)
        np.subtract(y, c[1], out=tmp); tmp *= tmp; acc += tmp
        np.subtract(z, c[2], out=tmp); tmp *= tmp; acc += tmp
        np.minimum(d2, acc, out=d2)
    return chosen


def sample_queries(mask: np.ndarray, depth0: np.ndarray, camera: Camera, n: int | None = None, *,
                   seed: int = 0, erode_px: int = 3, max_candidates: int = 20000) -> np.ndarray:
    """Query pixels (n×2) [px] (u, v) at integer pixel centres, on ``mask`` with valid ``depth0``.

    ``n`` defaults to :func:`default_num_points` of the mask's size. Candidates are first thinned to
    ``max_candidates`` at random (seeded) to bound the cost of farthest-point sampling.
    """
    mask = np.asarray(mask, dtype=bool)
    if not mask.any():
        raise ValueError("the mask is empty: no pixel of the object to sample")
    m = mask
    if erode_px > 0:
        k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * erode_px + 1, 2 * erode_px + 1))
        eroded = cv2.erode(mask.astype(np.uint8), k).astype(bool)
        m = eroded if (eroded & (depth0 > 0)).any() else mask  # a thin object keeps its unreduced mask
    valid = m & (depth0 > 0)
    if not valid.any():
        raise ValueError(f"no pixel of the object mask ({int(mask.sum())} px) has valid depth in D0: cannot lift queries")
    if n is None:
        n = default_num_points(int(mask.sum()))
    if n < 1:
        raise ValueError(f"expected n ≥ 1 query points, got {n}")
    v, u = np.nonzero(valid)
    rng = np.random.default_rng(seed)
    if len(u) > max_candidates:
        keep = np.sort(rng.choice(len(u), max_candidates, replace=False))
        u, v = u[keep], v[keep]
    uv = np.stack([u, v], axis=1).astype(np.float64)
    xyz = camera.backproject(uv, depth0[v, u])
    idx = farthest_point_sampling(xyz, n, seed)
    return uv[idx]
