"""d2f.cloud against SciPy on the same inputs, and the grasp candidates' Python surface."""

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
