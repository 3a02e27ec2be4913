"""The T's pose from rendered RGB-D (the ``rendered`` observation mode).

The four cameras' fused points that perception finds on the T (`d2f.pusht.segment`: above the board's
RANSAC plane within the T's height, no simulator segmentation; the renderer's under ``--oracle``) are
thinned to 3 mm voxels; the top face's points give a first pose by their
moments (centroid, principal axis, the sign from the third moment: the bar's side is heavier), and
a few iterations of planar ICP, matching both ways between the points and a dense grid of the T's
top face, refine it.
"""

from __future__ import annotations

import numpy as np

from d2f import cloud
from d2f.pusht.dynamics import fit_pose2d
from d2f.pusht.shape import TShape

__all__ = ["estimate_pose", "t_points"]


def t_points(world, shape: TShape, *, stride: int = 2, perception=None) -> np.ndarray:
    """(N,3) the fused camera points of the T, on the platform, thinned to 3 mm voxels; ``perception``
    (`d2f.pusht.perception.Perception`, default: the T segmented from RGB-D) says which are the T's."""
    from d2f.pusht.perception import Perception

    return (perception or Perception(shape)).t_points(world, stride=stride)


def _knn2(ref, q):
    a = np.c_[ref, np.zeros(len(ref))]
    b = np.c_[q, np.zeros(len(q))]
    idx, _ = cloud.knn(np.ascontiguousarray(a), np.ascontiguousarray(b), 1)
    return np.asarray(idx)[:, 0]


def estimate_pose(points, shape: TShape, *, iterations: int = 10) -> np.ndarray:
    """(x, y, yaw) of the T from its observed points (N,3) [m] (see the module doc)."""
    pts = np.asarray(points, dtype=np.float64)
    top = pts[pts[:, 2] > shape.platform_lower[2] + 0.005 + shape.height - 0.006][:, :2]
    if len(top) < 20:
        raise ValueError(f"too few points ({len(top)}) on the T's top face to find its pose")
    grid = shape.surface_points(0.003)[:, :2]
    area = 4 * shape.halves.prod(axis=1)
    centre = (shape.centres * area[:, None]).sum(0) / area.sum()  # the footprint's centroid, block frame
    m = top.mean(0)
    w, v = np.linalg.eigh(np.cov((top - m).T))
    axis = v[:, np.argmax(w)]  # the long axis: the stem's direction (block x)
    if np.mean(((top - m) @ axis) ** 3) < 0:  # bar side (+x in the block frame) holds the heavier tail
        axis = -axis
    yaw = np.arctan2(axis[1], axis[0])
    best = None
    for cand in (yaw, yaw + np.pi):
        c, s = np.cos(cand), np.sin(cand)
        R = np.array([[c, -s], [s, c]])
        pose = np.r_[m - R @ centre, cand]
        for _ in range(iterations):
            c, s = np.cos(pose[2]), np.sin(pose[2])
            R = np.array([[c, -s], [s, c]])
            g = grid @ R.T + pose[:2]
            i_d = _knn2(g, top)   # data -> model
            i_m = _knn2(top, g)   # model -> data
            body = np.r_[grid[i_d], grid]
            world = np.r_[top, top[i_m]]
            pose = fit_pose2d(body, world)
        c, s = np.cos(pose[2]), np.sin(pose[2])
        g = grid @ np.array([[c, -s], [s, c]]).T + pose[:2]
        err = np.linalg.norm(g[_knn2(g, top)] - top, axis=1).mean() + np.linalg.norm(top[_knn2(top, g)] - g, axis=1).mean()
        if best is None or err < best[0]:
            best = (err, pose)
    return best[1]
