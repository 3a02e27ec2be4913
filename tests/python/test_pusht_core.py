"""Push-T foundation (issue 7): particles, contact-making pushes, dynamics, planner, data, episodes."""

from __future__ import annotations

import numpy as np
import pytest

import d2f.sim
from d2f import cloud, pusht
from d2f.pusht.dynamics import HeuristicModel, PoseModel, fit_pose2d
from d2f.pusht.eval import _transform, run_episode, scripted_flow
from d2f.pusht.planner import plan_push, subgoal_index
from d2f.pusht.pushes import contact_distance


@pytest.fixture(scope="module")
def shape() -> pusht.TShape:
    return pusht.TShape.from_scene("push_t")


@pytest.fixture(scope="module")
def world() -> d2f.sim.World:
    return d2f.sim.World.from_scene("push_t", seed=3)


def test_particles_one_per_occupied_cube_and_14_features(world, shape):
    p = pusht.observe_particles(world, shape, seed=5)
    fused = d2f.sim.fused_point_cloud(world, stride=2, segmentation=True)
    inside = fused["points"][cloud.crop_box(fused["points"], shape.platform_lower, shape.platform_upper)]
    cubes = {tuple(k) for k in np.floor(inside / 0.015).astype(int)}
    kept = {tuple(k) for k in np.floor(p.xyz / 0.015).astype(int)}
    assert len(kept) == len(p) == len(cubes) and kept == cubes  # one particle in every occupied cube
    assert (p.xyz >= shape.platform_lower).all() and (p.xyz <= shape.platform_upper).all()
    assert 100 < p.object.sum() < len(p)  # the T and the board both present
    np.testing.assert_allclose(np.linalg.norm(p.normals, axis=1), 1.0, atol=1e-9)
    assert (p.rgb >= 0).all() and (p.rgb <= 1).all()
    push = pusht.Push(0.4, 0.1, 0.6, 0.8, 0.05)
    f = p.features(push)
    assert f.shape == (len(p), 14) and f.dtype == np.float32 and len(pusht.FEATURES) == 14
    np.testing.assert_allclose(f[:, 0:3], p.xyz, atol=1e-6)
    np.testing.assert_allclose(f[:, 3:6], p.rgb, atol=1e-6)
    np.testing.assert_allclose(f[:, 6:9], p.normals, atol=1e-6)
    np.testing.assert_allclose(f[:, 9:14], np.broadcast_to(push.as_array(), (len(p), 5)), atol=1e-6)
    # the red-and-cream T reads redder than the wooden board on average
    assert p.rgb[p.object, 0].mean() - p.rgb[p.object, 2].mean() > 0.2 or p.rgb[p.object].mean() > 0.5
    again = pusht.observe_particles(world, shape, seed=5)
    np.testing.assert_array_equal(again.xyz, p.xyz)
    with pytest.raises(ValueError, match="5 values"):
        p.features([1, 2, 3])


def test_sampled_pushes_all_make_contact(world, shape):
    pose = pusht.pose2d(world.body_pose("tblock"))
    P = pusht.sample_pushes(shape, pose, 200, seed=1)
    assert P.shape == (200, 5)
    np.testing.assert_allclose(np.linalg.norm(P[:, 2:4], axis=1), 1.0)
    start_gap = shape.distance(pose, P[:, :2])
    assert (start_gap > shape.pusher_radius).all()  # starts outside the footprint
    contact = contact_distance(shape, pose, P)
    assert np.isfinite(contact).all() and (P[:, 4] > contact).all()  # the line crosses it, pushed past contact
    # different points and directions
    assert np.ptp(np.arctan2(P[:, 3], P[:, 2])) > 5.0 and np.ptp(P[:, 0]) > 0.15
    np.testing.assert_array_equal(P, pusht.sample_pushes(shape, pose, 200, seed=1))
    # executed in Bullet, each push moves the T
    state = world.save_state()
    try:
        for push in P[:6]:
            world.restore_state(state)
            res = pusht.Push.from_array(push).execute(world)
            assert res.status == d2f.sim.ActionStatus.completed
            d = pusht.pose2d(world.body_pose("tblock")) - pose
            assert np.hypot(d[0], d[1]) > 1e-3 or abs(d[2]) > 0.01
    finally:
        world.restore_state(state)


def test_heuristic_exact_for_pure_translation(shape):
    body = shape.surface_points(0.01)
    pose = np.array([0.55, 0.0, 0.0])
    xyz = _transform(pusht.pose_from_2d(pose), body)
    m = HeuristicModel(radius=0.012)
    start_x = xyz[:, 0].min() - 0.03  # 3 cm behind the stem's end, on its axis
    push = np.array([start_x, 0.0, 1.0, 0.0, 0.10])
    pred = m.predict(xyz, push)
    contact = 0.03 - 0.012
    np.testing.assert_allclose(pred, xyz + [0.10 - contact, 0, 0], atol=1e-12)
    # a push that misses moves nothing; batches agree with single predictions
    miss = np.array([start_x, 0.3, 1.0, 0.0, 0.10])
    np.testing.assert_array_equal(m.predict(xyz, miss), xyz)
    both = m.predict_batch(xyz, np.stack([push, miss]))
    np.testing.assert_allclose(both[0], pred)
    # Bullet on this symmetric push: a near-pure translation, ~6 mm further than the pusher's travel
    # after contact (the block slides on after the pusher at 0.15 m/s stops), which the heuristic omits
    xyz = np.r_[xyz, [[0.40, 0.0, 0.03]]]  # the stem's end face
    pred = m.predict(xyz, push)
    w = d2f.sim.World.from_scene("push_t", seed=0)
    w.set_body_pose("tblock", pusht.pose_from_2d(pose, 0.02))
    T0 = np.asarray(w.body_pose("tblock"))
    pusht.Push.from_array(push).execute(w)
    true = _transform(np.asarray(w.body_pose("tblock")) @ np.linalg.inv(T0), xyz)
    err = true - pred
    assert np.abs(err[:, 1]).max() < 1e-3 and 0.0 < err[:, 0].min() and err[:, 0].max() < 0.01


def test_pose_model_trains_and_round_trips(tmp_path):
    rng = np.random.default_rng(0)
    before = np.c_[rng.uniform(0.45, 0.65, (64, 2)), rng.uniform(-np.pi, np.pi, 64)]
    pushes = np.c_[before[:, :2] - 0.05, np.ones((64, 1)) / np.sqrt(2), np.ones((64, 1)) / np.sqrt(2),
                   rng.uniform(0.03, 0.08, 64)]
    after = before + np.c_[0.5 * pushes[:, 4:5] * pushes[:, 2:4], 2.0 * pushes[:, 4]]
    m = PoseModel.train_on(before, after, pushes, epochs=150, hidden=32, layers=2, seed=0)
    assert m.losses[-1] < 0.5 * m.losses[0]
    body = np.c_[rng.uniform(-0.05, 0.05, (20, 2)), np.full(20, 0.03)]
    xyz = _transform(pusht.pose_from_2d(before[0]), body)
    pred = m.track(body).predict(xyz, pushes[0])
    np.testing.assert_allclose(fit_pose2d(body, xyz), before[0], atol=1e-9)
    m.save(tmp_path / "pose.pt")
    again = PoseModel.load(tmp_path / "pose.pt").track(body)
    np.testing.assert_allclose(again.predict(xyz, pushes[0]), pred, atol=1e-6)
    with pytest.raises(FileNotFoundError, match="d2f pusht train"):
        PoseModel.load(tmp_path / "missing.pt")
    with pytest.raises(ValueError, match="track"):
        PoseModel.load(tmp_path / "pose.pt").predict(xyz, pushes[0])


def test_subgoal_is_t_star_plus_L_capped_at_t_end(shape):
    assert subgoal_index(5, 59) == 25 and subgoal_index(50, 59) == 59 and subgoal_index(59, 59) == 59
    assert subgoal_index(3, 59, lookahead=0) == 3
    with pytest.raises(ValueError):
        subgoal_index(60, 59)
    # on a straight 10 cm slide along +x, the current points sit at frame 12 -> subgoal 32
    body = shape.surface_points(0.015)
    flow, vis = scripted_flow(body, [0.50, 0.0, 0.0], [0.60, 0.0, 0.0], frames=60)
    step = plan_push(HeuristicModel(), flow[12], flow, vis, shape, body_points=body, r=64, seed=0)
    assert (step.t_star, step.subgoal) == (12, 32)
    assert step.push.dir_x > 0.8 and step.cost == step.costs.min() and len(step.costs) == 64


def test_collect_tracks_particles_by_sim_pose(tmp_path):
    from d2f.pusht.data import collect_transitions, load_transitions, save_transitions

    d = collect_transitions(3, seed=2, pushes_per_episode=2)
    assert d["push"].shape == (3, 5) and len(d["offsets"]) == 4 and d["offsets"][-1] == len(d["feats"])
    for i in range(3):
        rows = slice(d["offsets"][i], d["offsets"][i + 1])
        xyz, after, obj = d["feats"][rows, :3], d["xyz_after"][rows], d["is_object"][rows]
        np.testing.assert_array_equal(after[~obj], xyz[~obj])  # the board does not move
        T = pusht.pose_from_2d(d["pose_after"][i]) @ np.linalg.inv(pusht.pose_from_2d(d["pose_before"][i]))
        np.testing.assert_allclose(after[obj], _transform(T, xyz[obj].astype(float)), atol=2e-5)
    from d2f.pusht.eval import prediction_error

    e = prediction_error(HeuristicModel(), d)
    assert e["transitions"] == 3 and 0 <= e["mean"] and e["no_motion"] > 0
    save_transitions(tmp_path / "t.npz", d, {"seed": 2, "command": "test"})
    back, meta = load_transitions(tmp_path / "t.npz")
    assert meta["seed"] == 2 and meta["command"] == "test"
    np.testing.assert_array_equal(back["xyz_after"], d["xyz_after"])


def test_episode_and_cli(tmp_path, capsys):
    r = run_episode(HeuristicModel(), 0, 0, r=32, max_pushes=3, observation="sim-state", flow="scripted-sim-state",
                    oracle=True)
    assert r["observation"] == "sim-state" and r["flow"] == "scripted-sim-state"
    assert 1 <= r["pushes"] <= 3 and isinstance(r["success"], bool)
    assert r["perception"]["oracle"] is True and r["stop"] in ("push limit", "success (oracle)")
    with pytest.raises(ValueError, match="needs the oracle"):  # the simulator's pose is the oracle's
        run_episode(HeuristicModel(), 0, 0, observation="sim-state", flow="scripted-sim-state")
    from d2f.cli import main

    assert main(["pusht", "eval", "--dynamics", "heuristic", "--trials", "1", "--r", "16", "--max-pushes", "2",
                 "--observation", "sim-state", "--flow", "scripted-sim-state", "--oracle", "--quiet",
                 "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "perception: ORACLE" in out and "sim-state (oracle)" in out and "scripted-sim-state (scripted)" in out
    assert "| heuristic |" in out
    assert (tmp_path / "table.md").is_file() and (tmp_path / "results.json").is_file()
    assert main(["pusht", "eval", "--dynamics", "heuristic", "--trials", "1", "--observation", "sim-state",
                 "--out", str(tmp_path)]) == 2
    assert "needs --oracle" in capsys.readouterr().err


def test_particle_model_loss_falls_and_predicts_tracked_points(tmp_path, world):
    from d2f.pusht.data import collect_transitions
    from d2f.pusht.particle_model import ParticleModel

    d = collect_transitions(2, seed=4, pushes_per_episode=2)
    m = ParticleModel.train_on(d, epochs=6, width=16, blocks=1, k=8, batch=1, lr=5e-3, seed=0)
    assert m.losses[-1] < m.losses[0]
    p = pusht.observe_particles(world, seed=0)
    xyz = p.xyz[p.object]
    with pytest.raises(ValueError, match="observe"):
        m.predict(xyz, d["push"][0])
    pushes = pusht.sample_pushes(pusht.TShape.from_scene(), pusht.pose2d(world.body_pose("tblock")), 5, seed=0)
    out = m.observe(p).predict_batch(xyz, pushes)
    assert out.shape == (5, len(xyz), 3) and np.isfinite(out).all()
    m.save(tmp_path / "particle.pt")
    again = ParticleModel.load(tmp_path / "particle.pt").observe(p)
    np.testing.assert_allclose(again.predict_batch(xyz, pushes), out, atol=1e-6)


def test_rendered_observation_registers_the_t(shape):
    from d2f.pusht.observe import estimate_pose, t_points

    for seed in (0, 3, 7):
        w = d2f.sim.World.from_scene("push_t", seed=seed)
        est = estimate_pose(t_points(w, shape), shape)
        true = pusht.pose2d(w.body_pose("tblock"))
        assert np.hypot(*(est[:2] - true[:2])) < 0.004
        assert abs((est[2] - true[2] + np.pi) % (2 * np.pi) - np.pi) < np.radians(1.5)
    r = run_episode(HeuristicModel(), 0, 0, r=16, max_pushes=2, observation="rendered", flow="scripted-sim-state")
    assert r["observation"] == "rendered" and 1 <= r["pushes"] <= 2
    with pytest.raises(ValueError, match="observation"):
        run_episode(HeuristicModel(), 0, 0, observation="oracle")
