"""How far a planned motion keeps the robot above a plane (the table, fitted to the observation's depth):
the robot's own collision boxes and cylinders (from its URDF, cylinders as their bounding boxes), moved
by the forward kinematics of every waypoint, and the two fingers at the grasp's width. A door pulled
about its hinge takes the hand down to the table: a top-down grasp of the oven's bar meets it with the
hand's 20 cm width at about 60°, so the grasp is chosen for a motion whose robot stays clear."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

__all__ = ["RobotClearance"]

_CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=np.float64)


def _rpy(r: float, p: float, y: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _collision_boxes(urdf: Path) -> dict[str, list[np.ndarray]]:
    """Per link: the corner points (8, 3) in the link frame of each collision box, cylinder (its
    bounding box) or sphere (its cube)."""
    out: dict[str, list[np.ndarray]] = {}
    for link in ET.parse(urdf).getroot().iter("link"):
        for col in link.iter("collision"):
            o = col.find("origin")
            xyz = np.array([float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()])
            rpy = [float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
            g = col.find("geometry")
            if g is None:
                continue
            if (b := g.find("box")) is not None:
                half = 0.5 * np.array([float(v) for v in b.get("size").split()])
            elif (c := g.find("cylinder")) is not None:
                r, L = float(c.get("radius")), float(c.get("length"))
                half = np.array([r, r, 0.5 * L])
            elif (sp := g.find("sphere")) is not None:
                half = np.full(3, float(sp.get("radius")))
            else:
                continue  # a mesh: not represented
            out.setdefault(link.get("name"), []).append((_CORNERS * half) @ _rpy(*rpy).T + xyz)
    return out


class RobotClearance:
    """The least height of the robot above a plane over a plan's waypoints.

    ``robot``: the `d2f.RobotModel` whose chain is planned (its links are placed by ``fk_link``);
    ``urdf``: its URDF (the collision geometry); ``skip``: links never counted (the base and the first
    link stand on the table); ``fingers``: the finger boxes (centre, half size) in the tip frame as a
    function of the opening width (default: the Franka hand's, URDF ``panda_leftfinger``)."""

    def __init__(self, robot, urdf, *, skip=("panda_link0", "panda_link1", "panda_link2"), fingers=None):
        self.robot = robot
        boxes = _collision_boxes(Path(urdf))
        names = [n for n in robot.link_names if n in boxes and n not in skip]
        self._links = [(n, np.concatenate(boxes[n])) for n in names]
        self._fingers = fingers or _franka_fingers

    def points(self, q: np.ndarray, width: float = 0.04) -> np.ndarray:
        """(m, 3) corner points of the counted collision shapes at configuration ``q``, base frame."""
        q = np.asarray(q, dtype=np.float64)
        out = []
        for name, corners in self._links:
            T = np.asarray(self.robot.fk_link(q, name))
            out.append(corners @ T[:3, :3].T + T[:3, 3])
        T = np.asarray(self.robot.fk(q))
        for c, h in self._fingers(width):
            out.append((c + _CORNERS * h) @ T[:3, :3].T + T[:3, 3])
        return np.concatenate(out)

    def height_above(self, qs: np.ndarray, plane_normal, plane_offset: float, width: float = 0.04) -> float:
        """The least signed height [m] of the shapes above ``n·x = offset`` over the configurations
        ``qs`` (K, N); negative: the robot would pass through the plane."""
        n = np.asarray(plane_normal, dtype=np.float64)
        n = n / np.linalg.norm(n)
        qs = np.atleast_2d(np.asarray(qs, dtype=np.float64))
        return float(min((self.points(q, width) @ n).min() for q in qs) - float(plane_offset))


def _franka_fingers(width: float):
    """The Franka fingers' collision boxes (URDF: 0.02 x 0.026 x 0.054 from z 0.0584 of panda_hand, whose
    tip panda_grasptarget is 0.105 beyond) in the tip frame, opened to ``width``."""
    half = 0.5 * float(width)
    z = 0.0584 + 0.027 - 0.105
    return [(np.array([0.0, half + 0.013, z]), np.array([0.01, 0.013, 0.027])),
            (np.array([0.0, -half - 0.013, z]), np.array([0.01, 0.013, 0.027]))]
