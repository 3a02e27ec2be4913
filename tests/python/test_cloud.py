"""d2f.cloud against SciPy and numpy on the same inputs, and the Python surface of grasps and plane fits."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from d2f import cloud


def test_knn_matches_scipy():
    rng = np.random.default_rng(0)
    pts, q = rng.uniform(size=(2000, 3)), rng.uniform(size=(100, 3))
    idx, dist = cloud.knn(pts, q, 8)
    ref_d, ref_i = cKDTree(pts).query(q, 8)
    np.testing.assert_array_equal(idx, ref_i)
    np.testing.assert_allclose(dist, ref_d, atol=1e-12)


def test_voxel_downsample_one_per_cube():
    rng = np.random.default_rng(1)
    pts = rng.uniform(0, 0.3, size=(20000, 3))
    kept = cloud.voxel_downsample(pts, 0.015, seed=3)
    keys = np.floor(pts / 0.015).astype(int)
    assert len({tuple(k) for k in keys[kept]}) == len(kept) == len({tuple(k) for k in keys})
    np.testing.assert_array_equal(kept, cloud.voxel_downsample(pts, 0.015, seed=3))
    with pytest.raises(ValueError, match=r"shape \(N, 3\)"):
        cloud.voxel_downsample(pts[:, :2])


def test_grasps_on_a_box():
    xs, ys = np.meshgrid(np.arange(-0.06, 0.0601, 0.004), np.arange(-0.025, 0.0251, 0.004))
    top = np.stack([0.5 + xs.ravel(), ys.ravel(), np.full(xs.size, 0.06)], axis=1)
    grasps = cloud.grasp_candidates(top, camera_position=[0.0, 0.0, 0.6], table_height=0.0)
    assert grasps and all(g.width <= 0.08 for g in grasps)
    assert {g.view for g in grasps} <= {cloud.GraspView.camera, cloud.GraspView.top_down}
    assert all(abs(g.pose[1, 1]) > np.cos(np.radians(35)) for g in grasps)  # across the 5 cm side
    with pytest.raises(ValueError, match="unknown grasp option 'jaw'"):
        cloud.grasp_candidates(top, camera_position=[0, 0, 1], jaw=1)


def _tilted_plane_scene(seed=0, inliers=600, outliers=400, noise=0.001):
    """A plane tilted 23° from +z through (0.05, -0.02, 0.7) with Gaussian noise [m] along its normal,
    and uniform outliers around it (40 %), shuffled; returns points, the true inliers' indices and the
    true normal."""
    rng = np.random.default_rng(seed)
    n = np.array([0.25, -0.35, 1.0]) / np.linalg.norm([0.25, -0.35, 1.0])
    a = np.cross(n, [1.0, 0.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    on = np.array([0.05, -0.02, 0.7])
    uv = rng.uniform(-0.3, 0.3, size=(inliers, 2))
    plane = on + uv[:, :1] * a + uv[:, 1:] * b + rng.normal(0.0, noise, size=(inliers, 1)) * n
    pts = np.vstack([plane, on + rng.uniform(-0.4, 0.4, size=(outliers, 3))])
    perm = rng.permutation(len(pts))
    return pts[perm], np.sort(np.argsort(perm)[:inliers]), n


def _svd_plane(p):
    """Least-squares plane (unit normal towards +z, offset) of points p, by numpy's SVD."""
    c = p.mean(axis=0)
    n = np.linalg.svd(p - c)[2][-1]
    n = n if n[2] > 0 else -n
    return n, -n @ c


def _angle_deg(x, y):
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(x, y)), x @ y))


def test_fit_plane_matches_svd_least_squares():
    pts, true, n_true = _tilted_plane_scene()
    fit = cloud.fit_plane(pts, distance_threshold=0.005, max_iterations=1000, seed=0)
    assert isinstance(fit, cloud.PlaneFit)
    assert fit.normal.shape == (3,) and fit.inliers.dtype == np.int64 and fit.inliers.ndim == 1
    assert np.all(np.diff(fit.inliers) > 0)
    assert abs(np.linalg.norm(fit.normal) - 1.0) < 1e-12 and fit.normal[2] > 0
    assert np.isin(true, fit.inliers).all()
    # Against an independent least-squares fit on the true inliers (a few outliers fall within 5 mm).
    n_ref, d_ref = _svd_plane(pts[true])
    assert _angle_deg(fit.normal, n_ref) < 0.05
    assert abs(fit.offset - d_ref) < 1e-4
    assert _angle_deg(fit.normal, n_true) < 0.5
    # The plane is the least-squares plane of the inliers it returns (PCL refits in float).
    n_own, d_own = _svd_plane(pts[fit.inliers])
    assert _angle_deg(fit.normal, n_own) < 1e-3
    assert abs(fit.offset - d_own) < 1e-6
    dist = pts[fit.inliers] @ fit.normal + fit.offset
    assert fit.rms == pytest.approx(np.sqrt(np.mean(dist**2)), rel=1e-9)
    assert np.abs(dist).max() <= 0.005 + 1e-6


def test_fit_plane_defaults_seed_and_axis():
    pts, true, _ = _tilted_plane_scene(seed=1)
    a, b = cloud.fit_plane(pts, seed=5), cloud.fit_plane(pts, seed=5)
    np.testing.assert_array_equal(a.inliers, b.inliers)
    np.testing.assert_array_equal(a.normal, b.normal)
    # A tall wall beside the table: the axis finds the table; without it the wall wins.
    rng = np.random.default_rng(2)
    wall = np.column_stack([np.full(1500, 0.5), rng.uniform(-0.4, 0.4, 1500), rng.uniform(0.1, 0.8, 1500)])
    table = np.column_stack([rng.uniform(-0.15, 0.15, 500), rng.uniform(-0.3, 0.3, 500), np.full(500, 0.02)])
    scene = np.vstack([wall, table]).tolist()  # any (N, 3) array-like
    assert len(cloud.fit_plane(scene).inliers) == 1500
    down = cloud.fit_plane(scene, axis=(0, 0, -1), max_angle_deg=10.0)
    np.testing.assert_array_equal(down.inliers, np.arange(1500, 2000))
    assert down.normal[2] < -0.9999 and down.offset == pytest.approx(0.02, abs=1e-6)
    none = cloud.fit_plane(wall, axis=[0, 0, 1])
    assert len(none.inliers) == 0 and not none.normal.any() and none.rms == 0.0


def test_fit_plane_errors():
    pts, _, _ = _tilted_plane_scene(seed=3, inliers=50, outliers=0)
    with pytest.raises(ValueError, match=r"expected points of shape \(N, 3\), got \(50, 2\)"):
        cloud.fit_plane(pts[:, :2])
    with pytest.raises(ValueError, match=r"expected points with at least 3 rows, got 2"):
        cloud.fit_plane(pts[:2])
    bad = pts.copy()
    bad[2, 0] = np.inf
    with pytest.raises(ValueError, match=r"points must be finite, but entry 6 is inf"):
        cloud.fit_plane(bad)
    with pytest.raises(ValueError, match=r"distance_threshold must be finite and > 0 \[m\], got -0.001"):
        cloud.fit_plane(pts, distance_threshold=-0.001)
    with pytest.raises(ValueError, match=r"max_iterations must be >= 1, got 0"):
        cloud.fit_plane(pts, max_iterations=0)
    with pytest.raises(ValueError, match=r"expected axis of shape \(3,\), got \(2,\)"):
        cloud.fit_plane(pts, axis=[0, 1])
    with pytest.raises(ValueError, match=r"axis must be finite, but entry 2 is nan"):
        cloud.fit_plane(pts, axis=[0, 0, np.nan])
    with pytest.raises(ValueError, match=r"max_angle must be > 0 \[rad\] when an axis is given, got 0"):
        cloud.fit_plane(pts, axis=[0, 0, 1], max_angle_deg=0.0)
    with pytest.raises(ValueError, match=r"max_angle must lie in \[0, pi/2\] \[rad\]"):
        cloud.fit_plane(pts, axis=[0, 0, 1], max_angle_deg=100.0)
