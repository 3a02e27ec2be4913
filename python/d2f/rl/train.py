"""SAC on Open Door (paper appendix "Open Door Reinforcement Learning Details", Table "SAC
Hyperparameters"): stable-baselines3's SAC with lr 3e-4, γ 0.99, batch 256, buffer 10⁶, τ 0.005,
target update every step, two hidden layers of 256; one gradient step per environment step.

`train` writes DIR/actor.npz (the deterministic policy, `d2f.rl.policy`), DIR/policy.zip (SB3's
whole model, to go on training), DIR/policy.json (the command, seed, reward, embodiment, steps, wall
time and library versions), DIR/progress.csv (one row per episode: return, success, the hinge's
largest angle, the success rate over the last 10 episodes) and, for the flow reward, the reference
flow it used (DIR/reference_flow.npz). `evaluate` rolls a policy out on door poses that training never
draws (training draws door seeds below 2³⁰, evaluation at and above) and writes DIR/results.json and
DIR/rollout.mp4.

Model selection (``validate_every`` > 0, ours: the appendix says nothing of it): every that many steps
and at the end, the deterministic policy is rolled out on validation doors (`validate`: the evaluation
doors of ``validate_seed``, by default 2 — disjoint from the training doors and from the seed-1
doors the README's table is evaluated on), and actor.npz is the best of them (most successes, then
the door left open widest, then the later); policy.json's ``selection`` records every one. SAC's
deterministic policy swings between checkpoints (a GR1 flow-reward run: 14/20 validation doors at
100k steps, 20/20 at 125k, 54/100 evaluation doors at 150k), so the last one is a poor estimate of
what the run learnt. The rollouts use their own environment and no random numbers of the training:
the run's trajectory, policy.zip and the checkpoints are the same with or without it.
"""

from __future__ import annotations

import csv
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

from d2f._extras import require

__all__ = ["SAC_HYPERPARAMETERS", "eval_door_seed", "evaluate", "load_policy", "make_env", "train", "validate"]

# paper appendix, Table "SAC Hyperparameters for Open Door Task"
SAC_HYPERPARAMETERS = {"learning_rate": 3e-4, "gamma": 0.99, "batch_size": 256, "buffer_size": 1_000_000, "tau": 0.005,
                       "target_update_interval": 1, "policy_kwargs": {"net_arch": [256, 256]}}
EVAL_SEED_BASE = 2**30  # door seeds of evaluation episodes; training draws below it
VALIDATION_SEED = 2  # `train`'s model selection rolls out on evaluation seed 2's doors (the table: seed 1)


def eval_door_seed(seed: int, i: int) -> int:
    """The door seed of episode ``i`` of evaluation seed ``seed`` (at and above `EVAL_SEED_BASE`)."""
    return EVAL_SEED_BASE + int(seed) * 10_000 + int(i)


def _versions() -> dict:
    import gymnasium
    import stable_baselines3
    import torch

    import d2f

    return {"d2f": d2f.__version__, "stable_baselines3": stable_baselines3.__version__, "gymnasium": gymnasium.__version__,
            "torch": torch.__version__, "numpy": np.__version__, "python": platform.python_version()}


def make_env(embodiment: str, reward: str | None, *, flow=None, horizon: int = 500):
    """A monitored `d2f.rl.DoorEnv` whose door seeds stay below `EVAL_SEED_BASE`."""
    from d2f.rl.env import DoorEnv

    class _TrainDoors(DoorEnv):
        def reset(self, *, seed=None, options=None):
            if options is None or "door_seed" not in options:
                if seed is not None:
                    super(DoorEnv, self).reset(seed=seed)
                options = dict(options or {}, door_seed=int(self.np_random.integers(0, EVAL_SEED_BASE)))
            return super().reset(seed=None, options=options)

    return _TrainDoors(embodiment, reward, flow=flow, horizon=horizon, render_mode="rgb_array")


def _reference(reward: str, flow):
    if reward != "flow":
        return None
    from d2f.rl.reference import ReferenceFlow, reference_flow

    return ReferenceFlow.load(flow) if flow is not None else reference_flow()


def train(embodiment: str, reward: str, steps: int, seed: int, out: str | Path, *, flow=None, horizon: int = 500,
          progress: bool = True, command: str | None = None, learning_starts: int = 1000, save_every: int = 0,
          validate_every: int = 0, validate_episodes: int = 50, validate_seed: int = VALIDATION_SEED) -> dict:
    """Trains SAC for ``steps`` environment steps; returns the sidecar's dict (also DIR/policy.json).
    ``save_every`` > 0: also writes the policy and its sidecar every that many steps (a long run that is
    stopped keeps its last checkpoint). ``validate_every`` > 0: model selection on ``validate_episodes``
    validation doors of ``validate_seed`` every that many steps and at the end (module docstring)."""
    sb3 = require("stable_baselines3", "rl", "d2f rl train")
    torch = require("torch", "rl", "d2f rl train")
    from stable_baselines3.common.callbacks import BaseCallback

    from d2f.rl.embodiments import embodiment as _embodiment
    from d2f.rl.policy import ACTOR_FILE, ActorPolicy, actor_arrays, export_actor, write_actor

    _embodiment(embodiment)
    if reward not in ("flow", "state"):
        raise ValueError(f"expected reward 'flow' or 'state', got {reward!r}")
    if validate_every < 0 or (validate_every and validate_episodes < 1):
        raise ValueError(f"expected validate_every >= 0 and validate_episodes >= 1, got {validate_every} and {validate_episodes}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    ref = _reference(reward, flow)
    torch.set_num_threads(1)
    env = make_env(embodiment, reward, flow=ref, horizon=horizon)
    env.reset(seed=seed)
    if ref is not None:
        ref.save(out / "reference_flow.npz")
    from d2f._atomic import write_text_atomic

    rows: list[dict] = []
    t0 = time.perf_counter()
    selection = {"validation_seed": int(validate_seed), "episodes": int(validate_episodes), "every": int(validate_every),
                 "history": [], "chosen_steps": None} if validate_every else None
    best: dict = {}
    val_env = make_env(embodiment, None, horizon=horizon) if validate_every else None

    def select(model, steps_now: int) -> None:
        """Rolls the current deterministic policy out on the validation doors; keeps it if best."""
        arrays = actor_arrays(model)
        res = validate(embodiment, ActorPolicy.from_arrays(arrays), validate_episodes, validate_seed, horizon=horizon,
                       env=val_env)
        selection["history"].append({"steps": int(steps_now), **res})
        key = (res["successes"], res["mean_hinge_deg"], steps_now)
        if not best or key >= best["key"]:
            best.update(key=key, arrays=arrays)
            selection["chosen_steps"] = int(steps_now)

    class _Log(BaseCallback):
        """One CSV row per finished episode (TensorBoard-free)."""

        def __init__(self):
            super().__init__()
            self.ret, self.hinge, self.len, self.file = 0.0, 0.0, 0, open(out / "progress.csv", "w", newline="")
            self.writer = csv.DictWriter(self.file, ["episode", "timesteps", "return", "length", "success", "max_hinge_deg",
                                                     "success_rate_10", "wall_s"])
            self.writer.writeheader()
            self.bar = None
            if progress:
                from tqdm import tqdm

                self.bar = tqdm(total=int(steps), desc=f"train {embodiment}/{reward}", unit="step", smoothing=0.05)

        def _on_step(self) -> bool:
            info = self.locals["infos"][0]
            self.ret += float(self.locals["rewards"][0])
            self.hinge = max(self.hinge, info["hinge"])
            self.len += 1
            if self.bar is not None:
                self.bar.update(1)
            if self.locals["dones"][0]:
                rows.append({"episode": len(rows) + 1, "timesteps": self.num_timesteps, "return": round(self.ret, 4),
                             "length": self.len,
                             "success": int(info["is_success"]), "max_hinge_deg": round(float(np.degrees(self.hinge)), 2),
                             "success_rate_10": 0.0, "wall_s": round(time.perf_counter() - t0, 1)})
                rows[-1]["success_rate_10"] = round(float(np.mean([r["success"] for r in rows[-10:]])), 2)
                self.writer.writerow(rows[-1])
                if self.bar is not None:
                    self.bar.set_postfix(ret=rows[-1]["return"], success10=rows[-1]["success_rate_10"])
                self.file.flush()
                self.ret, self.hinge, self.len = 0.0, 0.0, 0
            if save_every and self.num_timesteps % save_every == 0:
                save(self.model, partial=True)
            if validate_every and self.num_timesteps % validate_every == 0 and self.num_timesteps < steps:
                select(self.model, self.num_timesteps)  # the last one after training's final gradient step
            return True

        def _on_training_end(self) -> None:
            self.file.close()
            if self.bar is not None:
                self.bar.close()

    def save(model, partial: bool = False) -> dict:
        from d2f._atomic import atomic_path

        with atomic_path(out / "policy.zip") as tmp:  # written whole, then renamed: no half-written policy
            model.save(str(tmp))
        if selection is not None and not partial:
            select(model, int(model.num_timesteps))
            write_actor(best["arrays"], out / ACTOR_FILE)  # the selected policy
        else:
            export_actor(model, out / ACTOR_FILE)  # what evaluation reads and a shipped policy holds
        meta = {"embodiment": embodiment, "reward": reward, "steps": int(model.num_timesteps), "seed": int(seed),
                "horizon": int(horizon), "learning_starts": int(learning_starts), "hyperparameters": SAC_HYPERPARAMETERS,
                "command": command or " ".join(sys.argv), "wall_s": round(time.perf_counter() - t0, 1),
                "episodes": len(rows), "final_success_rate_10": rows[-1]["success_rate_10"] if rows else None,
                "complete": not partial, "selection": selection, "versions": _versions()}
        write_text_atomic(out / "policy.json", json.dumps(meta, indent=1) + "\n")
        return meta

    model = sb3.SAC("MlpPolicy", env, seed=seed, verbose=0, device="cpu", learning_starts=learning_starts,
                    **SAC_HYPERPARAMETERS)
    from stable_baselines3.common.logger import Logger

    model.set_logger(Logger(None, []))  # progress.csv is the log; SB3's default makes an empty /tmp/SB3-* folder per run
    model.learn(total_timesteps=int(steps), callback=_Log())
    return save(model)


def load_policy(policy: str | Path, embodiment: str):
    """(the policy, its sidecar) of DIR: policy.json and the actor (actor.npz, `d2f.rl.policy.ActorPolicy`;
    a folder from before it: SB3's policy.zip); ValueError if they are missing or it was trained for
    another embodiment."""
    from d2f.rl.policy import ACTOR_FILE, ActorPolicy

    d = Path(policy)
    meta_file, actor_file, zip_file = d / "policy.json", d / ACTOR_FILE, d / "policy.zip"
    if not meta_file.is_file() or not (actor_file.is_file() or zip_file.is_file()):
        raise ValueError(f"{d} is not a policy folder (expected policy.json and {ACTOR_FILE} from d2f rl train)")
    meta = json.loads(meta_file.read_text())
    if meta.get("embodiment") != embodiment:
        raise ValueError(f"the policy in {d} was trained for the embodiment {meta.get('embodiment')!r}, not {embodiment!r}")
    if actor_file.is_file():
        return ActorPolicy.load(actor_file), meta
    sb3 = require("stable_baselines3", "rl", "d2f rl eval")
    return sb3.SAC.load(str(zip_file), device="cpu"), meta


def evaluate(embodiment: str, reward: str, episodes: int, seed: int, out: str | Path, *, policy=None, flow=None,
             horizon: int = 500, video_episodes: int = 3, video_every: int = 4, progress: bool = True) -> dict:
    """Rolls out ``policy`` (a folder from `train`; None: the zero action) deterministically on
    ``episodes`` door poses (door seeds EVAL_SEED_BASE + seed·10⁴ + i); writes DIR/results.json
    {"embodiment", "reward", "episodes", "successes", "mean_hinge_deg", …} and DIR/rollout.mp4 (the
    first ``video_episodes`` episodes, every ``video_every``-th control step)."""
    from d2f.rl.embodiments import embodiment as _embodiment

    _embodiment(embodiment)
    if reward not in ("flow", "state"):
        raise ValueError(f"expected reward 'flow' or 'state', got {reward!r}")
    model, meta = load_policy(policy, embodiment) if policy is not None else (None, None)
    if meta is not None and meta.get("reward") != reward:
        raise ValueError(f"the policy in {policy} was trained with the {meta.get('reward')!r} reward, not {reward!r}")
    if flow is None and policy is not None and (Path(policy) / "reference_flow.npz").is_file():
        flow = Path(policy) / "reference_flow.npz"
    ref = _reference(reward, flow)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    env = make_env(embodiment, reward, flow=ref, horizon=horizon)
    frames, rows = [], []
    it = range(int(episodes))
    if progress:
        from tqdm import tqdm

        it = tqdm(it, desc=f"eval {embodiment}/{reward}", unit="episode")
    for i in it:
        rows.append(_rollout(env, model, eval_door_seed(seed, i), horizon, frames if i < video_episodes else None,
                             video_every))
    results = {"embodiment": embodiment, "reward": reward, "episodes": len(rows),
               "successes": int(sum(r["success"] for r in rows)),
               "mean_hinge_deg": round(float(np.mean([r["final_hinge_deg"] for r in rows])), 3) + 0.0 if rows else 0.0,
               "policy": str(policy) if policy is not None else None, "seed": int(seed), "horizon": int(horizon),
               "per_episode": rows}
    from d2f._atomic import write_text_atomic
    from d2f.flow.inputs import write_video

    write_text_atomic(out / "results.json", json.dumps(results, indent=1) + "\n")
    if frames:
        write_video(out / "rollout.mp4", np.stack(frames), 30.0 / video_every)
    return results


def _rollout(env, model, door_seed: int, horizon: int, frames: list | None = None, video_every: int = 4) -> dict:
    """One deterministic episode of ``model`` (None: the zero action) on the door of ``door_seed``."""
    obs, info = env.reset(options={"door_seed": door_seed})
    ret, hinge = 0.0, 0.0
    for t in range(horizon):
        a = model.predict(obs, deterministic=True)[0] if model is not None else np.zeros(env.action_space.shape, np.float32)
        obs, r, term, trunc, info = env.step(a)
        ret += r
        hinge = max(hinge, info["hinge"])
        if frames is not None and t % video_every == 0:
            frames.append(env.render())
        if term or trunc:
            break
    return {"door_seed": door_seed, "success": bool(info["is_success"]), "max_hinge_deg": float(np.degrees(hinge)),
            "final_hinge_deg": float(np.degrees(info["hinge"])), "return": float(ret)}


def validate(embodiment: str, policy, episodes: int, seed: int = VALIDATION_SEED, *, horizon: int = 500, env=None) -> dict:
    """``policy`` (anything with SB3's ``predict``, e.g. `d2f.rl.policy.ActorPolicy`) rolled out
    deterministically on the evaluation doors of ``seed`` (as `evaluate`, without a reward or a video):
    {"successes", "mean_hinge_deg" (final angle), "mean_max_hinge_deg"}."""
    env = make_env(embodiment, None, horizon=horizon) if env is None else env
    rows = [_rollout(env, policy, eval_door_seed(seed, i), horizon) for i in range(int(episodes))]
    return {"successes": int(sum(r["success"] for r in rows)),
            "mean_hinge_deg": round(float(np.mean([r["final_hinge_deg"] for r in rows])), 3),
            "mean_max_hinge_deg": round(float(np.mean([r["max_hinge_deg"] for r in rows])), 3)}
