"""d2f run end to end on the offline default (issue 6): the sim dreamer, grasp selection inside the
pipeline, honest failures, and the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

sim = pytest.importorskip("d2f.sim", reason="the simulator module d2f.sim is not built")

from d2f.tasks.dreamer import SimDreamer  # noqa: E402
from d2f.tasks.grasp_selection import select_grasp  # noqa: E402
from d2f.tasks.run import RunOptions, grasp_window, run_task  # noqa: E402

SMALL = RunOptions(frames=24, num_points=200, steps=24, rollout_fps=4.0)

# Success is claimed k of n over seeds, never for one seed: whether a marginal grasp holds can turn on a
# solver's last digits, so one seed's verdict may differ between machines (issue 30). The seeds are the
# first of the development range 1000-1999 (the reported tables use 0-9), fixed before looking at their
# outcomes; k and n come from the rates measured at the sizes each test runs.
DEV_SEEDS = (1000, 1001, 1002)


def k_of_n(summaries: list, k: int) -> None:
    """At least k of the runs succeeded; the message lists every run's seed, stage and reason."""
    ok = sum(s["success"] is True for s in summaries)
    assert ok >= k, f"{ok} of {len(summaries)} succeeded, expected at least {k}: " + "; ".join(
        f"seed {s['seed']}: {s['stage']}: {s['reason']}" for s in summaries if s["success"] is not True)


def test_bread_in_bowl_end_to_end_without_oracle_perception(tmp_path):
    # one run at the smoke sizes for the surface: named perception, every stage run, the artefacts and the
    # summary on disk. Not its success: at 24/200/24 the measured rate is 6/10 (seeds 1000-1009; the full
    # sizes give 10/10) — test_cli_run_and_eval claims success k of n at the run's own sizes
    s = run_task("bread_in_bowl", 0, tmp_path, SMALL)
    per = s["perception"]
    assert per["oracle"] is False and "click" in per["click"] and "depth-region" in per["localizer"]
    assert s["executed"] is True, (s["stage"], s["reason"])  # it got as far as following the flow
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["perception"]["oracle"] is False
    assert (on_disk["success"], on_disk["metric"]) == (s["success"], s["metric"])
    assert on_disk["success"] == (on_disk["stage"] is None)  # a verdict, either way, with its stage
    assert 0.0 <= on_disk["metric"] < 100.0  # [cm] from the bowl's axis: the bread is still on the table
    for name in ("video.mp4", "flow.npz", "flow_3d.png", "grasps.json", "plan.npz", "plan.png", "rollout.mp4"):
        assert (tmp_path / name).stat().st_size > 0
    assert {k: Path(v).name for k, v in s["artifacts"].items() if k in ("flow", "flow_health", "flow_plot", "plan", "plan_plot")} == {
        "flow": "flow.npz", "flow_health": "flow.health.json", "flow_plot": "flow_3d.png", "plan": "plan.npz",
        "plan_plot": "plan.png"}
    assert set(s["timings_s"]) >= {"observe", "video", "flow", "grasp", "approach", "plan", "execute", "total"}
    # the simulator's truth went to the user's click, the dreamer and the judge only
    assert set(s["provenance"]["oracle_reads"]) <= {"user", "dreamer", "judge"}


ORACLE = RunOptions(rollout_fps=0, oracle=True)


@pytest.fixture(scope="module")
def oracle_runs() -> list:
    # the run's own sizes (40 frames, 600 points, 48 steps): at 24/200/24 the oracle's rate is 7/11
    return [run_task("bread_in_bowl", seed, None, ORACLE) for seed in DEV_SEEDS]


def test_oracle_perception_is_a_named_upper_bound(oracle_runs):
    # each run names its perception (labels: no margin needed); success 2 of 3: the oracle's measured rate
    # at these sizes is 9/10 on seeds 1000-1009 (seed 1004 and the reported seed 0 lose the bread while
    # following the flow — the outcome that turned on the solver's last digits), so one seed may flip
    # on another machine; two of three flipping at that rate is about 3 %
    for s in oracle_runs:
        assert s["perception"]["oracle"] is True and s["grasp"]["reason"] == "thumb"  # the dreamer's pinch point
        assert "oracle" in s["provenance"]["oracle_reads"]
    k_of_n(oracle_runs, 2)


def _comparable(s: dict) -> dict:
    """A summary without its wall-clock times (everything else must repeat bit for bit)."""
    s = json.loads(json.dumps(s))
    s.pop("timings_s")
    s["plan"]["optimisation"].pop("solve_time")
    return s


def test_reruns_are_bit_identical_in_one_process_and_in_another(oracle_runs):
    # issue 30: the same seed and options give the same summary on one machine — the metric and the
    # plan's cost to the last digit, in this process (after other runs) and in a fresh interpreter
    import subprocess
    import sys

    first = _comparable(oracle_runs[0])
    again = run_task("bread_in_bowl", DEV_SEEDS[0], None, ORACLE)
    assert _comparable(again) == first
    code = ("import json, sys; from d2f.tasks.run import RunOptions, run_task; "
            f"json.dump(run_task('bread_in_bowl', {DEV_SEEDS[0]}, None, RunOptions(rollout_fps=0, oracle=True)), sys.stdout)")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    other = _comparable(json.loads(p.stdout))
    assert (other["metric"], other["plan"]["optimisation"]["cost"]) == (first["metric"], first["plan"]["optimisation"]["cost"])
    assert other == first


def test_the_dream_starts_from_I0_and_gives_only_what_a_video_model_gives():
    world = sim.World.from_scene("open_drawer", 2)
    world.set_visible("robot", False)
    view = world.render("front")
    v = SimDreamer("open_drawer", 2, frames=12).generate("", view.rgb)
    assert v.frames.shape == (12, 480, 640, 3) and v.provenance["first_frame_max_diff_to_I0"] == 0
    assert v.thumb is None  # a video model reports no hand
    assert v.provenance["final_joint_position"] > 0.2  # the drawer slid out in the dream
    # the depth is relative: an unknown affine map of the true depth (with noise), not metric
    rel, true = v.depth[0][view.depth > 0].astype(float), np.asarray(view.depth)[view.depth > 0].astype(float)
    A = np.c_[true, np.ones_like(true)]
    (s_, b_), *_ = np.linalg.lstsq(A, rel, rcond=None)
    assert abs(s_ - 1.0) > 0.05 or abs(b_) > 0.02
    assert np.median(np.abs(A @ [s_, b_] - rel)) < 0.02 * s_
    oracle = SimDreamer("open_drawer", 2, frames=12, depth="metric", report_thumb=True).generate("", view.rgb)
    assert np.isnan(oracle.thumb[0]).all() and np.isfinite(oracle.thumb[1:]).all()
    np.testing.assert_allclose(oracle.depth[0], view.depth, atol=1e-6)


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



def test_the_plan_ends_at_the_flows_last_seen_frame():
    # a door turned away from the camera: its last frames show none of its points; planned through,
    # they left the wrist to the optimiser's other costs (an open-oven run flipped it there)
    from d2f.pipeline.plan import followed_share, seen_prefix

    T, n = 12, 5
    pts = np.random.default_rng(0).normal(size=(T, n, 3))
    vis = np.ones((T, n), bool)
    vis[8:] = False
    vis[5] = False  # a gap inside the flow stays (the plan moves smoothly across it)
    p, v = seen_prefix(pts, vis)
    assert p.shape == (8, n, 3) and v.shape == (8, n) and not v[5].any()
    np.testing.assert_array_equal(p, pts[:8])
    p, v = seen_prefix(pts, np.zeros((T, n), bool))
    assert len(p) == 1  # frame 0 alone: the caller's no-visible-point check says why

    class _Plan:
        metadata = {"flow_frames": 6}

    assert followed_share(_Plan(), 8) == 0.75
    _Plan.metadata = {}
    assert followed_share(_Plan(), 8) == 1.0

def test_rigid_inliers_trusts_no_frame_with_too_few_points_or_a_jump():
    # NovaPlan's switch rule: fewer than 6 points, or a rotation of more than 45 degrees in one frame,
    # is not the part's motion (an open-oven flow past 50 degrees: 4 or 5 tracks left, "rotations" of
    # 160-177 degrees, followed by the plan into the door)
    from d2f.pipeline.plan import rigid_inliers

    rng = np.random.default_rng(3)
    T, n = 10, 40
    base = rng.uniform(-0.1, 0.1, size=(n, 3))

    def turned(deg):  # the part turned about z through its centre
        a = np.radians(deg)
        R = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
        return base @ R.T

    pts = np.stack([turned(5.0 * t) for t in range(T)])
    vis = np.ones((T, n), bool)
    out = rigid_inliers(pts, vis)
    np.testing.assert_array_equal(out, vis)  # a part turning 5 degrees a frame keeps every point
    # frame 4: five tracks left, anywhere (a rigid motion fits them all); frame 6: a 120-degree jump
    vis4 = vis.copy()
    vis4[4, 5:] = False
    pts[4, :5] = rng.uniform(-0.1, 0.1, size=(5, 3))
    pts[6] = turned(150.0)
    out = rigid_inliers(pts, vis4)
    assert not out[4].any() and not out[6].any()
    assert out[5].all() and out[7].all()  # the frames around them are the part's again
    # an outlier track (slid onto the hand) is dropped where it leaves the part, the rest kept
    pts2 = np.stack([turned(5.0 * t) for t in range(T)])
    pts2[3:, 0] += 0.05
    out = rigid_inliers(pts2, vis)
    assert not out[3:, 0].any() and out[:, 1:].all()
    # a flow of fewer than 6 points has no trusted frame after the first
    out = rigid_inliers(pts2[:, :5], vis[:, :5])
    assert out[0].all() and not out[1:].any()


def test_a_flow_without_visible_points_fails_honestly(tmp_path, monkeypatch):
    from d2f.flow import motion, track

    def blind(self, frames, queries, progress=False, mask=None):
        T = len(frames)
        return np.repeat(queries[None], T, axis=0), np.zeros((T, len(queries)), bool)

    # whichever tracker runs (the default is the real-video tracker) sees nothing
    monkeypatch.setattr(track.LucasKanade, "track", blind)
    monkeypatch.setattr(motion.MotionTracker, "track", blind)
    s = run_task("bread_in_bowl", 1, tmp_path, SMALL)
    assert s["success"] is False and s["stage"] == "flow" and "visible" in s["reason"]
    assert json.loads((tmp_path / "summary.json").read_text())["success"] is False


def test_an_unreachable_grasp_fails_honestly(tmp_path, monkeypatch):
    import d2f.tasks.run as tr

    real_grasps = tr._grasps

    def far_grasps(*a, **k):  # every candidate 3 m further out: out of the arm's reach (the real IK says so)
        gs, articulated = real_grasps(*a, **k)
        gs.poses = np.array(gs.poses, dtype=np.float64)
        gs.poses[:, 0, 3] += 3.0
        return gs, articulated

    monkeypatch.setattr(tr, "_grasps", far_grasps)
    s = run_task("bread_in_bowl", 1, None, SMALL)
    assert s["success"] is False and s["stage"] == "approach" and "reachable" in s["reason"]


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

    # Bread in Bowl's success, non-oracle, 2 of 3 at the run's own sizes: measured 10/10 on seeds
    # 1000-1009 and 9/10 on 1100-1109 (docs/results.rst), so one seed may flip on another machine; two of three at
    # that rate is under 3 %. d2f eval is the k-of-n instrument: trial k runs seed 1000 + k
    ev = tmp_path / "ev"
    rc = main(["eval", "--task", "bread_in_bowl", "--trials", str(len(DEV_SEEDS)), "--seed", str(DEV_SEEDS[0]),
               "--out", str(ev), "--quiet"])
    out = capsys.readouterr().out
    assert rc == 0 and (ev / "table.md").is_file()
    trials = [json.loads((ev / "trials" / str(k) / "summary.json").read_text()) for k in range(len(DEV_SEEDS))]
    assert [t["seed"] for t in trials] == list(DEV_SEEDS) and not any(t["perception"]["oracle"] for t in trials)
    assert f"| Bread in Bowl | {sum(t['success'] is True for t in trials)}/3 |" in out  # the table counts them
    k_of_n(trials, 2)
    assert main(["run", "--task", "bread_in_bowl", "--video-generator", "file", "--out", str(tmp_path / "r")]) == 2


def test_open_drawer_end_to_end_grasps_the_drawer_without_a_thumb(tmp_path):
    from d2f.tasks.specs import handle_position, task_spec

    # one run, asserting what has margin: the grasp (chosen before any physics: 2.1 cm from the handle
    # against a 7 cm bound) and a drawer pulled open by some of its travel (94 % here; 58-94 % on seeds
    # 1000-1005 at these sizes, the low one a grasp lost while pulling). Not its success: whether the
    # grasp holds to the end can turn on last digits (6/7 at these sizes)
    s = run_task("open_drawer", 2, None, RunOptions(frames=32, num_points=300, steps=24, rollout_fps=0))
    assert s["executed"] is True, (s["stage"], s["reason"])
    assert s["grasp"]["articulated"] is True and s["grasp"]["reason"] in ("thumb", "movable_part")
    assert 10.0 <= s["metric"] <= 100.0, s["reason"]  # [% of its travel]: it moved with the hand
    world = sim.World.from_scene("open_drawer", 2)
    spec = task_spec("open_drawer")
    bar = np.asarray(world.link_pose("cabinet", "drawer")) @ np.r_[handle_position(spec, sim.scene_path("open_drawer")), 1.0]
    assert np.linalg.norm(np.asarray(s["grasp"]["pose"])[:3, 3] - bar[:3]) < 0.07  # on the drawer's front, at its handle


def test_the_movable_part_is_found_from_the_flow_alone():
    """The oven's door from the flow's movable-part filter (paper appendix), against the simulator's
    segmentation of the door (read here by the test only)."""
    from d2f.pipeline.grasp import movable_part_mask
    from d2f.pipeline.flow import LocalizerSpec, make_localizer, perceive_flow
    from d2f.sim.oracle import SimOracle
    from d2f.sim.robot import observe

    world = sim.World.from_scene("open_oven", 0)
    oracle = SimOracle(world)
    obs = observe(world)
    video = SimDreamer("open_oven", 0, frames=32, oracle=oracle).generate("", obs.rgb)
    flow = perceive_flow(obs, video, make_localizer(LocalizerSpec(point=oracle.click("oven")), obs), num_points=400, hand=False)
    part = movable_part_mask(flow, flow.mask)
    with oracle.role("judge"):
        door = oracle.mask("oven", link="door")
        body = oracle.mask("oven") & ~door
    assert (part & door).sum() > 0.8 * part.sum()  # what moves is the door
    assert (part & body).sum() < 0.1 * part.sum()


def test_grasp_plans_ranks_the_grasps_that_can_follow_the_flow_first():
    # d2f run and d2f plan choose their grasp here: an unreachable grasp is passed over, the reachable
    # ones are ranked by how much of the flow their plan follows, and none reachable gives none
    from d2f.pipeline.grasp import GraspSet
    from d2f.pipeline.plan import grasp_plans
    from d2f.pipeline.run import READY_Q, load_robot

    robot = load_robot()
    G = np.asarray(robot.fk(READY_Q))
    G[:3, 3] += [0.1, 0.0, -0.15]  # in front of and below the ready hand
    far = G.copy()
    far[0, 3] += 3.0
    T, n = 8, 12
    body = G[:3, 3] + np.random.default_rng(1).uniform(-0.03, 0.03, size=(n, 3))
    pts = body[None] + np.linspace(0.0, 0.08, T)[:, None, None] * np.array([0.0, 0.0, 1.0])  # lifted 8 cm
    vis = np.ones((T, n), bool)
    k = 3
    gs = GraspSet(poses=np.stack([far, G, G]), widths=np.full(k, 0.05), scores=np.zeros(k), views=["top"] * k,
                  order=[0, 1, 2], reasons=[""] * k)
    jp = {"velocity_scale": 0.3, "acceleration_scale": 0.3}
    choices = grasp_plans(robot, gs, pts, vis, READY_Q, 16, jp)
    assert [c.index for c in choices] == [1, 2]  # the far one has no IK solution, the others keep their order
    best = choices[0]
    assert best.works and best.plan.success and robot.within_limits(best.q_grasp)
    np.testing.assert_allclose(np.asarray(robot.fk(best.q_grasp))[:3, 3], best.pose[:3, 3], atol=1e-3)
    np.testing.assert_allclose(best.pre[:3, 3], best.pose[:3, 3] - 0.10 * best.pose[:3, 2], atol=1e-9)
    assert [c.index for c in grasp_plans(robot, gs, pts, vis, READY_Q, 16, jp, want=1)] == [1]
    gs.poses = np.stack([far, far, far])
    assert grasp_plans(robot, gs, pts, vis, READY_Q, 16, jp) == []
