"""Bad scene files and bad calls raise ValueError naming the field or argument (issue 4 acceptance)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import d2f
import d2f.sim as sim

GOOD = """\
name: tiny
bodies:
  - name: table
    static: true
    shapes: [{type: box, size: [1, 1, 0.05], pose: {xyz: [0, 0, -0.025]}}]
  - name: box
    mass: 0.1
    shapes: [{type: box, size: [0.05, 0.05, 0.05], pose: {xyz: [0, 0, 0.025]}}]
"""


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "scene.yaml"
    p.write_text(text)
    return p


def test_good_scene_loads(tmp_path):
    w = sim.World.from_scene(write(tmp_path, GOOD))
    w.step(100)
    assert w.body_pose("box")[2, 3] == pytest.approx(0.0, abs=1e-3)


def test_missing_field_is_named(tmp_path):
    with pytest.raises(ValueError, match=r"bodies\[1\]\.mass.*missing"):
        sim.World.from_scene(write(tmp_path, GOOD.replace("    mass: 0.1\n", "")))


def test_negative_mass_is_named(tmp_path):
    with pytest.raises(ValueError, match=r"bodies\[1\]\.mass.*-0\.1"):
        sim.World.from_scene(write(tmp_path, GOOD.replace("mass: 0.1", "mass: -0.1")))


def test_unknown_shape_is_named(tmp_path):
    with pytest.raises(ValueError, match=r"bodies\[1\]\.shapes\[0\]\.type.*cone"):
        sim.World.from_scene(write(tmp_path, GOOD.replace("{type: box, size: [0.05", "{type: cone, size: [0.05")))


def test_missing_mesh_file_is_named(tmp_path):
    text = GOOD.replace("{type: box, size: [0.05, 0.05, 0.05], pose: {xyz: [0, 0, 0.025]}}", "{type: mesh, file: gone.obj}")
    with pytest.raises(ValueError, match=r"bodies\[1\]\.shapes\[0\]\.file.*gone\.obj.*does not exist"):
        sim.World.from_scene(write(tmp_path, text))


def test_unknown_field_and_bad_yaml(tmp_path):
    with pytest.raises(ValueError, match=r"bodies\[0\]\.colour.*unknown field"):
        sim.World.from_scene(write(tmp_path, GOOD.replace("    static: true\n", "    static: true\n    colour: red\n")))
    with pytest.raises(ValueError, match="not valid YAML"):
        sim.World.from_scene(write(tmp_path, "name: [oops"))
    with pytest.raises(ValueError, match="no scene file or shipped scene"):
        sim.World.from_scene(tmp_path / "absent.yaml")
    with pytest.raises(ValueError, match="seed"):
        sim.World.from_scene(write(tmp_path, GOOD), seed=-1)


def test_bad_calls_raise_value_error():
    w = sim.World.from_scene("push_t", seed=0)
    with pytest.raises(ValueError, match="unknown body \"nope\""):
        w.body_pose("nope")
    with pytest.raises(ValueError, match="unknown camera"):
        w.render("nope")
    with pytest.raises(ValueError, match=r"shape \(4, 4\)"):
        w.set_body_pose("tblock", np.eye(3))
    with pytest.raises(ValueError, match="direction"):
        w.push(c_x=0.5, c_y=0.0, dir_x=0.0, dir_y=0.0, distance=0.1)
    with pytest.raises(ValueError, match="no robot"):
        w.robot_q
    with pytest.raises(ValueError, match="other scene|values"):
        w.restore_state(sim.World.from_scene("bread_in_bowl").save_state())
    r = sim.World.from_scene("bread_in_bowl", seed=0)
    with pytest.raises(ValueError, match=r"q of shape \(2, 7\)"):
        r.follow_trajectory(np.array([0.0, 1.0]), np.zeros((2, 6)))
    with pytest.raises(ValueError, match="increasing"):
        r.follow_trajectory(np.array([1.0, 1.0]), np.zeros((2, 7)))
    with pytest.raises(ValueError, match="no pusher"):
        r.push(c_x=0.5, c_y=0.0, dir_x=1.0, dir_y=0.0, distance=0.1)
    with pytest.raises(ValueError, match="force"):
        r.gripper_close(force=-1.0)


def test_task_free_scene_has_no_success(tmp_path):
    w = sim.World.from_scene(write(tmp_path, GOOD))
    with pytest.raises(d2f.Error, match="no task"):
        w.success()
