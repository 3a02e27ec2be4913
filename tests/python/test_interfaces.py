"""The intermediate representations compared in the paper (issue 16): the AVDC and RIGVID baselines'
rigid transforms against ground truth, their RANSAC, their playback, their failure diagnosis; the
--interface flag; table.json's "interface"; the Open Oven door that stays where it is left."""

from __future__ import annotations

import json

import numpy as np
import pytest

import d2f
from d2f.plan.synthetic import rigid_flow
from d2f.plan.transforms import diagnose, fit_rigid, plan_playback, rigid_transforms


@pytest.fixture(scope="module")
def robot():
    return d2f.RobotModel.from_urdf(d2f.robots.path("franka_panda"), "panda_link0", "panda_grasptarget")


def _true_motion(robot, q):
    """The held object's motion from frame 0: T_t = fk(q_t) · fk(q_0)⁻¹ (points fixed in the TCP frame)."""
    inv0 = np.linalg.inv(robot.fk(q[0]))
    return np.stack([robot.fk(qt) @ inv0 for qt in q])


def _point_error(T_est, T_true, p0):
    """Mean distance [m] between the frame-0 points moved by the estimate and by the truth."""
    a = p0 @ T_est[:3, :3].T + T_est[:3, 3]
    b = p0 @ T_true[:3, :3].T + T_true[:3, 3]
    return float(np.linalg.norm(a - b, axis=1).mean())


def _angle_deg(R):
    return float(np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1.0, 1.0))))


def test_rigvid_recovers_the_true_transforms(robot):
    from d2f.plan.rigvid import rigvid_transforms

    f = rigid_flow(robot, frames=30, n=120, hidden=0.3, seed=1)
    track = rigvid_transforms(f.points, f.visible)
    assert track.ok.all()
    np.testing.assert_allclose(track.poses, _true_motion(robot, f.q), atol=1e-9)
    assert (track.support == track.visible).all()  # noiseless: every visible point an inlier
    d = diagnose(track)
    assert d["causes"] == [] and d["noise_m"] < 1e-3


def test_ransac_rejects_injected_outliers(robot):
    f = rigid_flow(robot, frames=20, n=150, hidden=0.2, seed=2)
    rng = np.random.default_rng(0)
    pts, vis = f.points.copy(), f.visible.copy()
    bad = rng.random(vis.shape) < 0.35
    bad[0] = False
    t_bad, i_bad = np.nonzero(bad)
    true_pos = np.einsum("kij,kj->ki", _true_motion(robot, f.q)[t_bad, :3, :3], f.points[0, i_bad]) \
        + _true_motion(robot, f.q)[t_bad, :3, 3]
    away = rng.normal(size=(bad.sum(), 3)) + [2.0, 0.0, 0.0]  # mostly one way: a least-squares fit is pulled along
    pts[bad] = true_pos + away / np.linalg.norm(away, axis=1, keepdims=True) * rng.uniform(0.03, 0.2, (bad.sum(), 1))
    vis |= bad  # 35 % of the entries 3 to 20 cm from where the object takes them
    track = rigid_transforms(pts, vis, seed=0)
    true = _true_motion(robot, f.q)
    np.testing.assert_allclose(track.poses, true, atol=1e-8)
    # without RANSAC (one least-squares fit on all points) the same data is far off
    m = vis[0] & vis[-1]
    T_ls = fit_rigid(pts[0, m], pts[-1, m], threshold_m=10.0, iterations=1)[0]
    assert _point_error(T_ls, true[-1], f.points[0]) > 0.01
    assert track.support[1:].max() <= (vis & ~bad)[1:].sum(axis=1).max()


def test_avdc_recovers_a_rendered_motion():
    """Dense optical flow (DIS) on rendered frames of a textured box moving 10 cm and turning 30°, with
    its depth video: the transforms move the box's frame-0 points to within 1 cm of where the true
    motion takes them (mean), every frame, and the final rotation's magnitude within 3° (measured: 2°)."""
    from d2f.flow.synthetic import box_scene
    from d2f.plan.avdc import avdc_transforms

    s = box_scene(num_frames=16, width=320, height=240, rotation_deg=30.0, translation=(0.10, -0.03, 0.06))
    track = avdc_transforms(s.frames, s.depth0, s.camera, s.mask0(), s.depth_video)
    Trc = s.camera.T_robot_cam
    P = s.quads[1].poses
    true = np.stack([Trc @ P[t] @ np.linalg.inv(P[0]) @ np.linalg.inv(Trc) for t in range(len(P))])
    assert track.ok.all() and track.info["dense_points"] > 300
    errs = [_point_error(track.poses[t], true[t], track.points0) for t in range(len(P))]
    assert max(errs) < 0.01, errs
    assert abs(_angle_deg(track.poses[-1][:3, :3]) - 30.0) < 3.0


def test_playback_plays_the_transforms_with_the_grasped_object(robot):
    f = rigid_flow(robot, frames=24, n=80, hidden=0.0, amplitude=0.2, seed=3)
    true = _true_motion(robot, f.q)
    p = plan_playback(robot, f.q[0], true, np.ones(len(true), bool),
                      joint_plan={"velocity_scale": 0.5, "acceleration_scale": 0.5})
    assert p.success, p.message
    np.testing.assert_allclose(p.optimisation["tcp_poses"], np.stack([robot.fk(q) for q in f.q[1:]]), atol=1e-9)
    end = robot.fk(p.waypoints[-1])
    assert np.linalg.norm(end[:3, 3] - robot.fk(f.q[-1])[:3, 3]) < 0.005
    with pytest.raises(ValueError, match="nothing to play back"):
        plan_playback(robot, f.q[0], true, np.r_[True, np.zeros(len(true) - 1, bool)])


def test_diagnosis_names_few_points_noise_and_deformation(robot):
    f = rigid_flow(robot, frames=20, n=100, hidden=0.0, seed=4)
    few = f.visible.copy()
    few[8:, 5:] = False  # five points left from frame 8
    assert "few visible points" in diagnose(rigid_transforms(f.points, few))["causes"]
    noisy = f.points.copy()
    noisy[10] += [0.05, 0.0, 0.0]  # every point of one frame jumps 5 cm
    assert diagnose(rigid_transforms(noisy, f.visible))["causes"] == ["noisy transforms"]
    rng = np.random.default_rng(1)
    bent = f.points + np.linspace(0, 1, 20)[:, None, None] * rng.normal(0, 0.03, (1, 100, 3))  # each point its own way
    assert "deformation" in diagnose(rigid_transforms(bent, f.visible))["causes"]


@pytest.mark.parametrize("argv", [["run", "--task", "open_oven", "--interface", "gmflow", "--out", "x"],
                                  ["eval", "--task", "open_oven", "--interface", "flow", "pose", "--out", "x"]])
def test_bad_interface_exits_2(argv, capsys):
    from d2f import cli

    try:
        code = cli.main(argv)
    except SystemExit as e:
        code = e.code
    assert code == 2
    assert "--interface" in capsys.readouterr().err


def test_table_json_carries_the_interface(tmp_path, monkeypatch):
    import d2f.tasks.eval as ev

    def fake_run(task, seed, out, options):
        ok = options.interface == "flow" or seed % 2 == 0
        return {"task": task, "title": "Open Oven", "seed": seed, "success": ok, "metric": 70.0 if ok else 20.0,
                "metric_name": "door angle [deg]", "stage": None if ok else "execute",
                "reason": None if ok else "task not achieved",
                "provenance": {} if options.interface == "flow" else {"interface": {"cause": "insufficient motion"}}}

    monkeypatch.setattr(ev, "run_task", fake_run)
    table = ev.evaluate_interfaces(["open_oven"], ["avdc", "flow"], 2, 0, tmp_path, progress=False)
    rows = json.loads((tmp_path / "table.json").read_text())
    assert [(r["task"], r["interface"], r["successes"]) for r in rows] == [("open_oven", "avdc", 1), ("open_oven", "flow", 2)]
    assert rows[0]["failure_causes"] == {"execute: insufficient motion": 1}
    assert "| Open Oven | 1/2 | 2/2 |" in table and "execute: insufficient motion 1" in table
    assert (tmp_path / "avdc" / "trials" / "1" / "summary.json").exists() is False  # the fake writes no summary
    assert json.loads((tmp_path / "flow" / "table.json").read_text())[0]["interface"] == "flow"


@pytest.mark.parametrize("deg", [30.0, 70.0])
def test_oven_door_stays_where_it_is_left(deg):
    """scenes/open_oven.yaml: the door's spring balances its weight and the hinge's friction (a
    bounded-impulse joint motor, Coulomb friction as Bullet's multibody does it) holds the rest, as a
    toaster oven's door does: set to 30° or 70° and let go, it stays within 2° for 2 s."""
    import d2f.sim

    world = d2f.sim.World.from_scene(d2f.sim.scene_path("open_oven"), 0)
    j = list(world.joint_names("oven")).index("door")
    q = np.asarray(world.joint_positions("oven")).copy()
    q[j] = np.radians(deg)
    world.set_joint_positions("oven", q)
    world.step(int(round(2.0 / world.timestep)))
    assert abs(np.degrees(world.joint_positions("oven")[j]) - deg) < 2.0
    world.set_joint_positions("oven", np.zeros_like(q))  # and closed it stays closed
    world.step(int(round(1.0 / world.timestep)))
    assert abs(np.degrees(world.joint_positions("oven")[j])) < 1.0


def test_oven_dream_leaves_the_door_open():
    """The sim dreamer pulls the door to 72° and lets go; the spring-balanced door stays open. The
    released hand is only drawn: posed kinematically in the physics it shoved the door it had let go of
    shut again (to 3°), so the dream's last frames showed the oven closing."""
    from d2f.tasks.dreamer import SimDreamer

    v = SimDreamer("open_oven", 0, frames=20).generate("")
    assert np.degrees(v.provenance["final_joint_position"]) > 65.0


def test_flow_interface_opens_the_oven_about_its_joint_model():
    """``d2f run --task open_oven`` (flow interface) pulls the door compliantly about its joint model,
    fitted to the flow, re-observes it and finishes the opening (a second pull or a push) past where the
    task camera's tracks end (about 40°) and where one grasp's arm stops (35-65°). Not one seed's
    success (a verdict at the 60° line can turn on the solver's last digits): the mean opening of two
    development seeds, measured 64.4° and 77.3° (seeds 1001, 1003), must pass 55° — the raw flow's
    pipeline gave 11–18° on every block, the rigid plan of the model 69.5° and 36.5° on these two."""
    from d2f.tasks.run import RunOptions, run_task

    got = [run_task("open_oven", seed, None, RunOptions(interface="flow", write_artifacts=False, rollout_fps=0))
           for seed in (1001, 1003)]
    arts = [s["provenance"].get("articulation") for s in got]
    assert all(a is not None and a["followed"] and a["kind"] == "revolute" and 40.0 <= a["final_deg"] <= 95.0
               for a in arts), arts
    assert all("pull" in (s.get("execution") or {}) for s in got), [s.get("execution") for s in got]
    assert np.mean([s["metric"] for s in got]) >= 55.0, [(s["metric"], s["reason"]) for s in got]


def test_a_dream_turning_the_door_about_the_wrong_axis_is_refused():
    """The paper's Wan/Kling failure ("revolving around the wrong axis"): the sim dreamer's wrong_axis
    dream is refused by the flow's joint_axis health check: a turn about the first half's axis leaves
    the second half off by 1.9 mm per degree turned on seed 1000 (wrong_axis dreams 0.74–1.94 on seeds
    1000–1019, clean dreams 0–0.35 on 1000–1029; the check rejects beyond 0.5)."""
    from d2f.tasks.run import RunOptions, run_task

    s = run_task("open_oven", 1000, None, RunOptions(write_artifacts=False, rollout_fps=0, dream_failure="wrong_axis"))
    assert s["success"] is False and s["stage"] == "flow" and "joint_axis" in s["reason"], s["reason"]
    check = s["provenance"]["flow_health"]["checks"]["joint_axis"]
    assert check["severity"] == "reject" and check["value"] > 1.0 and check["threshold"] == 0.5, check
