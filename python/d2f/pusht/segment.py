"""The T segmented from RGB-D: what the Push-T pipeline knows of the T without the simulator (issue 12,
"perception boundary"; paper appendix "Particle Dynamics Model": the four cameras' points, cropped to
the wooden platform's bounds).

Geometry, not labels. The board is the largest plane among the points inside the platform's bounds
(RANSAC, PCL: `d2f.cloud.fit_plane`, its normal within 15 deg of up). A point is on the T when it lies
inside the platform's bounds (x-y) and between ``min_height`` and the T's known height (`TShape.height`)
plus ``height_margin`` above that plane — the board is below, the pusher, a robot's fingers or the
dream's finger stand taller — and is not in a *column*: within ``column_radius`` (x-y) of a point that
stands taller than the T (a finger's or pusher's lower part, which passes the height test, sits under
its own upper part). What is left is grouped into connected components on a ``cell`` x-y grid; the
largest, and any other of at least ``min_component`` of the T's footprint area (the T cut in two by an
occluder), are the T.

In an image, the T's pixels are those whose back-projected points pass that test (`TSegmenter.mask`).
The simulator's segmentation never enters; `tests/python/test_pusht_boundary.py` measures the result
against it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from d2f.pusht.shape import TShape

__all__ = ["Board", "TLocalizer", "TSegmenter", "fit_board"]


@dataclass(frozen=True)
class Board:
    """The board's plane ``normal . p + offset = 0`` (normal up), with its RANSAC inliers' RMS [m]."""

    normal: np.ndarray
    offset: float
    rms: float
    inliers: int

    def height(self, points) -> np.ndarray:
        """(N,) signed height [m] of points (N,3) above the plane."""
        return np.asarray(points, dtype=np.float64) @ self.normal + self.offset


def _in_platform(points, shape: TShape, grow: float = 0.0) -> np.ndarray:
    p = np.asarray(points)
    lo, hi = shape.platform_lower, shape.platform_upper
    return ((p[:, 0] >= lo[0] - grow) & (p[:, 0] <= hi[0] + grow) & (p[:, 1] >= lo[1] - grow)
            & (p[:, 1] <= hi[1] + grow))


def fit_board(points, shape: TShape, *, threshold: float = 0.003, max_points: int = 30000, seed: int = 0) -> Board:
    """The board's plane among ``points`` (N,3) [m, robot frame]: RANSAC (`d2f.cloud.fit_plane`, normal
    within 15 deg of +z) on the points inside the platform's x-y bounds and within 5 cm of its nominal
    top (a scene-file fact, like the bounds). Raises ValueError when no plane is found."""
    from d2f import cloud

    p = np.asarray(points, dtype=np.float64)
    top = shape.platform_lower[2] + 0.005  # TShape keeps the board's top 5 mm above platform_lower
    sel = p[_in_platform(p, shape) & (np.abs(p[:, 2] - top) < 0.05)]
    if len(sel) < 50:
        raise ValueError(f"only {len(sel)} points lie on the platform: no board to find")
    if len(sel) > max_points:
        sel = sel[np.random.default_rng(seed).choice(len(sel), max_points, replace=False)]
    fit = cloud.fit_plane(np.ascontiguousarray(sel), distance_threshold=threshold, max_iterations=1000, seed=seed,
                          axis=np.array([0.0, 0.0, 1.0]), max_angle_deg=15.0)
    if len(fit.inliers) < 0.2 * len(sel):
        raise ValueError(f"no board plane: the best plane holds {len(fit.inliers)} of {len(sel)} platform points")
    return Board(np.asarray(fit.normal, dtype=np.float64), float(fit.offset), float(fit.rms), len(fit.inliers))


class TSegmenter:
    """The T among RGB-D points (see the module doc). ``board``: a fitted `Board` to reuse (the cameras
    and the board do not move); None fits it on the first call and keeps it."""

    name = "board-plane-geometry"

    def __init__(self, shape: TShape, *, board: Board | None = None, min_height: float = 0.003,
                 height_margin: float = 0.006, column_radius: float = 0.008, cell: float = 0.004,
                 min_component: float = 0.15):
        if not (0 < min_height < shape.height and height_margin > 0 and column_radius >= 0 and cell > 0
                and 0 < min_component <= 1):
            raise ValueError(f"expected 0 < min_height < the T's height {shape.height}, height_margin > 0, "
                             f"column_radius >= 0, cell > 0, 0 < min_component <= 1; got {min_height}, "
                             f"{height_margin}, {column_radius}, {cell}, {min_component}")
        self.shape, self.board = shape, board
        self.min_height, self.height_margin = float(min_height), float(height_margin)
        self.column_radius, self.cell, self.min_component = float(column_radius), float(cell), float(min_component)

    def params(self) -> dict:
        return {"min_height": self.min_height, "height_margin": self.height_margin, "column_radius": self.column_radius,
                "cell": self.cell, "min_component": self.min_component,
                "board": None if self.board is None else {"normal": self.board.normal.round(6).tolist(),
                                                          "offset": round(self.board.offset, 6),
                                                          "rms": self.board.rms, "inliers": self.board.inliers}}

    def fit(self, points) -> Board:
        """Fits (and keeps) the board's plane on ``points`` (N,3) when none is kept yet."""
        if self.board is None:
            self.board = fit_board(points, self.shape)
        return self.board

    def points(self, points) -> np.ndarray:
        """(N,) bool: which of ``points`` (N,3) [m, robot frame] are on the T."""
        p = np.asarray(points, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3:
            raise ValueError(f"expected points of shape (N, 3), got {p.shape}")
        out = np.zeros(len(p), bool)
        if len(p) == 0:
            return out
        board = self.fit(p)
        h = board.height(p)
        on = _in_platform(p, self.shape)
        top = self.shape.height + self.height_margin
        cand = np.nonzero(on & (h > self.min_height) & (h < top))[0]
        if len(cand) == 0:
            return out
        tall = p[_in_platform(p, self.shape, grow=0.05) & (h >= top) & (h < 1.0)]
        if len(tall) and self.column_radius > 0:
            from d2f import cloud

            a = np.ascontiguousarray(np.c_[tall[:, :2], np.zeros(len(tall))])
            b = np.ascontiguousarray(np.c_[p[cand, :2], np.zeros(len(cand))])
            _, d2 = cloud.knn(a, b, 1)  # distances [m]
            cand = cand[np.asarray(d2)[:, 0] > self.column_radius]
            if len(cand) == 0:
                return out
        out[cand[self._components(p[cand, :2])]] = True
        return out

    def _components(self, xy) -> np.ndarray:
        """(M,) bool: points of the kept connected components of the x-y occupancy grid."""
        import cv2

        lo = xy.min(axis=0) - 2 * self.cell
        ij = np.floor((xy - lo) / self.cell).astype(np.int64)
        size = ij.max(axis=0) + 3
        grid = np.zeros((int(size[1]), int(size[0])), np.uint8)
        grid[ij[:, 1], ij[:, 0]] = 1
        grid = cv2.morphologyEx(grid, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))  # close one-cell gaps
        n, labels, stats, _ = cv2.connectedComponentsWithStats(grid, connectivity=8)
        if n <= 1:
            return np.zeros(len(xy), bool)
        area = stats[1:, cv2.CC_STAT_AREA] * self.cell ** 2
        t_area = float((4 * self.shape.halves.prod(axis=1)).sum())
        keep = np.zeros(n, bool)
        keep[1 + int(np.argmax(area))] = True
        keep[1:] |= area >= self.min_component * t_area
        return keep[labels[ij[:, 1], ij[:, 0]]]

    def mask(self, depth, camera) -> np.ndarray:
        """(H, W) bool: the T's pixels in a depth image [m] (0 = none) of ``camera`` (`d2f.flow.Camera` or a
        simulator camera): those whose back-projected points are on the T."""
        from d2f.flow.camera import Camera

        cam = camera if isinstance(camera, Camera) else Camera.of(camera)
        d = np.asarray(depth, dtype=np.float64)
        if d.shape != (cam.height, cam.width):
            raise ValueError(f"expected a depth image of the camera's size {cam.height}x{cam.width}, got {d.shape}")
        v, u = np.nonzero(d > 0)
        out = np.zeros(d.shape, bool)
        if len(u) == 0:
            return out
        z = d[v, u]
        K, T = cam.K, cam.T_robot_cam
        y = (v - K[1, 2]) / K[1, 1]
        x = (u - K[0, 2] - K[0, 1] * y) / K[0, 0]
        x, y = x * z, y * z
        # camera -> robot frame, one component at a time (a (N,3) @ (3,3) product is slower here)
        pts = np.empty((len(z), 3))
        for i in range(3):
            pts[:, i] = T[i, 0] * x + T[i, 1] * y + T[i, 2] * z + T[i, 3]
        out[v, u] = self.points(pts)
        return out


class TLocalizer:
    """A `d2f.flow` localiser: the T's mask on I0 from D0 by `TSegmenter` (the flow's localise stage)."""

    name = "pusht-rgbd-segment"

    def __init__(self, depth0, camera, segmenter: TSegmenter):
        self.depth0, self.camera, self.segmenter = depth0, camera, segmenter

    def localize(self, rgb: np.ndarray, object_name: str = "") -> np.ndarray:
        m = self.segmenter.mask(self.depth0, self.camera)
        if not m.any():
            raise ValueError("no pixel of I0 stands on the board at the T's height: the T is not in view")
        return m
