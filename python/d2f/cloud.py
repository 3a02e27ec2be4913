"""d2f.cloud — point-cloud processing and grasp candidates (C++ engine, PCL inside).

Points are (N, 3) float64 arrays in metres. Import explicitly: ``from d2f import cloud``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from d2f import _core
from d2f._options import make_options
from d2f._core import GraspCandidate, GraspOptions, GraspView, PlaneFit

__all__ = [
    "GraspCandidate",
    "GraspOptions",
    "GraspView",
    "PlaneFit",
    "crop_box",
    "estimate_normals",
    "fit_plane",
    "grasp_candidates",
    "knn",
    "remove_outliers",
    "voxel_downsample",
]


def _points(a, name: str) -> np.ndarray:
    from d2f._arrays import real_array

    a = np.ascontiguousarray(real_array(a, name))  # complex, string, object, datetime: ValueError
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"expected {name} of shape (N, 3), got {a.shape}")
    return a


def _vector3(v, name: str) -> np.ndarray:
    from d2f._arrays import real_array

    v = real_array(v, name)
    if v.shape != (3,):
        raise ValueError(f"expected {name} of shape (3,), got {v.shape}")
    return v


def _int(value, name: str) -> int:
    from d2f._arrays import count

    return count(value, name, -(2**31), 2**31 - 1)  # the C++ int; its own checks say what is valid


def crop_box(points, lower, upper) -> list[int]:
    """Indices of the ``points`` (N, 3) [m] inside the axis-aligned box [lower, upper] (3,) [m]."""
    return _core.crop_box(_points(points, "points"), _vector3(lower, "lower"), _vector3(upper, "upper"))


def knn(points, queries, k: int):
    """(indices (M, k) int32, distances (M, k) [m]) of the ``k`` nearest ``points`` (N, 3) to each query (M, 3)."""
    return _core.knn(_points(points, "points"), _points(queries, "queries"), _int(k, "k"))


def estimate_normals(points, k: int, viewpoint) -> np.ndarray:
    """(N, 3) unit normals by PCA over the ``k`` nearest neighbours, turned towards ``viewpoint`` (3,) [m]."""
    return _core.estimate_normals(_points(points, "points"), _int(k, "k"), _vector3(viewpoint, "viewpoint"))


def remove_outliers(points, k: int = 20, std_ratio: float = 2.0) -> list[int]:
    """Indices of the ``points`` kept by the statistical outlier filter (mean distance to ``k`` neighbours
    within ``std_ratio`` standard deviations)."""
    return _core.remove_outliers(_points(points, "points"), _int(k, "k"), std_ratio)


def voxel_downsample(points, voxel: float = 0.015, seed: int = 0) -> np.ndarray:
    """Indices of one random point per occupied cube of side ``voxel`` [m] (paper: 1.5 cm)."""
    from d2f._arrays import count

    return np.asarray(_core.voxel_downsample(_points(points, "points"), voxel, count(seed, "seed", 0, 2**64 - 1)),
                      dtype=np.int64)


def fit_plane(points, distance_threshold: float = 0.005, max_iterations: int = 1000, seed: int = 0,
              axis=None, max_angle_deg: float = 15.0) -> PlaneFit:
    """The plane ``normal . p + offset = 0`` with the most ``points`` within ``distance_threshold`` [m],
    by RANSAC (PCL) over at most ``max_iterations`` samples, refit by least squares on its inliers;
    deterministic for a ``seed``. With an ``axis`` (3,), only planes whose normal lies within
    ``max_angle_deg`` of ±axis count (the table for ``axis=(0, 0, 1)``, even beside a larger wall), and
    the normal points along the axis; without one it points towards +z (ties: +x). Returns a `PlaneFit`
    (``normal`` (3,), ``offset`` [m], ``inliers`` (M,) ascending, ``rms`` [m]); no plane found gives
    empty ``inliers``."""
    points = _points(points, "points")
    if axis is None:
        axis = np.zeros(3)
    else:
        from d2f._arrays import real_array

        axis = real_array(axis, "axis")
        if axis.shape != (3,):
            raise ValueError(f"expected axis of shape (3,), got {axis.shape}")
    from d2f._arrays import count

    return _core.fit_plane(points, distance_threshold, _int(max_iterations, "max_iterations"),
                           count(seed, "seed", 0, 2**64 - 1), axis=axis,
                           max_angle=float(np.radians(max_angle_deg)))


def grasp_candidates(points, normals=None, *, camera_position, obstacles=None, k_normals: int = 15,
                     **options: Any) -> list[GraspCandidate]:
    """Parallel-jaw grasp candidates on an object's cloud (paper appendix "Grasp Selection": up to 20
    from the camera's view and 20 from straight down, collision-filtered). ``normals`` default to PCA
    normals facing the camera; keyword options are the fields of `GraspOptions` (``table_height``,
    ``solid_below_surface``, ``per_view``, ...)."""
    points = _points(points, "points")
    from d2f._arrays import real_array

    camera_position = real_array(camera_position, "camera_position")
    if normals is None:
        normals = estimate_normals(points, min(k_normals, len(points)), camera_position)
    normals = _points(normals, "normals")
    obstacles = np.zeros((0, 3)) if obstacles is None else _points(obstacles, "obstacles")
    opts = make_options(GraspOptions, options, "grasp")
    return _core.grasp_candidates(points, normals, camera_position, obstacles, opts)
