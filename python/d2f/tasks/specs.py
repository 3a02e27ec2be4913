"""The tasks that run end to end (paper, Experiments "Tasks" and appendix "In-the-Wild Tasks"): which
scene, which object, what the dreamer's hand does, and the settings of the stages that differ per task.

Geometry the dreamer needs (where a handle is, how wide it is) is read from the shipped scene files'
authoring, as a video model "knows" where a handle is; the pipeline after the video never sees it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["TASKS", "TaskSpec", "handle_position", "part_link", "task_spec"]


@dataclass(frozen=True)
class TaskSpec:
    """One task. ``object``: the body or articulation the instruction is about (its segmentation labels
    give the 'given mask' on I0); ``kind``: ``"rigid"`` (a free body, grasped and carried),
    ``"articulated"`` (a movable part, grasped at its handle and moved about its joint) or ``"cloth"``
    (a deformable sheet, pinched at a corner and dragged; the flow of the grasped region drives the
    rigid-grasp plan, paper Sec. III-C)."""

    name: str
    title: str               # as in the paper's table
    scene: str
    object: str
    kind: str
    joint: str = ""                      # articulated: the moved link (= its joint's name)
    handle: tuple | None = None          # articulated: the handle's centre in the link frame [m] (None: from the scene)
    handle_width: float = 0.0            # [m] across the pinch
    pinch_axis: tuple = (0.0, 0.0, 1.0)  # articulated: the pinch's closing axis in the link frame
    approach: tuple = (0.0, 0.0, -1.0)   # articulated: the hand's approach in the link frame
    target: float | None = None          # articulated: the joint position the hand moves it to [rad or m]; None
                                         # (the shipped tasks): from the scene (`d2f.tasks.dreamer.part_target`)
    solid_below_surface: bool = True     # grasp candidates: the object is solid below its seen surface
    hand_width: float = 0.05             # rigid: [m] across the pinch
    release: bool = False                # articulated: the hand lets go at the target and the part moves on by physics
    tracker: str | None = None           # the 2D tracker unless the run names one (None: d2f.flow.track's default)


TASKS: dict[str, TaskSpec] = {
    # bread: a 9 x 5 x 3.5 cm box with a half-cylinder crust, pinched across its 5 cm (scenes/bread_in_bowl.yaml)
    "bread_in_bowl": TaskSpec("bread_in_bowl", "Bread in Bowl", "bread_in_bowl", "bread", "rigid", hand_width=0.05),
    # the door's handle bar (2 x 22 x 1.5 cm, the door's outermost shape), pinched across its
    # 1.5 cm from the front; pulled through the full opening — the scene's rule (`part_target`): 5 deg
    # before the handle meets the table, 72 deg on the shipped oven — and let go: the spring-balanced
    # door stays there (success: >= 60 deg after release)
    "open_oven": TaskSpec("open_oven", "Open Oven", "open_oven", "oven", "articulated", joint="door",
                          handle_width=0.015, pinch_axis=(0.0, 0.0, 1.0),
                          approach=(1.0, 0.0, 0.0), release=True, solid_below_surface=False),
    # the drawer's handle bar (2 x 12 x 2 cm, the drawer's outermost shape), pinched across its
    # 2 cm from above; pulled all the way out (98 % of the scene's travel: 0.245 of 0.25 m on the
    # shipped cabinet; success: >= 90 %)
    "open_drawer": TaskSpec("open_drawer", "Open Drawer", "open_drawer", "cabinet", "articulated", joint="drawer",
                            handle_width=0.02, pinch_axis=(1.0, 0.0, 0.0),
                            approach=(0.0, 0.0, -1.0), solid_below_surface=False),
    # a cupboard's side-hinged door (scenes/open_cabinet.yaml: vertical hinge on its +y front edge):
    # the vertical handle bar near the free edge (2 x 1.5 x 16 cm, the door's outermost shape),
    # pinched across its 1.5 cm from the front and swung open (98 % of the hinge's range, nothing in
    # its way) and let go: the hinge's friction holds it (success: >= 60 deg after release)
    "open_cabinet": TaskSpec("open_cabinet", "Open Cabinet", "open_cabinet", "cupboard", "articulated", joint="door",
                             handle_width=0.015, pinch_axis=(0.0, 1.0, 0.0),
                             approach=(1.0, 0.0, 0.0), release=True, solid_below_surface=False),
    # the scarf (a 20 x 20 cm cloth, scenes/cover_bowl.yaml): the hand pinches the corner nearest the
    # bowl from above, lifts it, carries it past the bowl's centre, lowers it and lets go (paper,
    # appendix prompt: "lifted by a corner and directly dragged over the blue bowl in one smooth motion")
    # tracked by chained DIS: the default tracker's local motion model rejects the stretching corner's
    # tracks (seed 1: 0 of 15 within 4 cm of the corner survive the lift; DIS keeps 14)
    "cover_bowl": TaskSpec("cover_bowl", "Cover Bowl", "cover_bowl", "scarf", "cloth", hand_width=0.012,
                           solid_below_surface=False, tracker="dis"),
}


def task_spec(name: str) -> TaskSpec:
    """The spec of a task name; ValueError listing the known tasks otherwise."""
    if name not in TASKS:
        raise ValueError(f"unknown task {name!r}; known tasks: {', '.join(TASKS)}")
    return TASKS[name]


def part_link(spec: TaskSpec, scene_file) -> tuple[dict, dict]:
    """(the articulation, its moved link) of an articulated task as the scene file authors them (the
    joint's type, range and origin, the link's shapes and material); ValueError when the scene has none."""
    import yaml  # PyYAML (a dependency of transformers)
    from pathlib import Path

    scene = yaml.safe_load(Path(scene_file).read_text())
    for art in scene.get("articulations", []):
        if art.get("name") != spec.object:
            continue
        for link in art.get("links", []):
            if link.get("name") == spec.joint:
                return art, link
    raise ValueError(f"no link {spec.joint!r} of the articulation {spec.object!r} in {scene_file}")


def handle_position(spec: TaskSpec, scene_file) -> np.ndarray:
    """The handle's centre in the moved link's frame [m]: ``spec.handle``, or the centre of the link's
    outermost shape (smallest x: the shipped oven, drawer and cupboard are authored facing -x) in the scene."""
    if spec.handle is not None:
        return np.asarray(spec.handle, dtype=float)
    _, link = part_link(spec, scene_file)
    xyz = [np.asarray(sh.get("pose", {}).get("xyz", [0, 0, 0]), dtype=float) for sh in link.get("shapes", [])]
    if not xyz:
        raise ValueError(f"the link {spec.joint!r} of {spec.object!r} has no shapes in {scene_file}")
    return min(xyz, key=lambda p: p[0])
