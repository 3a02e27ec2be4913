"""Push-T on dreamed-video flow (issue 7): the Push-T dream, the flow d2f.flow extracts from it, the
episode that follows it and ``d2f eval --task push_t``."""

from __future__ import annotations

import numpy as np
import pytest

import d2f.sim
from d2f import pusht
from d2f.pusht.dream import PushTDreamer, boundary_points, dreamed_flow
from d2f.pusht.dynamics import HeuristicModel
from d2f.pusht.eval import run_episode

STATE = 3  # a scene seed whose T turns by ~146 deg on its way to the goal


@pytest.fixture(scope="module")
def shape() -> pusht.TShape:
    return pusht.TShape.from_scene("push_t")


@pytest.fixture(scope="module")
def flow():
    return dreamed_flow(STATE)


def test_outline_points_and_outward_normals(shape):
    p, n = boundary_points(shape, spacing=0.005)
    assert len(p) == pytest.approx(0.8 / 0.005, abs=4)  # the T's perimeter: 0.5 + 0.4 - 2 x 0.05 shared
    np.testing.assert_allclose(shape.distance((0, 0, 0), p), 0.0, atol=1e-12)  # on the outline
    assert (shape.distance((0, 0, 0), p + 1e-3 * n) > 0.9e-3).all()  # normals point out
    assert (shape.distance((0, 0, 0), p - 1e-3 * n) == 0).all()


def test_dream_starts_at_I0_and_ends_at_the_goal_image(shape):
    world = d2f.sim.World.from_scene("push_t", STATE)
    world.set_visible("pusher", False)
    view = world.render(world.camera("front"))
    i0 = view.rgb
    dreamer = PushTDreamer(STATE, depth="metric", masks=True)  # the oracle's extras
    video = dreamer.generate("", i0, dreamer.goal_image())
    assert video.frames.shape == (81, 480, 640, 3) and video.depth.shape == (81, 480, 640)
    assert video.provenance["I0_max_diff"] == 0 and video.provenance["goal_image_max_diff"] == 0
    assert video.masks.shape == (81, 480, 640) and video.masks[0].sum() > 1000
    np.testing.assert_array_equal(video.depth[0], view.depth)
    # what a video model gives (the default): frames and a relative depth video, no masks
    plain = PushTDreamer(STATE).generate("", i0)
    assert plain.masks is None and plain.provenance["depth"].startswith("relative")
    np.testing.assert_array_equal(plain.frames, video.frames)
    ok = view.depth > 0
    fit = np.polyfit(view.depth[ok], plain.depth[0][ok], 1)  # an affine map of the true depth, with noise
    assert not np.allclose(fit, [1.0, 0.0], atol=0.05) and np.abs(np.polyval(fit, view.depth[ok]) - plain.depth[0][ok]).mean() < 0.01
    assert np.isnan(video.thumb[0]).all() and np.isfinite(video.thumb[1:75]).all()  # the finger enters at frame 1
    poses = dreamer.poses(pusht.pose2d(world.body_pose("tblock")))
    np.testing.assert_allclose(poses[-1], shape.goal, atol=1e-12)
    steps = np.linalg.norm(np.diff(poses[:75, :2], axis=0), axis=1)
    assert steps.std() < 1e-9  # constant speed


def test_dreamed_flow_follows_the_dreamed_motion(flow, shape):
    """The flow extracted by d2f.flow (T segmented on I0, planar PnP against D0: no simulator truth)
    against the dream's own T poses (which it never reads)."""
    world = d2f.sim.World.from_scene("push_t", STATE)
    T0 = np.asarray(world.body_pose("tblock"))
    poses = PushTDreamer(STATE).poses(pusht.pose2d(T0))
    v0 = flow.visible[0]
    assert v0.sum() >= 200 and flow.visible[-1, v0].mean() > 0.3
    body = (flow.points[0, v0] - T0[:3, 3]) @ T0[:3, :3]
    errs = []
    for t in range(1, len(poses)):
        T = pusht.pose_from_2d(poses[t], T0[2, 3])
        vis = flow.visible[t, v0]
        errs.append(np.linalg.norm(flow.points[t, v0][vis] - (body[vis] @ T[:3, :3].T + T[:3, 3]), axis=1))
    e = np.concatenate(errs)
    assert np.median(e) < 0.002 and np.percentile(e, 90) < 0.004, (np.median(e), np.percentile(e, 90))
    assert flow.provenance["backends"]["track"] == "lucas-kanade"
    assert flow.provenance["backends"]["depth"]["backend"] == "planar-pnp"
    assert flow.provenance["perception"]["oracle"] is False and flow.provenance["part_masks"] == "none"
    assert flow.provenance["backends"]["localize"] == "pusht-rgbd-segment"


def test_episode_on_dreamed_flow(flow):
    r = run_episode(HeuristicModel(), STATE, 0, r=16, max_pushes=2, dreamed=flow)
    assert r["flow"] == "dreamed" and r["observation"] == "rendered" and 1 <= r["pushes"] <= 2
    assert r["perception"]["depth"].startswith("planar-pnp") and r["perception"]["oracle"] is False
    with pytest.raises(ValueError, match="flow"):
        run_episode(HeuristicModel(), STATE, 0, flow="oracle")


def test_eval_task_push_t(tmp_path, capsys):
    from d2f.cli import main

    assert main(["eval", "--task", "push_t", "--dynamics", "heuristic", "--trials", "1", "--r", "8",
                 "--max-pushes", "1", "--quiet", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "observation: rendered; flow: dreamed)" in out and "| heuristic | " in out and "perception: non-oracle" in out
    assert (tmp_path / "flows" / "state_0.npz").is_file() and (tmp_path / "table.md").is_file()
    assert main(["eval", "--task", "push_t", "bread_in_bowl", "--out", str(tmp_path)]) == 2
    assert "on its own" in capsys.readouterr().err
    assert main(["eval", "--task", "bread_in_bowl", "--dynamics", "pose", "--out", str(tmp_path)]) == 2
    assert "push_t only" in capsys.readouterr().err


def test_run_task_push_t_writes_its_artefacts(tmp_path, capsys):
    import json

    from d2f.cli import main

    rc = main(["run", "--task", "push_t", "--seed", "4", "--dynamics", "heuristic", "--r", "8", "--max-pushes", "2",
               "--quiet", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    s = json.loads((tmp_path / "summary.json").read_text())
    assert rc == (0 if s["success"] else 1) and ("SUCCESS" if s["success"] else "FAILURE") in out
    assert s["initial_state"] == 4 and s["flow"] == "dreamed" and 1 <= s["pushes"] <= 2 == s["max_pushes"]
    assert s["perception"]["oracle"] is False and s["stop"] in ("push limit", "estimate within tolerance")
    assert len(s["steps"]) == s["pushes"] and len(s["steps"][0]["push"]) == 5
    assert 0 <= s["steps"][0]["t_star"] <= s["steps"][0]["subgoal"] < s["flow_frames"] == 81
    for name in ("video.mp4", "flow.npz", "rollout.mp4"):
        assert (tmp_path / name).stat().st_size > 0
    # the rollout shows every push at the camera's 30 Hz, not one still per push
    from d2f.flow.inputs import read_video

    rollout, fps = read_video(tmp_path / "rollout.mp4")
    assert fps == 30.0 and len(rollout) > 10 * s["pushes"] + 1
    assert main(["run", "--task", "push_t", "--dynamics", "pose", "heuristic", "--out", str(tmp_path)]) == 2
    assert "one --dynamics" in capsys.readouterr().err
    # the same task from a video file (here the dream as mp4): rigid-mode lifting, no depth video
    again = tmp_path / "from_file"
    main(["run", "--task", "push_t", "--seed", "4", "--dynamics", "heuristic", "--r", "8", "--max-pushes", "1",
          "--video-generator", "file", "--video", str(tmp_path / "video.mp4"), "--quiet", "--out", str(again)])
    assert f"flow from {tmp_path / 'video.mp4'}" in capsys.readouterr().out
    from d2f.flow import ObjectFlow

    f = ObjectFlow.load(again / "flow.npz")
    assert f.provenance["backends"]["depth"]["backend"] == "planar-pnp" and f.visible[0].sum() > 100
    assert main(["run", "--task", "push_t", "--video-generator", "file", "--video", str(tmp_path / "none.mp4"),
                 "--out", str(again)]) == 2
    assert "no video at" in capsys.readouterr().err
