"""The CI smoke training of d2f rl (issue 15): SAC with the paper's hyperparameters on the Franka with
the 3D-object-flow reward, 1,500 environment steps of 50-step episodes through `d2f rl train`, then
`d2f rl eval`. It must learn something: the episode returns rise, and the trained deterministic policy
earns more than standing still on doors it never saw. Spot (flow) and GR1 (state) train as long
through the same path and must raise their returns too. Never the full runs (docs/guide/rl.rst)."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")


def _d2f(*args):
    p = subprocess.run([sys.executable, "-m", "d2f.cli", *map(str, args)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return p


def test_smoke_training_learns_something(tmp_path):
    from d2f.rl import reference_flow
    from d2f.rl.train import EVAL_SEED_BASE, load_policy, make_env

    ref = reference_flow(0).save(tmp_path / "ref.npz")
    out = tmp_path / "franka"
    _d2f("rl", "train", "--embodiment", "franka_panda", "--reward", "flow", "--flow", ref, "--steps", 1500,
         "--horizon", 50, "--learning-starts", 250, "--seed", 0, "--out", out, "--no-progress")
    rows = list(csv.DictReader(open(out / "progress.csv")))
    assert len(rows) == 30 and all(int(r["length"]) == 50 for r in rows)
    returns = np.array([float(r["return"]) for r in rows])
    assert returns[-10:].mean() > returns[:10].mean() + 0.1, returns
    meta = json.loads((out / "policy.json").read_text())
    assert meta["embodiment"] == "franka_panda" and meta["hyperparameters"]["batch_size"] == 256
    assert "stable_baselines3" in meta["versions"] and meta["command"].startswith("d2f rl train")

    # the trained policy (deterministic) against the zero action, on evaluation doors
    model, _ = load_policy(out, "franka_panda")
    env = make_env("franka_panda", "flow", flow=ref, horizon=50)
    gain = []
    for i in range(4):
        totals = []
        for act in (lambda o: np.zeros(7, np.float32), lambda o: model.predict(o, deterministic=True)[0]):
            obs, _ = env.reset(options={"door_seed": EVAL_SEED_BASE + i})
            total = 0.0
            for _ in range(50):
                obs, r, *_ = env.step(act(obs))
                total += r
            totals.append(total)
        gain.append(totals[1] - totals[0])
    assert np.mean(gain) > 0, gain

    ev = tmp_path / "eval"
    _d2f("rl", "eval", "--embodiment", "franka_panda", "--reward", "flow", "--policy", out, "--episodes", 2,
         "--horizon", 50, "--out", ev, "--no-progress")
    res = json.loads((ev / "results.json").read_text())
    assert {k: res[k] for k in ("embodiment", "reward", "episodes")} == {"embodiment": "franka_panda", "reward": "flow",
                                                                         "episodes": 2}
    assert 0 <= res["successes"] <= 2 and np.isfinite(res["mean_hinge_deg"])
    assert (ev / "rollout.mp4").stat().st_size > 1000


@pytest.mark.parametrize("name,reward", [("spot_arm", "flow"), ("gr1_arm", "state")])
def test_short_training_of_spot_and_gr1(name, reward, tmp_path):
    """Spot (floating base) and GR1 through the same training path (≈ 20 s each here): 1,500 steps of
    50-step episodes, as the Franka's smoke. Each must learn something: the episode returns rise (here
    Spot/flow 1.52 → 1.62, GR1/state 0.48 → 0.90 over the first and last 10 episodes). Also asserts the
    log, the sidecar, that the trained deterministic policy moves the TCP on an unseen door, that the
    shipped form of the actor acts as SB3's, and that it refuses another embodiment."""
    from d2f.rl import reference_flow
    from d2f.rl.train import EVAL_SEED_BASE, load_policy, make_env, train

    flow = reference_flow(0).save(tmp_path / "ref.npz") if reward == "flow" else None
    meta = train(name, reward, 1500, 0, tmp_path, flow=flow, horizon=50, progress=False, learning_starts=250,
                 command="test")
    rows = list(csv.DictReader(open(tmp_path / "progress.csv")))
    assert len(rows) == 30 and all(int(r["length"]) == 50 for r in rows)
    returns = np.array([float(r["return"]) for r in rows])
    assert np.isfinite(returns).all()
    assert returns[-10:].mean() > returns[:10].mean() + 0.05, returns
    assert meta["steps"] == 1500 and meta["embodiment"] == name and meta["complete"]
    model, _ = load_policy(tmp_path, name)
    env = make_env(name, reward, flow=flow, horizon=50)
    moved = []
    for act in (lambda o: np.zeros(7, np.float32), lambda o: model.predict(o, deterministic=True)[0]):
        obs, _ = env.reset(options={"door_seed": EVAL_SEED_BASE})
        ee0 = np.asarray(env.core.ee_pose())[:3, 3]
        for _ in range(20):
            a = act(obs)
            assert a.shape == (7,) and np.isfinite(a).all()
            obs, r, *_ = env.step(a)
            assert np.isfinite(r)
        moved.append(np.linalg.norm(np.asarray(env.core.ee_pose())[:3, 3] - ee0))
    assert moved[1] > moved[0] + 0.002, moved  # the policy's actions move the TCP (standing still does not)
    # the shipped form (actor.npz, numpy) acts as SB3's deterministic policy does
    import stable_baselines3 as sb3

    from d2f.rl.policy import ActorPolicy

    assert type(model) is ActorPolicy and (tmp_path / "actor.npz").stat().st_size < 400_000
    full = sb3.SAC.load(str(tmp_path / "policy.zip"), device="cpu")
    obs = np.random.default_rng(1).normal(size=(20, env.observation_space.shape[0])).astype(np.float32)
    for o in obs:
        np.testing.assert_allclose(model.predict(o)[0], full.predict(o, deterministic=True)[0], atol=2e-5)
    with pytest.raises(ValueError, match="expected an observation of"):
        model.predict(obs[0][:-1])
    (tmp_path / "bad.npz").write_bytes(b"not an npz")
    with pytest.raises(ValueError, match="not a d2f actor file"):
        ActorPolicy.load(tmp_path / "bad.npz")
    with pytest.raises(ValueError, match=f"trained for the embodiment '{name}', not 'franka_panda'"):
        load_policy(tmp_path, "franka_panda")


def test_training_reproduces_from_its_command(tmp_path):
    """The same command twice gives the same policy, bit for bit (what lets a shipped policy's sidecar
    command stand for it): SAC's seed, the door seeds and the single-threaded CPU torch."""
    from d2f.rl import reference_flow
    from d2f.rl.train import train

    flow = reference_flow(0, frames=40, num_points=96).save(tmp_path / "ref.npz")
    actors = []
    for run in ("a", "b"):
        train("franka_panda", "flow", 300, 3, tmp_path / run, flow=flow, horizon=30, progress=False, learning_starts=150,
              command="test")
        with np.load(tmp_path / run / "actor.npz") as z:
            actors.append({k: z[k].copy() for k in z.files})
    assert actors[0].keys() == actors[1].keys()
    for k in actors[0]:
        np.testing.assert_array_equal(actors[0][k], actors[1][k], err_msg=k)
    rows = [list(csv.DictReader(open(tmp_path / run / "progress.csv"))) for run in ("a", "b")]
    assert [r["return"] for r in rows[0]] == [r["return"] for r in rows[1]]


def test_model_selection_keeps_the_best_validated_policy_and_leaves_training_alone(tmp_path):
    """--validate-every: the validation rollouts do not change the training (the same episodes, the
    same SB3 model), and actor.npz is the policy whose validation the sidecar records as the best,
    re-validated to the same numbers."""
    from d2f.rl import reference_flow
    from d2f.rl.policy import ActorPolicy
    from d2f.rl.train import train, validate

    flow = reference_flow(0, frames=40, num_points=96).save(tmp_path / "ref.npz")
    kw = dict(flow=flow, horizon=30, progress=False, learning_starts=150, command="test")
    plain = train("franka_panda", "flow", 300, 3, tmp_path / "plain", **kw)
    sel = train("franka_panda", "flow", 300, 3, tmp_path / "sel", validate_every=100, validate_episodes=3, **kw)
    assert plain["selection"] is None
    rows = [list(csv.DictReader(open(tmp_path / run / "progress.csv"))) for run in ("plain", "sel")]
    assert [r["return"] for r in rows[0]] == [r["return"] for r in rows[1]]  # the same training
    s = sel["selection"]
    assert [h["steps"] for h in s["history"]] == [100, 200, 300] and s["episodes"] == 3 and s["validation_seed"] == 2
    keys = [(h["successes"], h["mean_hinge_deg"], h["steps"]) for h in s["history"]]
    chosen = max(keys)[2]
    assert s["chosen_steps"] == chosen
    got = validate("franka_panda", ActorPolicy.load(tmp_path / "sel" / "actor.npz"), 3, 2, horizon=30)
    want = next(h for h in s["history"] if h["steps"] == chosen)
    assert got == {k: want[k] for k in got}
    # the last validated policy is the run's final one: chosen at the end, it is the plain run's actor
    plain_actor = ActorPolicy.load(tmp_path / "plain" / "actor.npz")
    last = validate("franka_panda", plain_actor, 3, 2, horizon=30)
    assert last == {k: s["history"][-1][k] for k in last}
    assert plain_actor.observation_dim == ActorPolicy.load(tmp_path / "sel" / "actor.npz").observation_dim
