"""d2f.rl (issue 15): the two rewards as the paper's appendix writes them, the reference flow from a
dreamed video through d2f.flow (t* against the true door angle on a scripted opening), the Gymnasium
environment on the Bullet engine for the three embodiments, and the CLI's bad input."""

import json
import subprocess
import sys

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from d2f.rl import EMBODIMENTS, FlowReward, ReferenceFlow, reference_flow, state_reward  # noqa: E402


def _rotating_reference(T=21, n=30, seed=0):
    """Particles on a 0.3 m wide panel rotating about the z axis from 0 to 1 rad."""
    rng = np.random.default_rng(seed)
    p0 = np.c_[np.zeros(n), -rng.uniform(0.02, 0.3, n), rng.uniform(0.0, 0.4, n)]
    angles = np.linspace(0.0, 1.0, T)
    pts = np.stack([p0 @ _rz(a).T for a in angles])
    return pts, angles


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def test_flow_reward_is_the_papers_formula():
    pts, angles = _rotating_reference()
    R = FlowReward(pts)
    assert R.t_end == len(angles) and R.n == pts.shape[1]
    for k in (0, 5, 13, 20):  # t* is 1-based (paper: t ∈ {1 … t_end})
        x = pts[k] + 0.001
        assert R.t_star(x) == k + 1
        ee = x.mean(axis=0) + [0.03, 0.0, 0.04]
        r, parts = R(x, ee)
        assert parts["r_particle"] == pytest.approx(0.75 * (k + 1) / len(angles))
        assert parts["r_ee"] == pytest.approx(0.25 * (1 - np.tanh(10 * 0.05)))
        assert r == pytest.approx(parts["r_particle"] + parts["r_ee"])
    # t_end: the last frame of the motion; frames after it are never matched
    R2 = FlowReward(pts, t_end=11)
    assert R2.t_star(pts[20]) == 11 and R2(pts[20], pts[20].mean(0))[1]["r_particle"] == pytest.approx(0.75)


def test_flow_reward_visibility_and_errors():
    pts, _ = _rotating_reference()
    vis = np.ones(pts.shape[:2], bool)
    vis[0, :5] = False           # invisible at t = 1: dropped
    vis[10:, 5:10] = False       # invisible later: never read
    bad = pts.copy()
    bad[10:, 5:10] = np.nan
    R = FlowReward(bad, vis)
    assert R.n == pts.shape[1] - 5
    assert R.t_star(pts[15, 5:]) == 16
    with pytest.raises(ValueError, match=r"\(T, n, 3\)"):
        FlowReward(pts[0])
    with pytest.raises(ValueError, match="particles of shape"):
        R.t_star(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="t_end"):
        FlowReward(pts, t_end=0)


def test_state_reward_is_the_papers_formula():
    assert state_reward(0.1, 0.0, 0.0) == pytest.approx(0.25 * (1 - np.tanh(1.0)))
    assert state_reward(0.0, 0.5 * np.pi, 0.0) == pytest.approx(0.5)
    assert state_reward(0.0, -2.0 * np.pi, 0.1) == pytest.approx(0.5)  # r_rot clipped at 0.25, |θ|
    assert state_reward(0.5, 0.0, 0.31) == 1.0  # the door open: completion


@pytest.fixture(scope="module")
def reference():
    return reference_flow(0, frames=40, num_points=96)


def test_reference_comes_from_the_dreamed_video(reference, tmp_path):
    assert reference.points.ndim == 3 and reference.points.shape[0] == 40
    assert reference.provenance["dream"]["generator"].startswith("sim")
    assert reference.provenance["flow"]["backends"]  # extracted by d2f.flow, not read from the simulator
    assert reference.visible.all(axis=0).sum() >= 10
    p = reference.save(tmp_path / "ref.npz")
    again = ReferenceFlow.load(p)
    np.testing.assert_array_equal(again.visible, reference.visible)
    assert again.t_end == reference.t_end
    with pytest.raises(ValueError, match="scene 'open_door', not 'open_oven'"):
        ReferenceFlow.load(p, scene="open_oven")


def test_t_star_follows_the_true_door_angle(reference):
    """A scripted opening: the door's hinge set to θ in the environment (another door pose than the
    dream's), the initial particles moved with it; the reference frame t* must show the same angle."""
    from d2f.rl import DoorEnv

    true = np.asarray(reference.provenance["dream"]["hinge_per_frame"])
    env = DoorEnv("franka_panda", "flow", flow=reference)
    for seed in (3, 4):
        env.reset(seed=seed)
        t_prev = 0
        for theta in np.linspace(0.0, 0.9, 10):
            env.core.world.set_joint_positions("door", np.array([theta, 0.0]))
            t = env.flow_reward.t_star(env.particles())
            assert abs(true[t - 1] - theta) < 0.08, (theta, t, true[t - 1])
            assert t >= t_prev  # the further open, the later the frame
            t_prev = t
        r_open, _ = env.compute_reward()
        env.core.world.set_joint_positions("door", np.array([0.0, 0.0]))
        r_closed, _ = env.compute_reward()
        assert r_open > r_closed + 0.3


@pytest.mark.parametrize("name", list(EMBODIMENTS))
def test_env_api(name, reference):
    from gymnasium.utils.env_checker import check_env

    from d2f.rl import DoorEnv

    env = DoorEnv(name, "flow", flow=reference, horizon=20)
    check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=1)
    n = env.core.dof
    assert obs.shape == (2 * n + 22,) and obs.dtype == np.float32
    assert obs[-2] == pytest.approx(0.0, abs=1e-6) and info["is_success"] is False
    ee0 = np.asarray(env.core.ee_pose())[:3, 3]
    for _ in range(20):
        obs, r, term, trunc, info = env.step(np.array([0, 0, 1.0, 0, 0, 0, -1], np.float32))
        assert np.isfinite(r) and not term
    assert trunc  # the horizon
    up = np.asarray(env.core.ee_pose())[2, 3] - ee0[2]
    assert up > 0.1  # the controller moved the end-effector up (20 × 15 mm asked)
    # the same seed, the same door
    a = env.reset(seed=7)[0]
    b = env.reset(seed=7)[0]
    np.testing.assert_array_equal(a, b)
    frame = env.render()
    assert frame.ndim == 3 and frame.dtype == np.uint8


def test_scripted_opening_succeeds_and_pays():
    """The state reward's completion and is_success: a door pushed open by force counts."""
    from d2f.rl import DoorEnv

    env = DoorEnv("franka_panda", "state", horizon=50)
    env.reset(seed=0)
    q_away = np.array([1.2, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])  # the arm turned aside: the opening panel sweeps its start
    env.core.world.set_robot_q(q_away)
    env.core.world.set_robot_targets(q_away)
    env.core.world.set_joint_positions("door", np.array([0.0, 0.5]))  # the handle turned: unlatched
    env.core.world.set_joint_positions("door", np.array([0.35, 0.5]))
    _, r, _, _, info = env.step(np.zeros(7, np.float32))
    assert info["hinge"] > 0.3 and info["is_success"] and r == 1.0


def _d2f(*args):
    return subprocess.run([sys.executable, "-m", "d2f.cli", *args], capture_output=True, text=True)


def test_cli_bad_input(tmp_path):
    oven = tmp_path / "oven.npz"
    np.savez(oven, points=np.zeros((3, 2, 3)), visible=np.ones((3, 2), bool), t_end=3, scene="open_oven", provenance="{}")
    pol = tmp_path / "pol"
    pol.mkdir()
    (pol / "policy.zip").write_bytes(b"")
    (pol / "policy.json").write_text(json.dumps({"embodiment": "franka_panda", "reward": "flow"}))
    cases = [
        (["rl", "train", "--embodiment", "atlas", "--reward", "flow", "--steps", "10", "--out", str(tmp_path / "a")],
         "unknown embodiment 'atlas'"),
        (["rl", "train", "--embodiment", "franka_panda", "--reward", "sparse", "--steps", "10", "--out", str(tmp_path / "a")],
         "--reward flow or state"),
        (["rl", "eval", "--embodiment", "spot_arm", "--reward", "flow", "--flow", str(oven), "--out", str(tmp_path / "b")],
         "for the scene 'open_oven', not 'open_door'"),
        (["rl", "eval", "--embodiment", "gr1_arm", "--reward", "flow", "--policy", str(pol), "--out", str(tmp_path / "c")],
         "trained for the embodiment 'franka_panda', not 'gr1_arm'"),
        (["rl", "eval", "--embodiment", "gr1_arm", "--reward", "sparse", "--policy", "shipped", "--out", str(tmp_path / "c")],
         "--reward flow or state"),
    ]
    for argv, message in cases:
        p = _d2f(*argv)
        assert p.returncode == 2, (argv, p.stderr)
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1 and message in lines[0], p.stderr
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists() and not (tmp_path / "c").exists()


def test_the_reference_flow_reads_simulator_truth_only_as_dreamer_and_user():
    from d2f.sim.oracle import enforce

    with enforce():  # every truth accessor outside an open role raises
        ref = reference_flow(0, frames=12, num_points=32)
    assert ref.points.shape == (12, 32, 3) and "the user's click" in ref.provenance["click"]


@pytest.mark.parametrize("name", list(EMBODIMENTS))
def test_scripted_opener_opens_the_door_with_every_body(name, reference):
    """Each body can solve the task as built: the hand-written opener (d2f.rl.scripted: in front of the
    lever, grasp, turn it down past the latch, pull along the hinge's arc) opens the door through
    DoorEnv's action space alone, and both rewards rise to their completion values on the way."""
    from d2f.rl.scripted import run_scripted

    # one deterministic scripted episode per body, asserting quantities with margin rather than its
    # verdict: the hinge reaches 57-65 deg (success is 0.3 rad = 17.2 deg) by step 63-78 (of the 150
    # allowed), measured on the three bodies — no last digit moves either across its line
    state = run_scripted(name, "state", seed=0)
    assert np.degrees(state["max_hinge"]) > 40.0, np.degrees(state["max_hinge"])
    assert state["steps_to_success"] is not None and state["steps_to_success"] < 150, state["steps_to_success"]
    assert state["rewards"][0] < 0.2 and state["rewards"].max() == 1.0  # the state reward's completion: 1.0 once open
    assert state["max_handle"] <= 1.57 + 0.021  # the lever's hard limit holds under the arm's push
    flow = run_scripted(name, "flow", seed=0, flow=reference)
    assert np.degrees(flow["max_hinge"]) > 40.0, np.degrees(flow["max_hinge"])  # 57-65 deg measured, as above
    assert flow["r_particle"][0] < 0.1 and flow["r_particle"].max() == pytest.approx(0.75)  # t* = t_end: the video's end
    assert flow["rewards"][0] < 0.15 and flow["rewards"].max() > 0.75


def test_env_bad_input(tmp_path):
    """The library's side of the issue's bad input: an unknown embodiment, a flow for another scene."""
    from d2f.rl import DoorEnv

    with pytest.raises(ValueError, match="unknown embodiment 'atlas'; expected one of franka_panda, spot_arm, gr1_arm"):
        DoorEnv("atlas", "state")
    oven = tmp_path / "oven.npz"
    ReferenceFlow(np.zeros((3, 2, 3)), np.ones((3, 2), bool), 3, "open_oven").save(oven)
    with pytest.raises(ValueError, match="for the scene 'open_oven', not 'open_door'"):
        DoorEnv("franka_panda", "flow", flow=oven)
    with pytest.raises(ValueError, match="expected reward 'state', 'flow' or None"):
        DoorEnv("franka_panda", "sparse")


def test_shipped_policies_do_what_their_evaluation_says(tmp_path):
    """Each shipped policy (d2f/rl/policies) rolls out its evaluation's first doors to the same largest
    hinge angles its evaluation.json records (the actor, the reference flow and the environment as shipped)."""
    from d2f.rl.policy import shipped, shipped_policies
    from d2f.rl.train import evaluate

    pairs = shipped_policies()
    assert ("franka_panda", "flow") in pairs
    for emb, reward in pairs:
        d = shipped(emb, reward)
        meta = json.loads((d / "policy.json").read_text())
        assert meta["command"].startswith("d2f rl train") and meta["complete"] and meta["versions"]["torch"]
        rec = json.loads((d / "evaluation.json").read_text())
        assert rec["episodes"] == 100 and len(rec["per_episode"]) == 100
        res = evaluate(emb, reward, 3, rec["seed"], tmp_path / f"{emb}_{reward}", policy=d, video_episodes=0, progress=False)
        for got, want in zip(res["per_episode"], rec["per_episode"][:3]):
            assert got["door_seed"] == want["door_seed"] and got["success"] == want["success"]
            assert abs(got["max_hinge_deg"] - want["max_hinge_deg"]) < 0.5, (emb, reward, got, want)
    with pytest.raises(ValueError, match="no shipped policy for gr1_arm/sparse"):
        shipped("gr1_arm", "sparse")
