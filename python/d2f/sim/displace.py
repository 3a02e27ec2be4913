"""A scene with the robot's base displaced and rotated in the world (issue 12, "frames").

`displaced_scene` moves *everything* of a scene — the robot's base, every body, articulation and arc
of random placement; the cameras are mounted relative to the base already — by one rigid transform (a translation and a yaw about the vertical),
so the task is the same relative to the robot while the world frame and the robot's base frame
differ. A pipeline that mixes the two frames fails on it; one that works in the base frame does not.
The shipped ``scenes/frames/*_displaced.yaml`` are made by ``d2f scene displace`` (a test checks that
they still are).
"""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np

__all__ = ["DISPLACEMENT", "displaced_scene", "dump"]

# the shipped displaced scenes: 0.3 m forward... of the world, 0.2 m to the right, 0.1 m up, turned 30°
DISPLACEMENT = {"xyz": (0.3, -0.2, 0.1), "yaw": float(np.radians(30.0))}


def _T(xyz, yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    T = np.eye(4)
    T[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    T[:3, 3] = xyz
    return T


def _rpy_matrix(rpy) -> np.ndarray:
    r, p, y = rpy
    Rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    Ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    Rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _rpy(R: np.ndarray) -> list[float]:
    pitch = float(np.arcsin(np.clip(-R[2, 0], -1.0, 1.0)))
    return [float(np.arctan2(R[2, 1], R[2, 2])), pitch, float(np.arctan2(R[1, 0], R[0, 0]))]


def _pose(T: np.ndarray, pose: dict | None) -> dict:
    pose = pose or {}
    P = np.eye(4)
    P[:3, :3] = _rpy_matrix(pose.get("rpy", [0.0, 0.0, 0.0]))
    P[:3, 3] = pose.get("xyz", [0.0, 0.0, 0.0])
    Q = T @ P
    return {"xyz": [round(float(v), 9) for v in Q[:3, 3]], "rpy": [round(v, 9) for v in _rpy(Q[:3, :3])]}


def displaced_scene(source: str | Path, xyz=DISPLACEMENT["xyz"], yaw: float = DISPLACEMENT["yaw"]) -> dict:
    """The scene file ``source`` (a path or a shipped scene's name) with everything moved by the
    translation ``xyz`` [m] and the rotation ``yaw`` [rad] about the world's z (the robot included).
    Random placements keep their ranges (box offsets stay along the world's axes; arcs move with the
    scene). ValueError for a Push-T scene (its goal and board are in world coordinates)."""
    import yaml

    from d2f.sim import scene_path

    path = scene_path(source)
    scene = yaml.safe_load(Path(path).read_text())
    if scene.get("task", {}).get("type") == "push_t":
        raise ValueError("displaced_scene does not move a Push-T scene (its goal is given in world coordinates)")
    T = _T(np.asarray(xyz, dtype=float), float(yaw))
    out = copy.deepcopy(scene)
    out["name"] = f"{scene.get('name', 'scene')}_displaced"
    robot = out.setdefault("robot", {})
    robot["base_pose"] = _pose(T, robot.get("base_pose"))
    for body in out.get("bodies", []):
        body["pose"] = _pose(T, body.get("pose"))
    for art in out.get("articulations", []):
        art["pose"] = _pose(T, art.get("pose"))
        arc = (art.get("random") or {}).get("arc")
        if arc is not None:
            c = T @ np.r_[arc["center"][0], arc["center"][1], 0.0, 1.0]
            arc["center"] = [round(float(c[0]), 9), round(float(c[1]), 9)]
            arc["angle"] = [round(float(a) + float(yaw), 9) for a in arc["angle"]]
    for s in [sh for b in out.get("bodies", []) for sh in b.get("shapes", [])] + \
             [sh for a in out.get("articulations", []) for sh in (a.get("base", {}).get("shapes", []) +
                                                                 [x for lk in a.get("links", []) for x in lk.get("shapes", [])])]:
        if s.get("type") == "mesh" and not Path(s["file"]).is_absolute():
            s["file"] = str((Path(path).parent / s["file"]).resolve())
    return out


def dump(scene: dict, source) -> str:
    """The scene as YAML text, with a header saying how it was made."""
    import yaml

    head = (f"# Made by `d2f scene displace {Path(str(source)).stem}` (d2f.sim.displace): the scene with the robot's base and\n"
            "# everything else moved by one rigid transform, so the world frame and the robot's base frame differ.\n")
    return head + yaml.safe_dump(scene, sort_keys=False, default_flow_style=None, width=120)
