"""Particles of the Push-T scene (paper appendix "Particle Dynamics Model").

Four virtual cameras' RGB-D images are fused into one cloud in the robot frame, points outside the
wooden platform are dropped, and the cloud is voxel-downsampled keeping one random point per 1.5 cm
cube. Each particle carries 14 features: position (3) [m], RGB (3) in [0, 1], unit normal (3) and the
push parameters (5: c_x, c_y, dir_x, dir_y, distance) — the same push appended to every particle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from d2f import cloud
from d2f.pusht.shape import TShape

__all__ = ["FEATURES", "Particles", "observe_particles", "push_features"]

#: Names of the 14 feature columns, in order (paper: "position, RGB value, normal vector, and push parameters").
FEATURES = ("x", "y", "z", "r", "g", "b", "nx", "ny", "nz", "c_x", "c_y", "dir_x", "dir_y", "distance")

VOXEL = 0.015  # paper appendix: one particle per 1.5 cm cube


@dataclass
class Particles:
    """Scene particles: xyz (N,3) [m], rgb (N,3) float in [0,1], normals (N,3) unit, seg (N,) a label
    of each particle's source point (1 on the T, 0 elsewhere: the T as perception segments it, or as
    the renderer's segmentation has it under an oracle), object (N,) bool: on the T-block."""

    xyz: np.ndarray
    rgb: np.ndarray
    normals: np.ndarray
    seg: np.ndarray
    object: np.ndarray

    def __len__(self) -> int:
        return len(self.xyz)

    def features(self, push) -> np.ndarray:
        """(N, 14) float32 features with ``push`` (a `Push` or 5 values) appended to every particle."""
        return push_features(self.xyz, self.rgb, self.normals, push)


def push_features(xyz, rgb, normals, push) -> np.ndarray:
    """(N, 14) float32: [xyz, rgb, normal, c_x, c_y, dir_x, dir_y, distance] (see `FEATURES`)."""
    xyz = np.asarray(xyz, dtype=np.float64)
    n = len(xyz)
    p = np.asarray(push.as_array() if hasattr(push, "as_array") else push, dtype=np.float64).reshape(-1)
    if p.shape != (5,):
        raise ValueError(f"expected a push of 5 values (c_x, c_y, dir_x, dir_y, distance), got {p.shape}")
    for name, a in (("rgb", rgb), ("normals", normals)):
        if np.shape(a) != (n, 3):
            raise ValueError(f"expected {name} of shape ({n}, 3), got {np.shape(a)}")
    return np.concatenate([xyz, np.asarray(rgb, np.float64), np.asarray(normals, np.float64),
                           np.broadcast_to(p, (n, 5))], axis=1).astype(np.float32)


def observe_particles(world, shape: TShape | None = None, *, cameras=None, voxel: float = VOXEL,
                      seed: int = 0, stride: int = 2, k_normals: int = 12, perception=None) -> Particles:
    """Particles of the scene now: fused cameras (all of the scene's, four for Push-T), cropped to the
    platform box, one random point per occupied ``voxel`` cube (seeded), PCA normals facing up. Which
    are on the T comes from ``perception`` (a `d2f.pusht.perception.Perception`; default: the T
    segmented from the cameras' RGB-D, no simulator truth).

    Raises ValueError when no point falls on the platform.
    """
    from d2f.pusht.perception import Perception

    if not voxel > 0:
        raise ValueError(f"expected voxel > 0, got {voxel}")
    shape = TShape.from_scene(world.scene_name) if shape is None and hasattr(world, "scene_name") and world.scene_name.endswith(".yaml") else shape
    shape = TShape.from_scene("push_t") if shape is None else shape
    perception = Perception(shape) if perception is None else perception
    fused = perception.fused(world, stride, cameras)
    pts = fused["points"]
    keep = np.asarray(cloud.crop_box(pts, shape.platform_lower, shape.platform_upper), dtype=np.int64)
    if len(keep) == 0:
        raise ValueError("no point of the fused cloud lies on the platform")
    pts, cols, on_t = pts[keep], fused["colors"][keep], fused["t"][keep]
    idx = cloud.voxel_downsample(pts, voxel, seed)
    pts, cols, on_t = np.ascontiguousarray(pts[idx]), cols[idx], on_t[idx]
    viewpoint = np.array([(shape.platform_lower[0] + shape.platform_upper[0]) / 2,
                          (shape.platform_lower[1] + shape.platform_upper[1]) / 2, 1.0])
    normals = cloud.estimate_normals(pts, min(k_normals, len(pts)), viewpoint)
    return Particles(pts, cols.astype(np.float64) / 255.0, np.asarray(normals), on_t.astype(np.int32), on_t)

