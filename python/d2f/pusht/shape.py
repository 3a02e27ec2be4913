"""The T-block's footprint on the table, read from the scene file, and planar poses.

A planar pose is (x, y, yaw) [m, m, rad] of the block frame in the world; the block's shapes are
boxes whose x-y extents make the footprint (a union of rectangles in the block frame).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["TShape", "pose2d", "pose_from_2d", "wrap_angle"]


def wrap_angle(a):
    """Angle(s) wrapped into [-pi, pi)."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


def pose2d(T) -> np.ndarray:
    """(x, y, yaw) of a 4x4 pose (yaw about world z)."""
    T = np.asarray(T, dtype=np.float64)
    if T.shape != (4, 4):
        raise ValueError(f"expected a 4x4 pose, got shape {T.shape}")
    return np.array([T[0, 3], T[1, 3], np.arctan2(T[1, 0], T[0, 0])])


def pose_from_2d(p, z: float = 0.0) -> np.ndarray:
    """4x4 pose from (x, y, yaw) at height ``z``."""
    x, y, yaw = (float(v) for v in p)
    c, s = np.cos(yaw), np.sin(yaw)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:3, 3] = [x, y, z]
    return T


@dataclass(frozen=True)
class TShape:
    """Footprint of the T: rectangles (centre (K,2), half sizes (K,2)) [m] in the block frame, the
    block's height [m], the goal pose (x, y, yaw) from the scene's task and its tolerances (the task's
    ``position_tolerance`` [m] and ``angle_tolerance`` [rad]; paper: 2 cm and 15 deg)."""

    centres: np.ndarray
    halves: np.ndarray
    height: float
    goal: np.ndarray
    platform_lower: np.ndarray  # (3) [m] box of the wooden platform's top layer where particles live
    platform_upper: np.ndarray
    pusher_radius: float
    position_tolerance: float = 0.02
    angle_tolerance: float = float(np.radians(15.0))

    @classmethod
    def from_scene(cls, scene="push_t", body: str = "tblock") -> "TShape":
        """The T of a Push-T scene file (or shipped scene name). Raises ValueError if it has no such body."""
        import yaml  # PyYAML
        from d2f.sim import scene_path

        data = yaml.safe_load(Path(scene_path(scene)).read_text())
        bodies = {b["name"]: b for b in data.get("bodies", [])}
        if body not in bodies or "platform" not in bodies:
            raise ValueError(f"scene {scene!r} needs bodies {body!r} and 'platform', has {sorted(bodies)}")
        centres, halves, height = [], [], 0.0
        for s in bodies[body]["shapes"]:
            if s.get("type") != "box":
                raise ValueError(f"expected box shapes for {body!r}, got {s.get('type')!r}")
            xyz = s.get("pose", {}).get("xyz", [0, 0, 0])
            centres.append(xyz[:2])
            halves.append([s["size"][0] / 2, s["size"][1] / 2])
            height = max(height, xyz[2] + s["size"][2] / 2)
        plat = bodies["platform"]["shapes"][0]
        pc = np.asarray(plat.get("pose", {}).get("xyz", [0, 0, 0]), dtype=np.float64)
        ph = np.asarray(plat["size"], dtype=np.float64) / 2
        top = pc[2] + ph[2]
        goal_xyz = data["task"]["goal"]["xyz"]
        goal_yaw = data["task"]["goal"].get("rpy", [0, 0, 0])[2]
        # the scene's tolerances, else the simulator's defaults (paper, Experiments "Tasks": 2 cm, 15 deg)
        tol = (float(data["task"].get("position_tolerance", 0.02)),
               float(data["task"].get("angle_tolerance", np.radians(15.0))))
        return cls(np.asarray(centres, float), np.asarray(halves, float), float(height),
                   np.array([goal_xyz[0], goal_xyz[1], goal_yaw], float),
                   np.array([pc[0] - ph[0], pc[1] - ph[1], top - 0.005]),
                   np.array([pc[0] + ph[0], pc[1] + ph[1], top + 0.1]),
                   float(data.get("pusher", {}).get("radius", 0.012)), *tol)

    def goal_error(self, pose) -> tuple[float, float]:
        """(position [m], |yaw| [rad]) of a planar pose (x, y, yaw) from the goal."""
        p = np.asarray(pose, dtype=np.float64)
        return float(np.hypot(*(p[:2] - self.goal[:2]))), float(abs(wrap_angle(p[2] - self.goal[2])))

    def at_goal(self, pose) -> bool:
        """Whether a planar pose is within the task's tolerances of the goal."""
        d, a = self.goal_error(pose)
        return d <= self.position_tolerance and a <= self.angle_tolerance

    def distance(self, pose, q) -> np.ndarray:
        """Distance [m] from world points q (..., 2) to the footprint at ``pose`` (x, y, yaw); 0 inside."""
        q = np.asarray(q, dtype=np.float64)
        x, y, yaw = pose
        c, s = np.cos(yaw), np.sin(yaw)
        d = q - np.array([x, y])
        local = np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]], axis=-1)
        best = np.full(q.shape[:-1], np.inf)
        for centre, half in zip(self.centres, self.halves):
            e = np.maximum(np.abs(local - centre) - half, 0.0)
            best = np.minimum(best, np.linalg.norm(e, axis=-1))
        return best

    def surface_points(self, spacing: float = 0.01) -> np.ndarray:
        """Points (N,3) on the top face in the block frame, a grid of ``spacing`` [m] (test and flow helper)."""
        pts = []
        for centre, half in zip(self.centres, self.halves):
            xs = np.arange(-half[0] + spacing / 2, half[0], spacing) + centre[0]
            ys = np.arange(-half[1] + spacing / 2, half[1], spacing) + centre[1]
            X, Y = np.meshgrid(xs, ys, indexing="ij")
            pts.append(np.stack([X.ravel(), Y.ravel(), np.full(X.size, self.height)], axis=1))
        return np.concatenate(pts)
