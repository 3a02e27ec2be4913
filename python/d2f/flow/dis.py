"""Plain chained DIS: OpenCV's DIS dense optical flow, frame to frame, with a forward–backward check.

The baseline of issue 13 ("plain chained DIS"), not the real-video tracker: each query point is moved
by the forward flow sampled (bilinearly) at its position, the backward flow at the new position must
bring it back within ``fb_threshold`` [px, full resolution], else the point is lost — and a lost point
stays lost (no re-acquisition, no motion model). Flow is computed on grey images scaled so that their
long side is ``long_side`` px; positions are kept and reported at full resolution.

DIS: Kroeger et al., "Fast Optical Flow using Dense Inverse Search", ECCV 2016 (``cv2.DISOpticalFlow``,
preset MEDIUM by default).
"""

from __future__ import annotations

import cv2
import numpy as np

from d2f.flow.track import chain_tracks

_PRESETS = {"ultrafast": cv2.DISOPTICAL_FLOW_PRESET_ULTRAFAST, "fast": cv2.DISOPTICAL_FLOW_PRESET_FAST,
            "medium": cv2.DISOPTICAL_FLOW_PRESET_MEDIUM}


def bilinear(field: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """``field`` (h×w×c) sampled at ``pts`` (m×2) (x, y) [px of the field] → (m×c); edges clamped."""
    h, w = field.shape[:2]
    x = np.clip(pts[:, 0], 0.0, w - 1.0)
    y = np.clip(pts[:, 1], 0.0, h - 1.0)
    x0 = np.minimum(np.floor(x).astype(np.int64), w - 2 if w > 1 else 0)
    y0 = np.minimum(np.floor(y).astype(np.int64), h - 2 if h > 1 else 0)
    x1, y1 = np.minimum(x0 + 1, w - 1), np.minimum(y0 + 1, h - 1)
    ax, ay = (x - x0)[:, None], (y - y0)[:, None]
    return ((1 - ay) * ((1 - ax) * field[y0, x0] + ax * field[y0, x1])
            + ay * ((1 - ax) * field[y1, x0] + ax * field[y1, x1]))


class ChainedDIS:
    """DIS dense flow chained frame to frame with a forward–backward check (a ``Tracker``).

    ``long_side`` [px]: the flow is computed on frames resized so their long side is this (never
    enlarged; None or 0: full resolution); ``fb_threshold`` [px at full resolution]: a point whose
    forward-then-backward position misses its start by more is lost from then on; ``preset``:
    ``"medium"`` (default), ``"fast"`` or ``"ultrafast"``. A point that leaves the image is lost too.
    """

    name = "chained-dis"

    def __init__(self, long_side: int | None = 640, fb_threshold: float = 2.0, preset: str = "medium"):
        if preset not in _PRESETS:
            raise ValueError(f"expected preset one of {sorted(_PRESETS)}, got {preset!r}")
        if long_side is not None and long_side < 0:
            raise ValueError(f"expected long_side ≥ 0 px (0 or None: full resolution), got {long_side}")
        if not np.isfinite(fb_threshold) or fb_threshold <= 0:
            raise ValueError(f"expected fb_threshold > 0 px, got {fb_threshold}")
        self.long_side = int(long_side) if long_side else 0
        self.fb_threshold = float(fb_threshold)
        self.preset = preset

    def params(self) -> dict:
        return {"long_side": self.long_side, "fb_threshold": self.fb_threshold, "preset": self.preset}

    def _scale(self, h: int, w: int) -> float:
        return min(1.0, self.long_side / max(h, w)) if self.long_side else 1.0

    def track(self, frames: np.ndarray, queries: np.ndarray, progress: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """``frames`` (T×H×W×3 uint8 RGB), ``queries`` (n×2) (u, v) [px] on frame 0 → tracks (T×n×2) [px,
        NaN where lost] and visible (T×n) bool."""
        frames = np.asarray(frames)
        if frames.ndim != 4 or frames.shape[-1] != 3 or frames.dtype != np.uint8:
            raise ValueError(f"expected frames as T×H×W×3 uint8 RGB, got shape {frames.shape} and dtype {frames.dtype}")
        T, H, W = frames.shape[:3]
        q = np.asarray(queries, dtype=np.float64).reshape(-1, 2)
        alive = np.all(np.isfinite(q), axis=1) & (q[:, 0] >= 0) & (q[:, 0] <= W - 1) & (q[:, 1] >= 0) & (q[:, 1] <= H - 1)
        s = self._scale(H, W)
        size = (max(1, round(W * s)), max(1, round(H * s)))
        sx, sy = size[0] / W, size[1] / H  # exact per-axis factors after rounding
        dis = cv2.DISOpticalFlow_create(_PRESETS[self.preset])

        def gray(rgb):
            g = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
            return g if size == (W, H) else cv2.resize(g, size, interpolation=cv2.INTER_AREA)

        scale = np.array([sx, sy])

        def step(prev, cur, p0):
            fwd = dis.calc(prev, cur, None)
            bwd = dis.calc(cur, prev, None)
            p1 = p0 + bilinear(fwd, p0 * scale) / scale
            pb = p1 + bilinear(bwd, p1 * scale) / scale
            return p1, np.linalg.norm(pb - p0, axis=1) <= self.fb_threshold

        return chain_tracks(frames, q, gray, step, "track (chained DIS)", progress, alive0=alive)
