"""The offline "dreamer": the ``sim`` video generator (docs/design.rst, "Offline defaults").

It performs the instructed task in a *copy* of the scene — a separate Bullet world built from the same
scene file with the same sampled initial state — with a scripted, visible hand and the robot hidden
(paper Sec. III-B: no robot in the frame), and renders RGB frames from the task camera. The hand is a
skin-coloured compound body (palm, four fingers, thumb, wrist) moved kinematically, frame by frame;
the grasped object moves with it (bread) or its part moves about its joint (oven door, drawer).

``d2f.sim.World`` cannot add a body to a built world, so the copy is a composed scene: the task's
YAML with its random draws replaced by the original world's sampled poses and joint positions, plus
the hand body. It also reports the hand's pinch point per frame as ``Video.thumb`` (robot frame),
standing in for the hand detector on these rendered hands (paper appendix "Grasp Selection").
"""

from __future__ import annotations

import copy
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from d2f.tasks.specs import TaskSpec, handle_position, part_link, task_spec
from d2f.video import Video, prompt_for

__all__ = ["DreamVideo", "SimDreamer", "dream_world", "hand_body", "hide", "part_target"]

_SKIN = [0.86, 0.64, 0.52]
_SKIN2 = [0.74, 0.52, 0.42]
_AWAY = np.array([0.0, 0.0, 5.0])  # where the hand waits before it enters (far above the scene)


@dataclass
class DreamVideo(Video):
    """A dreamed `Video` with the simulator's depth of each frame, (T, H, W) float32 [m] (0 = nothing),
    standing in for the video-depth estimator of paper Sec. III-B (SpatialTrackerV2) offline."""

    depth: np.ndarray | None = None
    masks: np.ndarray | None = None  # (T, H, W) bool: the task object in each frame, where the dreamer reports it


def hand_body(gap: float, name: str = "hand") -> dict:
    """A right hand as a scene body, in the pinch frame: origin at the pinch point between the thumb
    and the fingers, x the closing axis (thumb on +x), z from the pinch towards the palm."""
    g = gap / 2.0
    fingers = [{"type": "capsule", "radius": 0.0085, "length": 0.05,
                "pose": {"xyz": [-(g + 0.009), y, 0.035]}} for y in (0.027, 0.009, -0.009, -0.027)]
    return {
        "name": name,
        "mass": 0.4,
        "shapes": [
            {"type": "box", "size": [0.03 + gap, 0.085, 0.028], "pose": {"xyz": [0.0, 0.0, 0.082]}},        # palm
            *fingers,
            {"type": "capsule", "radius": 0.0105, "length": 0.045, "pose": {"xyz": [g + 0.011, 0.0, 0.042]}},  # thumb
            {"type": "cylinder", "radius": 0.03, "length": 0.12, "pose": {"xyz": [0.0, 0.0, 0.155]}},         # wrist
        ],
        "material": {"friction": 0.8, "pattern": "noise", "color": _SKIN, "color2": _SKIN2, "texture_scale": 0.01,
                     "texture_seed": 11},
        "pose": {"xyz": _AWAY.tolist()},
    }


def _rpy(R: np.ndarray) -> list[float]:
    """roll, pitch, yaw with R = Rz(yaw) Ry(pitch) Rx(roll) (the scene schema's order)."""
    pitch = float(np.arcsin(np.clip(-R[2, 0], -1.0, 1.0)))
    return [float(np.arctan2(R[2, 1], R[2, 2])), pitch, float(np.arctan2(R[1, 0], R[0, 0]))]


def _pose_yaml(T: np.ndarray) -> dict:
    return {"xyz": [float(v) for v in T[:3, 3]], "rpy": _rpy(np.asarray(T)[:3, :3])}


def compose_scene(source_yaml: Path, world, hand: dict | list) -> dict:
    """The scene of ``world`` with its sampled state written in (no random draws left) and ``hand``
    (one body, or a list of bodies to add)."""
    import yaml  # PyYAML (a dependency of transformers)

    scene = yaml.safe_load(Path(source_yaml).read_text())
    scene = copy.deepcopy(scene)
    for body in scene.get("bodies", []):
        body.pop("random", None)
        if not body.get("static", False):
            body["pose"] = _pose_yaml(np.asarray(world.body_pose(body["name"])))
    for art in scene.get("articulations", []):
        art.pop("random", None)
        art["pose"] = _pose_yaml(np.asarray(world.link_pose(art["name"], "base")))
        q = np.asarray(world.joint_positions(art["name"]))
        for link, qi in zip(art.get("links", []), q):
            link["joint"]["initial"] = float(qi)
    for shape_owner in scene.get("bodies", []) + [a.get("base", {}) for a in scene.get("articulations", [])]:
        for s in shape_owner.get("shapes", []):  # mesh files relative to the source scene
            if s.get("type") == "mesh" and not Path(s["file"]).is_absolute():
                s["file"] = str((Path(source_yaml).parent / s["file"]).resolve())
    added = hand if isinstance(hand, list) else [hand]
    for cloth in scene.get("cloths", []):  # the sampled placement; the hand passes through the cloth
        cloth.pop("random", None)
        cloth["pose"] = _pose_yaml(np.asarray(world.cloth_pose(cloth["name"])))
        cloth["ignore"] = list(cloth.get("ignore", [])) + [b["name"] for b in added]
    scene["name"] = f"{scene.get('name', 'scene')}_dream"
    scene.setdefault("bodies", []).extend(added)
    return scene


def dream_world(scene, seed: int, body: dict | list, original=None):
    """(the scene's world at ``seed``, its copy for the dream): the copy is `compose_scene` of it with
    ``body`` added, built from a temporary file, the robot hidden when the scene has one. ``original``:
    the world to copy (the oracle's), else the scene is built anew at ``seed``. Dreamer-side: reads
    the world's truth (its sampled poses), so call it inside an oracle role."""
    import json

    import d2f.sim

    if original is None:
        original = d2f.sim.World.from_scene(scene, seed)
    composed = compose_scene(d2f.sim.scene_path(scene), original, body)
    with tempfile.TemporaryDirectory(prefix="d2f-dream-") as tmp:
        path = Path(tmp) / "dream.yaml"
        path.write_text(json.dumps(composed))  # JSON is YAML
        world = d2f.sim.World.from_scene(path, seed)
    for name in original.cloth_names:  # the cloth's nodes as they are now (not only its placement)
        world.set_cloth_nodes(name, np.asarray(original.cloth_nodes(name)))
    hide(world, "robot")
    return original, world


def hide(world, *names: str) -> None:
    """Hides the named objects the world has (a body, or a group such as "robot" of "robot/<link>")."""
    labels = list(world.segmentation_labels)
    for name in names:
        if any(label == name or label.startswith(name + "/") for label in labels):
            world.set_visible(name, False)


# --- the part's target from the scene (issue 28) -------------------------------------------------------
def _yaml_pose(p: dict | None) -> np.ndarray:
    """A scene schema pose {xyz, rpy} (R = Rz(yaw) Ry(pitch) Rx(roll)) as a 4x4 matrix."""
    p = p or {}
    r, pi, y = (float(v) for v in p.get("rpy", [0.0, 0.0, 0.0]))
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(pi), np.sin(pi), np.cos(y), np.sin(y)
    T = np.eye(4)
    T[:3, :3] = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]]) @ np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]]) \
        @ np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    T[:3, 3] = p.get("xyz", [0.0, 0.0, 0.0])
    return T


def _shape_points(shape: dict) -> np.ndarray | None:
    """Points on a shape's surface in its own frame (box: corners, edge midpoints, face centres;
    cylinder and capsule along local z: rims and caps; sphere: 14 points); None for a mesh or bowl."""
    kind = shape.get("type")
    if kind == "box":
        g = np.array(np.meshgrid([-1, 0, 1], [-1, 0, 1], [-1, 0, 1], indexing="ij")).reshape(3, -1).T
        g = g[np.abs(g).sum(1) > 0]
        return 0.5 * g * np.asarray(shape["size"], dtype=float)
    a = np.linspace(0.0, 2 * np.pi, 8, endpoint=False)
    ring = np.column_stack([np.cos(a), np.sin(a), np.zeros(8)])
    if kind == "sphere":
        r = float(shape["radius"])
        diagonals = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T / np.sqrt(3)
        return r * np.vstack([np.eye(3), -np.eye(3), diagonals])
    if kind in ("cylinder", "capsule"):
        r, h = float(shape["radius"]), 0.5 * float(shape["length"])
        pts = [r * ring + [0, 0, z] for z in (-h, h)] + [np.array([[0, 0, -h], [0, 0, h]])]
        if kind == "capsule":
            pts.append(np.array([[0, 0, -h - r], [0, 0, h + r]]))
        return np.vstack(pts)
    return None


def _inside(shape: dict, pts: np.ndarray, depth: float = 1e-3) -> bool:
    """Whether any of ``pts`` (the shape's frame) lies more than ``depth`` inside the shape."""
    kind = shape.get("type")
    if kind == "box":
        return bool((np.abs(pts) < 0.5 * np.asarray(shape["size"], dtype=float) - depth).all(axis=1).any())
    if kind == "sphere":
        return bool((np.linalg.norm(pts, axis=1) < float(shape["radius"]) - depth).any())
    if kind in ("cylinder", "capsule"):
        r, h = float(shape["radius"]), 0.5 * float(shape["length"])
        if kind == "capsule":
            z = np.clip(pts[:, 2], -h, h)
            return bool((np.linalg.norm(pts - np.column_stack([0 * z, 0 * z, z]), axis=1) < r - depth).any())
        return bool(((np.linalg.norm(pts[:, :2], axis=1) < r - depth) & (np.abs(pts[:, 2]) < h - depth)).any())
    return False


def _touching(a: dict, Ta: np.ndarray, b: dict, Tb: np.ndarray) -> bool:
    """Two posed shapes touch when a surface point of one lies inside the other (sampled: an edge
    crossing an edge between the samples goes unseen; meshes and bowls are not measured)."""
    pa, pb = _shape_points(a), _shape_points(b)
    if pa is None or pb is None:
        return False
    to_b = np.linalg.solve(Tb, Ta)
    to_a = np.linalg.solve(Ta, Tb)
    return _inside(b, pa @ to_b[:3, :3].T + to_b[:3, 3]) or _inside(a, pb @ to_a[:3, :3].T + to_a[:3, 3])


def _success_threshold(world, art: str, j: int, lower: float, upper: float, q0: np.ndarray) -> float:
    """The joint position where the scene's own success test (`World.success`: its ``task.threshold``
    or the C++ default, paper Experiments "Tasks") starts to pass, bisected over [lower, upper]."""
    def ok(q):
        qq = q0.copy()
        qq[j] = q
        world.set_joint_positions(art, qq)
        return bool(world.success().success)

    if not ok(upper):
        raise ValueError(f"the scene's success test does not pass even at the joint's upper limit {upper:g}")
    lo, hi = lower, upper
    if ok(lo):
        return lo
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi


def part_target(world, spec: TaskSpec, scene_file, *, share: float = 0.98, margin_angle: float = np.radians(5.0),
                margin_length: float = 0.01) -> dict:
    """Where the dreamed hand moves an articulated task's part, from the scene (issue 28): the joint's
    range (the scene's ``lower``/``upper``) and the task's success threshold (`World.success`), not
    fixed per task. The part goes to ``share`` (98 %) of its range, or — if its shapes (and its child
    links') would first touch another body of the world on the way (`_touching`: the table, other
    bodies and articulations; its own articulation's other links are not counted) — ``margin_angle``
    (revolute, 5°) or ``margin_length`` (prismatic, 1 cm) before that, whichever is less; a pair
    already touching at the start is not counted. ValueError when that is not past the threshold.

    Returns {"target", "type", "lower", "upper", "threshold" (joint position where success starts),
    "contact" (joint position of the first contact, or None), "rule"}. ``spec.target`` overrides the
    target (checked against the range). Reads the world's truth (dreamer side); leaves its joints as
    they were."""
    art, link = part_link(spec, scene_file)
    joint = link.get("joint", {})
    kind = joint.get("type")
    if kind not in ("revolute", "prismatic"):
        raise ValueError(f"the part {spec.object}/{spec.joint} has a {kind!r} joint; expected revolute or prismatic")
    lower, upper = float(joint.get("lower", 0.0)), float(joint.get("upper", 0.0))
    import yaml

    scene = yaml.safe_load(Path(scene_file).read_text())
    task = scene.get("task") or {}
    if (task.get("object"), task.get("joint")) != (spec.object, spec.joint):
        raise ValueError(f"the scene's task is about {task.get('object')}/{task.get('joint')}, not the part "
                         f"{spec.object}/{spec.joint} of the task {spec.name}")
    j = list(world.joint_names(spec.object)).index(spec.joint)
    q0 = np.asarray(world.joint_positions(spec.object)).copy()
    try:
        threshold = _success_threshold(world, spec.object, j, lower, upper, q0)
        # the moving shapes: the link's and its descendants' (their world poses from the world)
        links = {ln["name"]: ln for ln in art.get("links", [])}
        moving = {spec.joint}
        for _ in links:
            moving |= {n for n, ln in links.items() if ln.get("parent") in moving}
        fixed = []  # (shape, the pose of its owner in the world) for everything else, constant over the scan
        for body in scene.get("bodies", []):
            P = np.asarray(world.body_pose(body["name"]))
            fixed += [(sh, P @ _yaml_pose(sh.get("pose"))) for sh in body.get("shapes", [])]
        for other in scene.get("articulations", []):
            if other.get("name") == spec.object:
                continue
            owners = [("base", other.get("base", {}))] + [(ln["name"], ln) for ln in other.get("links", [])]
            for name, owner in owners:
                P = np.asarray(world.link_pose(other["name"], name))
                fixed += [(sh, P @ _yaml_pose(sh.get("pose"))) for sh in owner.get("shapes", [])]

        def contacts(q):
            qq = q0.copy()
            qq[j] = q
            world.set_joint_positions(spec.object, qq)
            out = set()
            for name in moving:
                P = np.asarray(world.link_pose(spec.object, name))
                for k, sh in enumerate(links[name].get("shapes", [])):
                    T = P @ _yaml_pose(sh.get("pose"))
                    out |= {(name, k, i) for i, (f, Tf) in enumerate(fixed) if _touching(sh, T, f, Tf)}
            return out

        start = contacts(float(q0[j]))
        step = np.radians(1.0) if kind == "revolute" else 0.005  # scanned, then the first contact bisected
        contact, free = None, float(q0[j])
        for q in np.r_[np.arange(float(q0[j]) + step, upper, step), upper]:
            if contacts(float(q)) - start:
                contact = float(q)
                for _ in range(6):  # to step / 64
                    mid = 0.5 * (free + contact)
                    free, contact = (free, mid) if contacts(mid) - start else (mid, contact)
                break
            free = float(q)
    finally:
        world.set_joint_positions(spec.object, q0)
    margin = margin_angle if kind == "revolute" else margin_length
    target = lower + share * (upper - lower)
    rule = f"{share:.0%} of the joint's range"
    if contact is not None and contact - margin < target:
        target = contact - margin
        rule = (f"{np.degrees(margin):g} deg" if kind == "revolute" else f"{margin * 100:g} cm") + \
            " before the part first touches another body"
    if spec.target is not None:
        target, rule = float(spec.target), "the task's override"
        if not lower <= target <= upper:
            raise ValueError(f"the task's target {target:g} is outside the joint's range [{lower:g}, {upper:g}]")
    if target < threshold:
        raise ValueError(f"the part {spec.object}/{spec.joint} cannot be dreamed past its success threshold: "
                         f"target {target:.4g} ({rule}) < {threshold:.4g}")
    return {"target": float(target), "type": kind, "lower": lower, "upper": upper, "threshold": float(threshold),
            "contact": contact, "rule": rule}


def _rotation(axis, angle: float) -> np.ndarray:
    """Rodrigues: the rotation by ``angle`` about the unit ``axis``."""
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def _about(direction, point, angle: float) -> np.ndarray:
    """The rigid motion rotating by ``angle`` about the line through ``point`` along ``direction``."""
    M = np.eye(4)
    M[:3, :3] = _rotation(direction, angle)
    M[:3, 3] = np.asarray(point, dtype=float) - M[:3, :3] @ np.asarray(point, dtype=float)
    return M


def _smooth(u):
    """Minimum-jerk time scaling on [0, 1]."""
    u = np.clip(u, 0.0, 1.0)
    return u ** 3 * (10 - 15 * u + 6 * u ** 2)


def _frame(x_axis, approach) -> np.ndarray:
    """Rotation of the pinch frame: x the closing axis, z = -approach (towards the palm)."""
    z = -np.asarray(approach, dtype=float)
    z /= np.linalg.norm(z)
    x = np.asarray(x_axis, dtype=float)
    x = x - (x @ z) * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _pose(R, p) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


class SimDreamer:
    """``VideoGenerator`` "sim": the task performed by a scripted hand in a copy of the scene.

    ``frames``: video length; ``fps``: its rate; ``camera``: the task camera's name. ``generate``
    checks that ``rgb0`` is the copy's robot-free first frame (the dream starts from I0) and records
    the largest pixel difference in provenance. ``oracle``: the `d2f.sim.oracle.SimOracle` of the
    world to dream in (else the scene is built anew at ``seed``); the dreamer reads it in its role.

    ``depth``: what the video carries besides its frames — ``"relative"`` (default: the simulator's
    depth through an unknown affine map z̃ = s·z + b with s in [0.5, 2], b in [−0.3, 0.3] m and 0.5 %
    multiplicative noise, all drawn from the seed: what a video-depth model gives, to be aligned to D0),
    ``"metric"`` (the simulator's exact depth: ``--oracle`` only) or ``"none"``. The hand's pinch point
    (``Video.thumb``) is reported only with ``report_thumb`` (``--oracle``): a video model has none.

    ``failure`` makes the video go wrong on purpose from its middle on, as real video models do (issue
    13; for testing the flow's health): ``"morph"`` — the object's texture swaps (a blue checker copy
    takes its place); ``"hallucinate"`` — a second copy of the object appears elsewhere on the table
    and stays; ``"camera"`` — the camera pans and slides (6°, 5 cm by the end). ``morph`` and
    ``hallucinate`` need a rigid task (a free body to copy); ``"wrong_axis"`` (articulated tasks) —
    the part turns about a wrong axis from the middle on, continuing from its pose there (paper,
    Experiments: video models "revolving around the wrong axis"): a hinge tilted by ``wrong_tilt``
    (30°) about the hinge-to-handle line and shifted by ``wrong_shift`` (5 cm) across both, the
    signs drawn from ``dream_seed``; a prismatic part swings about an axis at its side edge instead
    of sliding, its handle covering the same arc length. The real part is hidden and a static copy
    of its shapes moves instead (frames and depth from one world); provenance ``"wrong_axis"``
    records the true and the wrong axis (world and robot frames).

    The articulated part is moved to `part_target` of the scene (its joint range, its success
    threshold and what is in its way), recorded in provenance as ``"target"``.

    ``dream_seed``: the seed of the dream's own random draws (the relative depth's affine map and noise;
    None: ``seed``), so that ``d2f run --candidates K`` dreams K seeded variations of one scene.
    """

    FAILURES = ("morph", "hallucinate", "camera", "wrong_axis")

    name = "sim"

    def __init__(self, task: str | TaskSpec, seed: int = 0, *, frames: int = 40, fps: float = 10.0,
                 camera: str = "front", scene: str | Path | None = None, oracle=None, depth: str = "relative",
                 report_thumb: bool = False, failure: str | None = None, dream_seed: int | None = None,
                 wrong_tilt: float = np.radians(30.0), wrong_shift: float = 0.05):
        self.spec = task if isinstance(task, TaskSpec) else task_spec(task)
        if int(frames) < 8:
            raise ValueError(f"the dreamer needs at least 8 frames, got {frames}")
        if depth not in ("relative", "metric", "none"):
            raise ValueError(f"expected depth 'relative', 'metric' or 'none', got {depth!r}")
        self.seed, self.frames, self.fps, self.camera = int(seed), int(frames), float(fps), camera
        self.scene = scene if scene is not None else self.spec.scene
        self.oracle, self.depth_kind, self.report_thumb = oracle, depth, bool(report_thumb)
        if failure is not None and failure not in self.FAILURES:
            raise ValueError(f"unknown dream failure {failure!r}; expected one of {', '.join(self.FAILURES)}")
        if failure in ("morph", "hallucinate") and self.spec.kind != "rigid":
            raise ValueError(f"the dream failure {failure!r} copies the task's object: it needs a rigid task, not {self.spec.name}")
        if failure == "wrong_axis" and self.spec.kind != "articulated":
            raise ValueError("the dream failure 'wrong_axis' moves a jointed part: it needs an articulated task, "
                             f"not {self.spec.name}")
        if not (np.isfinite(wrong_tilt) and np.isfinite(wrong_shift) and 0 <= wrong_tilt <= np.pi / 2
                and wrong_shift >= 0):
            raise ValueError(f"expected wrong_tilt in [0, pi/2] rad and wrong_shift >= 0 m, got {wrong_tilt}, "
                             f"{wrong_shift}")
        self.wrong_tilt, self.wrong_shift = float(wrong_tilt), float(wrong_shift)
        self.failure = failure
        self.dream_seed = self.seed if dream_seed is None else int(dream_seed)

    # --- the copy of the scene ------------------------------------------------------------------
    def _world(self):
        gap = self.spec.hand_width if self.spec.kind in ("rigid", "cloth") else self.spec.handle_width
        original = None if self.oracle is None else self.oracle.world
        bodies = [hand_body(gap)]
        if self.spec.kind == "cloth":  # posed, never falling between frames while the cloth is simulated
            bodies[0]["static"] = True
            bodies[0].pop("mass")
        if self.failure in ("morph", "hallucinate"):
            bodies.append(self._copy_body())
        if self.failure == "wrong_axis":
            bodies.append(self._part_body())
        return dream_world(self.scene, self.seed, bodies, original=original)

    def _part_body(self) -> dict:
        """A static copy of the articulated part's link (its shapes in the link frame, its material),
        waiting far above: posed in the link's place, it is the part the wrong-axis dream moves."""
        import d2f.sim

        art, link = part_link(self.spec, d2f.sim.scene_path(self.scene))
        if any(ln.get("parent") == self.spec.joint for ln in art.get("links", [])):
            raise ValueError(f"the dream failure 'wrong_axis' moves one link; {self.spec.object}/{self.spec.joint} "
                             "has child links")
        return {"name": "dream_part", "static": True, "shapes": copy.deepcopy(link["shapes"]),
                "material": copy.deepcopy(link.get("material", art.get("base", {}).get("material", {}))),
                "pose": {"xyz": (_AWAY + [0.5, 0.0, 0.0]).tolist()}}

    def _copy_body(self) -> dict:
        """A copy of the task's object (its shapes), static, blue-checkered, waiting far above."""
        import yaml

        import d2f.sim

        scene = yaml.safe_load(Path(d2f.sim.scene_path(self.scene)).read_text())
        src = next(b for b in scene.get("bodies", []) if b.get("name") == self.spec.object)
        return {"name": "dream_copy", "static": True, "shapes": copy.deepcopy(src["shapes"]),
                "material": {"pattern": "checker", "color": [0.15, 0.3, 0.85], "color2": [0.9, 0.9, 0.95],
                             "texture_scale": 0.01} if self.failure == "morph" else copy.deepcopy(src.get("material", {})),
                "pose": {"xyz": (_AWAY + [0.5, 0.0, 0.0]).tolist()}}

    # --- scripts: per frame, the hand's pinch pose and the object's state -------------------------
    def _script_rigid(self, world):
        spec, T = self.spec, self.frames
        obj0 = np.asarray(world.body_pose(spec.object))
        bowl = np.asarray(world.body_pose("bowl"))[:3, 3]
        # pinch across the bread's width (its y), from above, at mid-height (a hand grabs it there)
        R = _frame(obj0[:3, 1], [0.0, 0.0, -1.0])
        grasp = obj0[:3, 3] + np.array([0.0, 0.0, 0.03])
        place = np.array([bowl[0], bowl[1], grasp[2] + bowl[2] - obj0[2, 3] + 0.02])  # bread 2 cm above the bowl's floor
        lift = grasp + [0.0, 0.0, 0.12]
        over = place + [0.0, 0.0, 0.10]
        keys = [(0.00, grasp + [-0.05, 0.0, 0.45]), (0.28, grasp), (0.34, grasp), (0.48, lift), (0.72, over),
                (0.86, place), (1.00, place)]
        hold = _pose(R, grasp)
        poses, objects = [], []
        for t in range(T):
            u = t / (T - 1)
            p = _interp_keys(keys, u)
            H = _pose(R, p)
            poses.append(H)
            objects.append(H @ np.linalg.solve(hold, obj0) if u > 0.34 else obj0)
        return poses, objects, 0.34

    def _script_articulated(self, world, target: float):
        """Pinch poses and joint positions, the part moved to ``target``; with ``spec.release`` the hand
        lets go there and backs off, and the part is left to physics (the spring-balanced oven door
        stays where it is left)."""
        spec, T = self.spec, self.frames
        art, link = spec.object, spec.joint
        q0 = np.asarray(world.joint_positions(art)).copy()
        j = list(world.joint_names(art)).index(link)
        import d2f.sim

        handle = np.r_[handle_position(spec, d2f.sim.scene_path(self.scene)), 1.0]

        def pinch(q):
            qq = q0.copy()
            qq[j] = q
            world.set_joint_positions(art, qq)
            L = np.asarray(world.link_pose(art, link))
            return _pose(L[:3, :3] @ _frame(spec.pinch_axis, spec.approach), (L @ handle)[:3])

        H0 = pinch(q0[j])
        world.set_joint_positions(art, q0)
        start = H0[:3, 3] + 0.30 * H0[:3, 2] + [0.0, 0.0, 0.25]  # back along the approach, and above
        # a slow pull: the part's texture must not move by half its period between frames (LK would
        # lock onto the wrong square of the oven door's checker)
        t_grasp = 0.25
        t_pull_end = 0.90 if spec.release else 0.85  # the oven's full opening: most of the video
        state = {"released": None}

        def frame(t):
            u = t / (T - 1)
            if u <= t_grasp:
                s = _smooth(u / t_grasp)
                H = H0.copy()
                H[:3, 3] = (1 - s) * start + s * H0[:3, 3]
                return H, q0[j], True
            if u <= t_pull_end or not spec.release:
                s = _smooth((u - t_grasp - 0.04) / (t_pull_end - t_grasp - 0.04))
                q = q0[j] + s * (target - q0[j])
                return pinch(q), q, True
            # released: the hand backs off along its approach and up; the part moves by physics
            if state["released"] is None:
                state["released"] = pinch(target)
                qq = q0.copy()
                qq[j] = target
                world.set_joint_positions(art, qq)
            Hr = state["released"].copy()
            s = _smooth((u - t_pull_end) / (1.0 - t_pull_end))
            Hr[:3, 3] = Hr[:3, 3] + s * (0.15 * Hr[:3, 2] + [0.0, 0.0, 0.10])
            return Hr, None, False

        return frame, t_grasp

    def _script_cloth(self, world, steps_per_frame: int):
        """Cover Bowl: the hand comes down on the cloth's corner nearest the bowl, pinches it, lifts it
        7 cm, sets off rising to 10 cm, carries it past the bowl's centre (12 cm: over the far rim, or the
        stretchy scarf springs back off the bowl when let go), lowers it to 7 cm and lets go, then
        rises; the cloth is simulated throughout (the corner node dragged kinematically, `World.drag_cloth`).
        Returns (frame t -> (pinch pose, None, holding), the grasp fraction, advance(t): the world from
        frame t to t + 1)."""
        import yaml

        import d2f.sim

        spec, T = self.spec, self.frames
        scene = yaml.safe_load(Path(d2f.sim.scene_path(self.scene)).read_text())
        rx, ry = next(c for c in scene["cloths"] if c["name"] == spec.object)["resolution"]
        X = np.asarray(world.cloth_nodes(spec.object))
        bowl = np.asarray(world.body_pose("bowl"))[:3, 3]
        corner = min((0, rx - 1, rx * (ry - 1), rx * ry - 1), key=lambda i: np.linalg.norm(X[i, :2] - bowl[:2]))
        c0 = X[corner].copy()
        grip = [int(i) for i in np.nonzero(np.linalg.norm(X - c0, axis=1) <= 0.021)[0]]  # a finger pad's 2 cm of it
        d = np.r_[bowl[:2] - c0[:2], 0.0]
        d /= max(np.linalg.norm(d), 1e-9)
        # from above, closing along the drag (the thumb on the far side from the bowl): the hand's
        # narrow side towards the bowl, which it must not touch
        R = _frame(-d, [0.0, 0.0, -1.0])
        over = np.r_[bowl[:2] + 0.12 * d[:2], 0.0]
        # one smooth drag (lift, set off rising to 10 cm, carry, lower to 7 cm) at a nearly constant
        # speed: the whole scarf slides with its corner, and a video's tracks survive ~1.5 cm per frame
        t_grasp, t_release = 0.14, 0.84
        path = np.array([c0, c0 + [0.0, 0.0, 0.07], c0 + 0.3 * (over - c0) + [0.0, 0.0, 0.10], over + [0.0, 0.0, 0.10],
                         over + [0.0, 0.0, 0.07]])
        hover = c0 + [0.0, 0.0, 0.25]

        def at(u: float) -> np.ndarray:
            if u <= t_grasp:
                return _interp_keys([(0.0, hover), (t_grasp - 0.04, c0), (t_grasp, c0)], u)
            if u >= t_release:
                return _interp_keys([(t_release, path[-1]), (1.0, path[-1] + [0.0, 0.0, 0.15])], u)
            return _along(path, _cruise((u - t_grasp) / (t_release - t_grasp)))

        pts = [at(t / (T - 1)) for t in range(T)]
        held = [t_grasp <= t / (T - 1) < t_release for t in range(T)]
        state = {"pinched": False}

        def advance(t: int) -> None:
            if t + 1 < T and held[t] and held[t + 1]:
                world.drag_cloth(spec.object, grip, pts[t + 1] - pts[t], 1.0 / self.fps)
                state["pinched"] = True
                return
            if state["pinched"]:
                world.release_cloth(spec.object)
                state["pinched"] = False
            world.step(steps_per_frame)

        return (lambda t: (_pose(R, pts[t]), None, held[t])), t_grasp, advance

    # --- the failures (issues 13, 28) ---------------------------------------------------------------------
    def _wrong_axis(self, world, j: int, q_mid: float, plan: dict) -> dict:
        """The wrong-axis dream from the part's joint position ``q_mid`` at the switch frame on:
        {"motion": q -> the rigid motion (world) that replaces the true one from q_mid to q, "L_mid":
        the link's pose at q_mid, "provenance"}. The true axis is measured from the world (the link's
        motion over a small step of its joint), the wrong one built about it (see the class docstring)."""
        import d2f.sim

        spec = self.spec
        art, link = spec.object, spec.joint
        q = np.asarray(world.joint_positions(art)).copy()

        def L(v):
            qq = q.copy()
            qq[j] = v
            world.set_joint_positions(art, qq)
            return np.asarray(world.link_pose(art, link))

        d = 1e-3 if q_mid + 1e-3 <= plan["upper"] else -1e-3
        L2 = L(q_mid + d)
        L1 = L(q_mid)  # (the world left at q_mid, as it was)
        A = L2 @ np.linalg.inv(L1)
        handle = (L1 @ np.r_[handle_position(spec, d2f.sim.scene_path(self.scene)), 1.0])[:3]
        s1, s2 = np.random.default_rng([self.dream_seed, 28]).choice([-1.0, 1.0], 2)
        if plan["type"] == "revolute":
            w = 0.5 * np.array([A[2, 1] - A[1, 2], A[0, 2] - A[2, 0], A[1, 0] - A[0, 1]])
            a = np.sign(d) * w / np.linalg.norm(w)
            p = np.linalg.lstsq(np.eye(3) - A[:3, :3], A[:3, 3], rcond=None)[0]
            p = p + ((handle - p) @ a) * a  # the hinge's point nearest the handle
            r = (handle - p) / np.linalg.norm(handle - p)
            axis = _rotation(r, s1 * self.wrong_tilt) @ a  # tilted about the hinge-to-handle line
            point = p + s2 * self.wrong_shift * np.cross(a, r)  # shifted across both
            rate = 1.0  # rad of the wrong turn per rad of the joint
            true = {"type": "revolute", "direction": a, "point": p}
            how = f"the hinge tilted {np.degrees(self.wrong_tilt):.0f} deg and shifted {self.wrong_shift * 100:.0f} cm"
        else:
            slide = np.sign(d) * A[:3, 3] / np.linalg.norm(A[:3, 3])
            up = np.array([0.0, 0.0, 1.0]) - slide[2] * slide
            if np.linalg.norm(up) < 1e-6:  # a vertical slide: any axis across it
                up = np.cross(slide, [1.0, 0.0, 0.0])
            up /= np.linalg.norm(up)
            lat = np.cross(up, slide)
            _, ln = part_link(spec, d2f.sim.scene_path(self.scene))
            pts = np.vstack([(L1 @ _yaml_pose(sh.get("pose")) @ np.c_[P, np.ones(len(P))].T).T[:, :3]
                             for sh in ln.get("shapes", []) if (P := _shape_points(sh)) is not None])
            width = float(np.max(s1 * (pts - handle) @ lat))  # to the part's side edge, on the drawn side
            point = handle + s1 * width * lat
            axis = up if np.cross(up, handle - point) @ slide > 0 else -up  # the handle sets off along the pull
            rate = 1.0 / width  # the handle's arc as long as its slide
            true = {"type": "prismatic", "direction": slide, "point": handle}
            how = "a swing about an axis at the part's side edge instead of its slide"
        # tilt_deg: the wrong axis against the true hinge (a drawer's swing axis stands across its slide);
        # shift_m: the hinge moved across (revolute), the swing axis's distance from the handle (prismatic)
        revolute = plan["type"] == "revolute"
        prov = {"switch_frame": self.frames // 2, "joint_position_at_switch": float(q_mid), "motion": how,
                "tilt_deg": float(np.degrees(np.arccos(np.clip(abs(axis @ true["direction"]), 0, 1)))) if revolute
                else 90.0, "shift_m": float(self.wrong_shift) if revolute else float(width)}
        frames = {"world": np.eye(4)}
        if world.has_robot:
            frames["robot"] = np.linalg.inv(np.asarray(world.robot_base_pose))
        for name, T in frames.items():
            prov[name] = {"axis": {"direction": (T[:3, :3] @ axis).tolist(),
                                   "point": (T[:3, :3] @ point + T[:3, 3]).tolist()},
                          "true": {"type": true["type"], "direction": (T[:3, :3] @ true["direction"]).tolist(),
                                   "point": (T[:3, :3] @ true["point"] + T[:3, 3]).tolist()}}
        return {"motion": lambda v: _about(axis, point, rate * (v - q_mid)), "L_mid": L1, "provenance": prov}

    def _failing(self, world, cam, t: int, obj, T0_obj):
        """The camera to render frame ``t`` with, the world changed as the failure wants (from the
        video's middle on)."""
        if self.failure is None or t < self.frames // 2:
            return cam
        s = (t - self.frames // 2 + 1) / max(1, self.frames - self.frames // 2)
        if self.failure == "morph":
            world.set_visible(self.spec.object, False)
            world.set_body_pose("dream_copy", obj)
        elif self.failure == "hallucinate":
            P = T0_obj.copy()
            P[:3, 3] += [-0.10, 0.20, 0.0]  # another spot on the table, away from where the object goes
            world.set_body_pose("dream_copy", P)
        elif self.failure == "camera":
            import d2f.sim

            a = np.radians(6.0) * s
            pan = np.array([[np.cos(a), 0.0, np.sin(a), 0.0], [0.0, 1.0, 0.0, 0.0], [-np.sin(a), 0.0, np.cos(a), 0.0],
                            [0.0, 0.0, 0.0, 1.0]])
            pan[:3, 3] = [0.05 * s, 0.0, 0.0]
            return d2f.sim.Camera(width=cam.width, height=cam.height, K=np.asarray(cam.K),
                                  T_robot_cam=np.asarray(cam.T_robot_cam) @ pan, name=cam.name)
        return cam

    # --- the video --------------------------------------------------------------------------------
    def generate(self, instruction: str, rgb0: np.ndarray | None = None, goal: np.ndarray | None = None) -> Video:
        from d2f.sim.oracle import role

        with role("dreamer"):
            return self._generate(instruction, rgb0)

    def _generate(self, instruction: str, rgb0: np.ndarray | None) -> Video:
        _, world = self._world()
        cam = world.camera(self.camera)
        spec = self.spec
        frames, depths, thumb, joint_q = [], [], np.full((self.frames, 3), np.nan), []
        steps_per_frame = max(1, int(round(1.0 / (self.fps * world.timestep))))
        if spec.kind == "rigid":
            poses, objects, t_grasp = self._script_rigid(world)
            script = lambda t: (poses[t], objects[t], True)  # noqa: E731
        elif spec.kind == "cloth":
            script, t_grasp, advance = self._script_cloth(world, steps_per_frame)
        else:
            import d2f.sim

            plan = part_target(world, spec, d2f.sim.scene_path(self.scene))
            script, t_grasp = self._script_articulated(world, plan["target"])
            q_art = np.asarray(world.joint_positions(spec.object)).copy()
            j = list(world.joint_names(spec.object)).index(spec.joint)
        T0_obj = np.asarray(world.body_pose(spec.object)) if spec.kind == "rigid" else None
        wrong = None  # the wrong-axis motion, from the switch frame on
        for t in range(self.frames):
            H, obj, _holding = script(t)
            if spec.kind == "rigid":
                world.set_body_pose(spec.object, obj)
            elif spec.kind == "articulated" and obj is not None:
                q_art[j] = obj
                world.set_joint_positions(spec.object, q_art)
            if self.failure == "wrong_axis" and t >= self.frames // 2:
                q_now = float(np.asarray(world.joint_positions(spec.object))[j])  # the scripted (true) motion's
                if wrong is None:
                    wrong = self._wrong_axis(world, j, q_now, plan)
                    world.set_visible(f"{spec.object}/{spec.joint}", False)
                Lw = wrong["motion"](q_now) @ wrong["L_mid"]
                world.set_body_pose("dream_part", Lw)
                H = Lw @ np.linalg.solve(np.asarray(world.link_pose(spec.object, spec.joint)), H)  # the hand holds on
            world.set_body_pose("hand", _pose(np.eye(3), _AWAY) if t == 0 else H)
            if t > 0:  # the hand is in view from frame 1 on
                thumb[t] = H[:3, 3]
            if spec.kind == "articulated":  # the dream's own joint value per frame (truth: for benchmarks only)
                joint_q.append(float(np.asarray(world.joint_positions(spec.object))[j]))
            view = world.render(self._failing(world, cam, t, obj, T0_obj))
            frames.append(view.rgb.copy())
            depths.append(view.depth.copy())
            if spec.kind == "cloth":  # the cloth is simulated, dragged by its corner while held
                advance(t)
            elif obj is None:  # the part moves on by itself until the next frame; the released hand is
                # only drawn: it is posed kinematically and would otherwise shove the part it just let go
                # of (at the oven's 72° it sat under the door and slammed it shut, to 3°)
                world.set_body_pose("hand", _pose(np.eye(3), _AWAY))
                if wrong is None:  # (the wrong-axis copy is static: it stays where the hand left it)
                    world.step(steps_per_frame)
        frames = np.stack(frames)
        prov = {"generator": "sim", "scene": str(self.scene), "seed": self.seed, "dream_seed": self.dream_seed,
                "task": spec.name, "failure": self.failure,
                "frames": self.frames, "fps": self.fps, "camera": self.camera, "grasp_fraction": t_grasp,
                "hand": "scripted skin-coloured compound body moved kinematically; the robot hidden",
                "thumb": "the hand's pinch point (robot frame); NaN in frame 0, before the hand enters"}
        if spec.kind == "cloth":
            prov["final_coverage"] = round(float(world.success().value), 4)  # the dream's own outcome
        if spec.kind == "articulated":
            prov["final_joint_position"] = float(np.asarray(world.joint_positions(spec.object))[j])
            prov["joint_positions"] = [round(v, 6) for v in joint_q]  # per frame, as rendered
            prov["target"] = plan
            if wrong is not None:
                prov["wrong_axis"] = wrong["provenance"]
                prov["final_joint_position_note"] = ("the hidden true part's; the dreamed part turned about the "
                                                     "wrong axis")
        if rgb0 is not None:
            r0 = np.asarray(rgb0)
            prov["first_frame_max_diff_to_I0"] = int(np.abs(frames[0].astype(int) - r0.astype(int)).max()) \
                if r0.shape == frames[0].shape else None
        depth = np.stack(depths)
        if self.depth_kind == "metric":
            prov["depth"] = "the simulator's exact depth of each dreamed frame (oracle)"
        elif self.depth_kind == "relative":
            rng = np.random.default_rng([self.dream_seed, 7])
            s, b = float(rng.uniform(0.5, 2.0)), float(rng.uniform(-0.3, 0.3))
            noisy = depth * (1.0 + 0.005 * rng.standard_normal(depth.shape))
            depth = np.where(depth > 0, s * noisy + b, 0.0).astype(np.float32)
            prov["depth"] = ("relative: the simulator's depth through an unknown affine map with 0.5 % noise "
                             "(stands in for a video-depth model; align it to D0)")
        else:
            depth = None
            prov["depth"] = "none"
        if not self.report_thumb:
            thumb = None
            prov["thumb"] = "not reported (a video model reports no hand)"
        return DreamVideo(frames=frames, fps=self.fps, prompt=instruction or prompt_for(spec.name), provenance=prov,
                          thumb=thumb, depth=depth)


def _cruise(u: float, ramp: float = 0.2) -> float:
    """Time scaling on [0, 1] with smooth speed ramps over the first and last ``ramp`` and a constant
    speed between (the peak speed 1 / (1 - ramp) of the mean)."""
    u = float(np.clip(u, 0.0, 1.0))
    grid = np.linspace(0.0, 1.0, 401)
    v = np.minimum(1.0, np.minimum(_smooth(grid / ramp), _smooth((1.0 - grid) / ramp)))
    s = np.r_[0.0, np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(grid))]
    return float(np.interp(u, grid, s / s[-1]))


def _along(path: np.ndarray, s: float) -> np.ndarray:
    """The point at the share ``s`` in [0, 1] of a polyline's (K, 3) length."""
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    at = np.r_[0.0, np.cumsum(seg)] / max(seg.sum(), 1e-12)
    return np.array([np.interp(s, at, path[:, k]) for k in range(3)])


def _interp_keys(keys, u: float) -> np.ndarray:
    """Piecewise minimum-jerk interpolation through (time, position) keys."""
    for (t0, p0), (t1, p1) in zip(keys[:-1], keys[1:]):
        if u <= t1:
            s = _smooth((u - t0) / (t1 - t0)) if t1 > t0 else 1.0
            return (1 - s) * np.asarray(p0, dtype=float) + s * np.asarray(p1, dtype=float)
    return np.asarray(keys[-1][1], dtype=float)
