"""The controller file carries the compliant pull about a door's or a drawer's joint (issue 28:
``plan.d2ftraj`` version 2, ``d2f_pull`` in <d2f/control.h>): the C library's reference arc is the
one d2f's own pull follows in simulation, a pull out of range is refused with nothing written, and
``d2f run`` from files on an articulated object writes it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

import d2f
from d2f.plan import Plan
from d2f.plan.compliance import PullGains, controller_pull
from d2f.tasks.compliant import _Joint

READY = ["0", "-0.3", "0", "-2.2", "0", "1.9", "0.785"]


def _plan() -> Plan:
    q = np.array([[0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785], [0.1, -0.2, 0.0, -2.1, 0.0, 1.9, 0.8]])
    return Plan(times=np.array([0.0, 1.0]), waypoints=q, tcp_poses=np.repeat(np.eye(4)[None], 2, axis=0),
                joint_names=[f"j{i}" for i in range(7)])


def _grasp() -> np.ndarray:
    G = np.eye(4)
    G[:3, :3] = [[0, 1, 0], [1, 0, 0], [0, 0, -1]]
    G[:3, 3] = [0.42, -0.1, 0.21]
    return G


@pytest.mark.parametrize("kind,axis,origin,goal", [("revolute", [0.05, -0.99, 0.1], [0.55, 0.0, 0.03], 1.2),
                                                   ("prismatic", [-1.0, 0.1, 0.0], [0.0, 0.0, 0.0], 0.22)])
def test_the_controllers_reference_is_the_simulated_pulls_joint(kind, axis, origin, goal, tmp_path):
    art = SimpleNamespace(kind=kind, axis=np.asarray(axis) / np.linalg.norm(axis), origin=np.asarray(origin), q_final=goal)
    G = _grasp()
    pull = controller_pull(art, G, 7)
    path = _plan().save_controller(tmp_path / "plan.d2ftraj", pull=pull)
    assert int.from_bytes(path.read_bytes()[8:12], "little") == 2
    ctrl = d2f._core.ControllerTrajectory.load(path)
    got = ctrl.pull
    g = PullGains()
    assert got["kind"] == kind and got["q_goal"] == goal and got["force_limit"] == g.force_limit
    k = g.slide_stiffness if kind == "prismatic" else g.stiffness
    np.testing.assert_array_equal(got["stiffness"], [*k, *(3 * [g.rot_stiffness])])
    np.testing.assert_array_equal(got["grasp"], G)
    joint = _Joint(kind, art.axis, art.origin)  # what d2f's Bullet arm pulls about
    for s in np.linspace(0.0, goal, 7):
        T, F, clamped = ctrl.pull_reference(s)
        assert not clamped
        np.testing.assert_allclose(T, joint.motion(s) @ G, atol=1e-12)
        np.testing.assert_allclose(F, joint.frame(T[:3, 3]), atol=1e-12)
        assert ctrl.pull_opening(T[:3, 3]) == pytest.approx(s, abs=1e-12)
    assert ctrl.pull_reference(goal + 1.0)[2]  # past the goal: clamped to it


def test_a_pull_out_of_range_is_refused_and_nothing_is_written(tmp_path):
    art = SimpleNamespace(kind="revolute", axis=np.array([0.0, -1.0, 0.0]), origin=np.zeros(3), q_final=1.2)
    with pytest.raises(ValueError, match="force_limit"):
        controller_pull(art, _grasp(), 7, PullGains(force_limit=500.0))
    with pytest.raises(ValueError, match="lead"):
        _plan().save_controller(tmp_path / "a.d2ftraj", pull=controller_pull(art, _grasp(), 7, PullGains(lead_rad=2.0)))
    with pytest.raises(ValueError, match="travel"):
        _plan().save_controller(tmp_path / "b.d2ftraj", pull=controller_pull(SimpleNamespace(**{**art.__dict__, "q_final": 9.0}), _grasp(), 7))
    with pytest.raises(ValueError, match="revolute or prismatic"):
        controller_pull(SimpleNamespace(**{**art.__dict__, "kind": "free"}), _grasp(), 7)
    assert list(tmp_path.iterdir()) == []
    # a plan without a pull stays version 1, what earlier controllers read
    p = _plan().save_controller(tmp_path / "plain.d2ftraj")
    assert int.from_bytes(p.read_bytes()[8:12], "little") == 1 and d2f._core.ControllerTrajectory.load(p).pull is None


def test_run_from_files_on_an_oven_writes_the_pull_about_the_door(tmp_path):
    sim = pytest.importorskip("d2f.sim", reason="the simulator module d2f.sim is not built (it makes the test's files)")
    from d2f.flow import write_video
    from d2f.sim.oracle import SimOracle
    from d2f.sim.robot import observe
    from d2f.tasks.dreamer import SimDreamer

    d = tmp_path / "robot_files"
    d.mkdir()
    world = sim.World.from_scene("open_oven", 1001)
    oracle = SimOracle(world)
    obs = observe(world, instruction="open the oven")
    obs.save(d)
    video = SimDreamer("open_oven", 1001, oracle=oracle, depth="relative").generate("", obs.rgb)
    write_video(d / "video.mp4", video.frames, video.fps)
    np.save(d / "depth_video.npy", np.asarray(video.depth, dtype=np.float32))  # the dream's relative depth
    u, v = oracle.click("oven")
    out = tmp_path / "out"
    code = "import sys; sys.modules['d2f.sim'] = None; from d2f.cli import main; sys.exit(main(sys.argv[1:]))"
    r = subprocess.run([sys.executable, "-c", code, "run", "--rgb", d / "I0.png", "--depth", d / "D0.npy", "--camera",
                        d / "camera.json", "--video", d / "video.mp4", "--depth-video", d / "depth_video.npy", "--instruction", "open the oven", "--point", str(u), str(v),
                        "--q0", *READY, "--steps", "24", "--out", out], capture_output=True, text=True,
                       env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert r.returncode == 0, r.stdout + r.stderr
    s = json.loads((out / "summary.json").read_text())
    pull = s["plan"]["pull"]
    assert pull["kind"] == "revolute"
    ctrl = d2f._core.ControllerTrajectory.load(out / "plan.d2ftraj")
    got = ctrl.pull
    assert got is not None and got["kind"] == "revolute" and got["q_goal"] == pytest.approx(pull["q_goal"], abs=1e-5)
    # the oven's hinge is horizontal, along the oven's front (within 10 deg of the world's y in the robot's frame)
    assert abs(got["axis"][2]) < np.sin(np.radians(10.0))
    assert np.radians(40.0) < got["q_goal"] < np.radians(100.0)
    # the reference starts at the grasp, and the measured opening there is the start
    T, _, _ = ctrl.pull_reference(0.0)
    np.testing.assert_allclose(T, got["grasp"], atol=1e-12)
