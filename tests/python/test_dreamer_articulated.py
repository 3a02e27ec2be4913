"""The sim dreamer on articulated parts (issue 28): the part's target from the scene (its joint range,
its success threshold, what is in its way), the side-hinged cabinet door, and the ``wrong_axis``
dream failure (paper, Experiments: video models "revolving around the wrong axis")."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from d2f import sim
from d2f.tasks.dreamer import SimDreamer, part_target
from d2f.tasks.specs import task_spec

FRAMES = 16


def _variant(tmp_path, task: str, edit) -> str:
    """A copy of a shipped scene, changed by ``edit(scene)``, written to tmp (mesh-free scenes only)."""
    scene = yaml.safe_load(Path(sim.scene_path(task)).read_text())
    edit(scene)
    path = tmp_path / f"{task}_variant.yaml"
    path.write_text(json.dumps(scene))
    return str(path)


def _link(scene: dict, art: str, link: str) -> dict:
    a = next(a for a in scene["articulations"] if a["name"] == art)
    return next(ln for ln in a["links"] if ln["name"] == link)


# --- the target from the scene ------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", [0, 5])
def test_the_shipped_targets_come_from_the_scenes(seed):
    oven = part_target(sim.World.from_scene("open_oven", seed), task_spec("open_oven"), sim.scene_path("open_oven"))
    # the handle meets the table at about 77 deg (scenes/open_oven.yaml); the dream stops 5 deg before,
    # where the old fixed TaskSpec target was (72 deg)
    assert oven["contact"] is not None and 76.0 < np.degrees(oven["contact"]) < 79.0
    assert abs(np.degrees(oven["target"]) - 72.0) < 1.5 and np.isclose(oven["target"], oven["contact"] - np.radians(5.0))
    assert np.isclose(np.degrees(oven["threshold"]), 60.0, atol=1e-6)  # the C++ default (paper: >= 60 deg)
    drawer = part_target(sim.World.from_scene("open_drawer", seed), task_spec("open_drawer"), sim.scene_path("open_drawer"))
    assert drawer["contact"] is None and np.isclose(drawer["target"], 0.98 * 0.25)
    assert np.isclose(drawer["threshold"], 0.9 * 0.25, atol=1e-9)  # 90 % of the travel


def test_the_target_leaves_the_world_as_it_was():
    world = sim.World.from_scene("open_drawer", 3)
    q0 = np.asarray(world.joint_positions("cabinet")).copy()
    part_target(world, task_spec("open_drawer"), sim.scene_path("open_drawer"))
    assert np.array_equal(np.asarray(world.joint_positions("cabinet")), q0)


def test_a_drawer_with_a_shorter_travel_is_dreamed(tmp_path):
    """A 0.22 m drawer: the old fixed 0.245 m target was outside its range (q[0] = 0.2289 is outside
    [0, 0.22]); now it is pulled to 98 % of the scene's travel, past its 90 %."""
    def shorter(scene):
        drawer = _link(scene, "cabinet", "drawer")
        drawer["joint"]["upper"] = 0.22
        for sh in drawer["shapes"]:  # 3 cm shorter from the back: bottom and sides 0.27 deep, the back 3 cm forward
            if sh["size"][0] == 0.30:
                sh["size"][0] = 0.27
                sh["pose"]["xyz"][0] -= 0.015
            elif sh["pose"]["xyz"][0] > 0.1:
                sh["pose"]["xyz"][0] -= 0.03

    path = _variant(tmp_path, "open_drawer", shorter)
    world = sim.World.from_scene(path, 1)
    plan = part_target(world, task_spec("open_drawer"), path)
    assert np.isclose(plan["target"], 0.98 * 0.22) and np.isclose(plan["threshold"], 0.9 * 0.22, atol=1e-9)
    video = SimDreamer("open_drawer", 1, frames=FRAMES, scene=path).generate("")
    q = video.provenance["final_joint_position"]
    assert 0.9 * 0.22 <= q <= 0.22 and video.provenance["target"]["target"] == plan["target"]
    world.set_joint_positions("cabinet", np.array([q]))
    assert world.success().success, world.success().message


def test_a_body_in_the_doors_way_stops_the_dream_before_it(tmp_path):
    """A box on the table in the cabinet door's swing: the dream stops 5 deg before the door meets it,
    and refuses (one line) when that is short of the success threshold."""
    def box_at(deg):
        def edit(scene):
            cup = next(a for a in scene["articulations"] if a["name"] == "cupboard")
            cup.pop("random")
            cup["pose"] = {"xyz": [0.7, 0.0, 0.0]}  # the hinge at (0.56, -0.15) in the world
            a = np.radians(deg)
            centre = [0.56 - 0.2 * np.sin(a), -0.15 + 0.2 * np.cos(a), 0.04]  # 20 cm out along the door at `deg`
            scene["bodies"].append({"name": "kettle", "static": True,
                                    "shapes": [{"type": "box", "size": [0.05, 0.05, 0.08], "pose": {"xyz": centre}}]})
        return edit

    spec = task_spec("open_cabinet")
    far = _variant(tmp_path, "open_cabinet", box_at(85.0))
    plan = part_target(sim.World.from_scene(far, 0), spec, far)
    assert plan["contact"] is not None and 65.0 < np.degrees(plan["contact"]) < 85.0
    assert np.isclose(plan["target"], plan["contact"] - np.radians(5.0)) and "touches another body" in plan["rule"]
    near = _variant(tmp_path, "open_cabinet", box_at(45.0))
    with pytest.raises(ValueError, match="cannot be dreamed past its success threshold"):
        part_target(sim.World.from_scene(near, 0), spec, near)


def test_a_scene_whose_task_is_about_another_part_is_refused(tmp_path):
    def other(scene):
        scene["task"]["joint"] = "lid"
        _link(scene, "oven", "door")["name"] = "lid"

    path = _variant(tmp_path, "open_oven", other)
    with pytest.raises(ValueError, match="no link 'door' of the articulation 'oven'"):
        part_target(sim.World.from_scene(path, 0), task_spec("open_oven"), path)


# --- the side-hinged cabinet door ---------------------------------------------------------------------------
def test_the_cabinet_door_is_dreamed_open_and_judged():
    world = sim.World.from_scene("open_cabinet", 2)
    assert not world.success().success and "cabinet door open 0 deg (needed 60 deg)" in world.success().message
    hinge = np.asarray(world.link_pose("cupboard", "door"))
    assert abs(hinge[:3, 2] @ [0.0, 0.0, 1.0]) > 0.999  # a vertical hinge (the link's z is its axis here)
    video = SimDreamer("open_cabinet", 2, frames=24).generate("")
    q = video.provenance["final_joint_position"]
    assert np.degrees(q) > 80.0  # swung open (98 % of its 92 deg), and left there: friction holds it
    assert video.prompt.startswith("The cabinet door is swung open")
    world.set_joint_positions("cupboard", np.array([q]))
    result = world.success()
    assert result.success and abs(np.degrees(result.value) - np.degrees(q)) < 1e-6, result.message
    from d2f.tasks.judge import _metric

    assert _metric(task_spec("open_cabinet"), result) == (round(float(np.degrees(q)), 2), "door angle [deg]")


def test_the_cabinet_door_stays_where_it_is_left_and_is_in_view():
    world = sim.World.from_scene("open_cabinet", 4)
    cam = world.camera("front")
    door = world.segmentation_id("cupboard", "door")
    assert (world.render(cam).seg == door).sum() > 3000  # its front seen closed
    world.set_joint_positions("cupboard", np.array([np.radians(75.0)]))
    world.step(480)  # 2 s
    assert abs(np.degrees(np.asarray(world.joint_positions("cupboard"))[0]) - 75.0) < 1.0
    assert (world.render(cam).seg == door).sum() > 3000  # and swung open


# --- the wrong-axis dream failure --------------------------------------------------------------------------
@pytest.mark.parametrize("task", ["open_oven", "open_drawer", "open_cabinet"])
def test_the_wrong_axis_dream_turns_the_part_about_another_axis(task):
    seed, m = 3, FRAMES // 2
    good = SimDreamer(task, seed, frames=FRAMES, depth="metric", report_thumb=True).generate("")
    bad = SimDreamer(task, seed, frames=FRAMES, depth="metric", report_thumb=True, failure="wrong_axis").generate("")
    p = bad.provenance
    assert p["failure"] == "wrong_axis" and p["wrong_axis"]["switch_frame"] == m
    wa = p["wrong_axis"]["world"]
    axis, point = np.asarray(wa["axis"]["direction"]), np.asarray(wa["axis"]["point"])
    true = np.asarray(wa["true"]["direction"])
    if wa["true"]["type"] == "revolute":
        assert np.isclose(np.degrees(np.arccos(abs(axis @ true))), 30.0, atol=1e-6)  # the hinge tilted 30 deg
    else:
        assert abs(axis @ true) < 1e-9  # the drawer swings about an axis across its slide
    # the same video up to the switch, no jump there: the hand's pinch point, then the frames
    np.testing.assert_allclose(bad.thumb[1:m + 1], good.thumb[1:m + 1], atol=1e-9)
    assert np.array_equal(bad.frames[:m], good.frames[:m])
    assert np.abs(bad.frames[m].astype(int) - good.frames[m].astype(int)).mean() < 0.5
    # from the switch on the hand (holding the part) moves on a circle about the wrong axis ...
    held = bad.thumb[m:int(0.85 * (FRAMES - 1)) + 1]
    rel = held - point
    along = rel @ axis
    radius = np.linalg.norm(rel - np.outer(along, axis), axis=1)
    assert np.ptp(along) < 1e-6 and np.ptp(radius) < 1e-6
    # ... away from where the true motion goes by the end of the pull (the swung drawer's handle: 2 cm
    # off its slide, its far corners further)
    assert np.linalg.norm(held[-1] - good.thumb[len(held) - 1 + m]) > 0.02
    # the depth changes where the frames do (one world renders both)
    rgb = np.abs(bad.frames[-1].astype(int) - good.frames[-1].astype(int)).max(axis=2) > 30
    dep = np.abs(bad.depth[-1] - good.depth[-1]) > 0.005
    assert rgb.sum() > 2000 and (rgb & dep).sum() > 0.6 * rgb.sum()
    # the robot frame's record is the world's moved by the robot's base
    world = sim.World.from_scene(task, seed)
    T = np.linalg.inv(np.asarray(world.robot_base_pose))
    np.testing.assert_allclose(p["wrong_axis"]["robot"]["axis"]["point"], T[:3, :3] @ point + T[:3, 3], atol=1e-9)


def test_wrong_axis_needs_an_articulated_task():
    with pytest.raises(ValueError, match="'wrong_axis' moves a jointed part: it needs an articulated task, not bread_in_bowl"):
        SimDreamer("bread_in_bowl", 0, failure="wrong_axis")
    with pytest.raises(ValueError, match="expected wrong_tilt in"):
        SimDreamer("open_oven", 0, failure="wrong_axis", wrong_tilt=np.radians(120.0))


def test_wrong_axis_is_a_cli_choice():
    from d2f.cli import build_parser

    args = build_parser().parse_args(["run", "--task", "open_cabinet", "--dream-failure", "wrong_axis", "--out", "x"])
    assert args.dream_failure == "wrong_axis" and args.task == "open_cabinet"
