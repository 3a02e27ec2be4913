"""d2f run end to end on the offline default (issue 6): the sim dreamer, grasp selection inside the
pipeline, honest failures, and the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

sim = pytest.importorskip("d2f.sim", reason="the simulator module d2f.sim is not built")

from d2f.tasks import run as run_mod  # noqa: E402
from d2f.tasks.dreamer import SimDreamer  # noqa: E402
from d2f.tasks.grasp_selection import select_grasp  # noqa: E402
from d2f.tasks.run import RunOptions, grasp_window, run_task  # noqa: E402

SMALL = RunOptions(frames=24, num_points=200, steps=24, rollout_fps=4.0)


def test_bread_in_bowl_end_to_end_succeeds(tmp_path):
    s = run_task("bread_in_bowl", 0, tmp_path, SMALL)
    assert s["success"] is True, s["reason"]
    assert s["grasp"]["reason"] == "thumb"  # the dreamed hand's pinch point chose the grasp
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["success"] is True and on_disk["metric"] < 7.5
    for name in ("video.mp4", "flow.npz", "plan.npz", "rollout.mp4"):
        assert (tmp_path / name).stat().st_size > 0
    assert set(s["timings_s"]) >= {"video", "flow", "grasp", "approach", "plan", "execute", "total"}
    assert "segmentation" in s["provenance"]["flow"]["mask"]


def test_the_dream_starts_from_I0_without_the_robot_and_reports_the_thumb():
    world = sim.World.from_scene("open_drawer", 2)
    world.set_visible("robot", False)
    rgb0 = world.render("front").rgb
    v = SimDreamer("open_drawer", 2, frames=12).generate("", rgb0)
    assert v.frames.shape == (12, 480, 640, 3) and v.provenance["first_frame_max_diff_to_I0"] == 0
    assert np.isnan(v.thumb[0]).all() and np.isfinite(v.thumb[1:]).all()
    assert v.provenance["final_joint_position"] > 0.2  # the drawer slid out in the dream
    assert v.depth.shape == (12, 480, 640)


def test_thumb_near_the_handle_selects_the_handle_grasp_else_the_movable_part():
    handle = np.array([0.46, 0.0, 0.155])
    grasps = np.array([[0.60, 0.10, 0.20], handle + [0.004, 0.01, -0.005], [0.55, -0.12, 0.05]])
    thumb = np.vstack([np.full((3, 3), np.nan), np.linspace(handle + [0, 0, 0.3], handle, 6)])
    c = select_grasp(grasps, thumb=thumb, movable_points=grasps[[0]])
    assert c.reason == "thumb" and c.index == 1
    # no thumb: the candidate nearest to the movable part's points
    door = np.array([[0.56, -0.12, 0.06], [0.57, -0.11, 0.07]])
    c = select_grasp(grasps, thumb=None, movable_points=door)
    assert c.reason == "movable_part" and c.index == 2
    # ties on the part go to the candidate the hand passes closest to
    on_part = np.array([[0.5, 0.0, 0.2], [0.5, 0.1, 0.2]])
    far_thumb = np.tile([0.5, 0.12, 0.3], (4, 1))
    c = select_grasp(on_part, thumb=far_thumb, movable_points=on_part, tie_m=0.005)
    assert c.reason == "movable_part" and c.index == 1


def test_grasp_window_ends_when_the_hand_lets_go():
    T, n = 20, 10
    pts = np.zeros((T, n, 3)) + np.linspace(0, 0.02, n)[None, :, None]
    thumb = np.zeros((T, 3))
    pts[5:12] += np.linspace(0, 0.1, 7)[:, None, None] * [1, 0, 0]
    pts[12:] = pts[11]
    thumb[5:12] = np.linspace(0, 0.1, 7)[:, None] * [1, 0, 0]
    thumb[12:] = thumb[11] + np.linspace(0.01, 0.2, 8)[:, None] * [0, 0, 1]  # the hand backs off
    start, end = grasp_window(pts, np.ones((T, n), bool), thumb, 5)
    assert start == 5 and 12 <= end <= 16


def test_a_flow_without_visible_points_fails_honestly(tmp_path, monkeypatch):
    real = run_mod._flow_stages

    def hide_everything(*a, **k):
        stages, fopts, mask = real(*a, **k)
        fopts.outlier_min_m = None

        class Blind:
            name = "blind"

            def track(self, frames, queries, progress=False):
                T = len(frames)
                return np.repeat(queries[None], T, axis=0), np.zeros((T, len(queries)), bool)
        stages.tracker = Blind()
        return stages, fopts, mask

    monkeypatch.setattr(run_mod, "_flow_stages", hide_everything)
    s = run_task("bread_in_bowl", 1, tmp_path, SMALL)
    assert s["success"] is False and s["stage"] == "flow" and "visible" in s["reason"]
    assert json.loads((tmp_path / "summary.json").read_text())["success"] is False


def test_an_unreachable_grasp_fails_honestly(tmp_path, monkeypatch):
    from d2f.tasks import execute

    def no_ik(self, pose, seed):
        raise execute.IkFailure("no IK solution (test)")

    monkeypatch.setattr(execute.Driver, "ik", no_ik)
    s = run_task("bread_in_bowl", 1, None, SMALL)
    assert s["success"] is False and s["stage"] == "approach" and "unreachable" in s["reason"]


def test_a_lost_grasp_fails_honestly(monkeypatch):
    import d2f.sim as dsim

    real_close = dsim.World.gripper_close

    def weak_close(self, force=40.0, duration=0.6):
        r = real_close(self, force, duration)
        self.gripper_open(0.08, 0.2)  # the fingers let go at once
        return r

    monkeypatch.setattr(dsim.World, "gripper_close", weak_close)
    s = run_task("bread_in_bowl", 1, None, SMALL)
    assert s["success"] is False and s["stage"] == "execute"
    assert "lost the grasp" in s["reason"] or "task not achieved" in s["reason"]


def test_misuse_raises():
    with pytest.raises(ValueError, match="unknown task"):
        run_task("fly", 0)
    with pytest.raises(ValueError, match="--video"):
        run_task("bread_in_bowl", 0, options=RunOptions(generator="file"))


def test_cli_run_and_eval(tmp_path, capsys):
    from d2f.cli import main

    rc = main(["eval", "--task", "bread_in_bowl", "--trials", "1", "--seed", "0", "--frames", "24", "--num-points", "200",
               "--steps", "24", "--out", str(tmp_path / "ev"), "--quiet"])
    out = capsys.readouterr().out
    assert rc == 0 and "| Bread in Bowl | 1/1 |" in out
    assert (tmp_path / "ev" / "table.md").is_file() and (tmp_path / "ev" / "trials" / "0" / "summary.json").is_file()
    assert main(["run", "--task", "bread_in_bowl", "--video-generator", "file", "--out", str(tmp_path / "r")]) == 2


def test_open_drawer_end_to_end_grasps_the_handle_by_the_thumb(tmp_path):
    from d2f.tasks.specs import handle_position, task_spec

    s = run_task("open_drawer", 2, None, RunOptions(frames=32, num_points=200, steps=24, rollout_fps=0))
    assert s["success"] is True, s["reason"]
    assert s["grasp"]["reason"] == "thumb" and s["grasp"]["distance_m"] <= 0.02
    world = sim.World.from_scene("open_drawer", 2)
    spec = task_spec("open_drawer")
    bar = np.asarray(world.link_pose("cabinet", "drawer")) @ np.r_[handle_position(spec, sim.scene_path("open_drawer")), 1.0]
    assert np.linalg.norm(np.asarray(s["grasp"]["pose"])[:3, 3] - bar[:3]) < 0.03  # on the handle bar


def test_without_a_thumb_the_pipeline_grasps_the_movable_part(monkeypatch):
    from d2f.tasks import dreamer

    real = dreamer.SimDreamer.generate

    def no_hand_seen(self, *a, **k):
        v = real(self, *a, **k)
        v.thumb = None  # as if the hand detector found nothing
        return v

    monkeypatch.setattr(dreamer.SimDreamer, "generate", no_hand_seen)
    s = run_task("open_oven", 0, None, RunOptions(frames=32, num_points=300, steps=24, rollout_fps=0))
    assert s["grasp"]["reason"] == "movable_part" and s["grasp"]["distance_m"] <= 0.02
    world = sim.World.from_scene("open_oven", 0)
    world.set_visible("robot", False)
    cam = world.camera("front")
    view = world.render(cam)
    pts, uv = sim.backproject(view.depth, cam, 2)
    door = pts[view.seg[uv[:, 1], uv[:, 0]] == world.segmentation_id("oven", "door")]
    g = np.asarray(s["grasp"]["pose"])[:3, 3]
    assert np.linalg.norm(door - g, axis=1).min() < 0.02  # on the door, not the oven's body
