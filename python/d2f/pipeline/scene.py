"""Stage "scene" of the pipeline: the geometry a grasp planner needs, from the observation alone
(issue 12): the supporting plane (RANSAC, PCL), the object's points (D0 inside its mask) and the
obstacles (D0 minus the object minus the plane). Robot base frame throughout.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

__all__ = ["SceneGeometry", "perceive_scene"]


@dataclass
class SceneGeometry:
    """``plane``: the supporting surface (n·p + d = 0, n up) or None; ``table_height``: its height [m]
    under the object; ``object_points`` (N, 3) and ``obstacles`` (M, 3) [m], voxel-thinned."""

    plane_normal: np.ndarray | None
    plane_offset: float | None
    table_height: float
    object_points: np.ndarray
    obstacles: np.ndarray

    def to_dict(self) -> dict:
        return {"plane_normal": None if self.plane_normal is None else np.round(self.plane_normal, 5).tolist(),
                "plane_offset": None if self.plane_offset is None else round(float(self.plane_offset), 5),
                "table_height_m": round(float(self.table_height), 4), "object_points": int(len(self.object_points)),
                "obstacle_points": int(len(self.obstacles))}


def perceive_scene(obs, object_mask: np.ndarray, *, grasp_mask: np.ndarray | None = None, seed: int = 0,
                   object_voxel: float = 0.004, obstacle_voxel: float = 0.01, above_m: float = 0.01) -> SceneGeometry:
    """The scene around the object from ``obs`` (`d2f.observation.Observation`).

    ``object_mask``: the localised object on I0; ``grasp_mask``: the part to grasp (default: the
    object) — the object's other pixels are obstacles then (an oven's body around its door). Obstacles
    are D0's points more than ``above_m`` above the supporting plane outside the grasp mask (dilated
    by 2 px, so its own border is not an obstacle). ValueError when the grasp mask holds < 20 points.
    """
    from d2f import cloud
    from d2f.flow.localize import support_plane

    gmask = np.asarray(object_mask if grasp_mask is None else grasp_mask, bool)
    pts, uv = obs.points()
    on = gmask[uv[:, 1], uv[:, 0]]
    obj = pts[on]
    if len(obj) < 20:
        raise ValueError(f"only {len(obj)} points of the object in D0 (need ≥ 20 to propose grasps)")
    obj = obj[cloud.voxel_downsample(np.ascontiguousarray(obj), object_voxel, seed=seed)]
    plane = support_plane(pts[:: max(1, len(pts) // 60000)], seed=seed)
    centre = obj.mean(axis=0)
    if plane is None:
        n, d = None, None
        height = pts[:, 2] - pts[:, 2].min()
        table = float(pts[:, 2].min())
    else:
        n, d = np.asarray(plane.normal, dtype=np.float64), float(plane.offset)
        height = pts @ n + d
        table = float(-(n[0] * centre[0] + n[1] * centre[1] + d) / n[2])  # the plane under the object
    near = cv2.dilate(gmask.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)[uv[:, 1], uv[:, 0]]
    other = pts[(~near) & (height > above_m)]
    if len(other):
        other = other[cloud.voxel_downsample(np.ascontiguousarray(other), obstacle_voxel, seed=seed)]
    return SceneGeometry(n, d, table, np.ascontiguousarray(obj), np.ascontiguousarray(other.reshape(-1, 3)))
