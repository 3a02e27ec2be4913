"""One Push-T trial end to end into a folder (``d2f run --task push_t``): the dream (or a given video)
and its flow, the episode (`d2f.pusht.eval.run_episode`) filmed through every push, and summary.json.
"""

from __future__ import annotations

import time
from pathlib import Path

__all__ = ["ROLLOUT_FPS", "run_one", "save_observation"]

ROLLOUT_FPS = 30.0  # Push-T rollout.mp4: the physics' 240 Hz rendered every 8 steps


def save_observation(initial_state: int, out) -> None:
    """The front camera's view of the scene seed before any push (the pusher parked out of sight):
    I0.png, D0.npy and camera.json in ``out`` (`d2f.observation.Observation.save`)."""
    import d2f.sim
    from d2f.flow import Camera
    from d2f.observation import Observation

    world = d2f.sim.World.from_scene("push_t", initial_state)
    cam = world.camera("front")
    view = world.render(cam)
    Observation(view.rgb, view.depth, Camera.of(cam)).save(Path(out))


def run_one(dynamics: str, initial_state: int, *, planner_seed: int = 0, r: int, max_pushes: int, observation: str,
            flow: str, checkpoint_dir=None, out, video: str | None = None, oracle: bool = False, command: str = "",
            log=None) -> dict:
    """One Push-T trial from scene seed ``initial_state`` with the dynamics model named ``dynamics``
    (`d2f.pusht.dynamics.load_model`). Writes video.mp4 (the dream, or the given ``video`` file's frames;
    with the dreamed flow), flow.npz, I0.png, D0.npy, camera.json, rollout.mp4 (the front camera through
    every push at 30 Hz, the pusher in view) and summary.json (with ``command``) into ``out``, and returns
    the summary (``"success"``, the errors, ``"artifacts"``, …). ``oracle``: the named upper bound
    (`d2f.pusht.eval`); the summary says which in ``perception``. ``log``: a callable for progress lines.
    ValueError for bad settings, before any work."""
    from d2f._atomic import write_text_atomic
    from d2f._json import dumps
    from d2f.flow import write_video
    from d2f.flow.inputs import VideoWriter
    from d2f.pusht import dynamics as dyn
    from d2f.pusht.eval import check_run, run_episode

    if initial_state < 0 or planner_seed < 0:
        raise ValueError(f"expected --seed, --planner-seed >= 0, got {initial_state}, {planner_seed}")
    check_run(r=r, max_pushes=max_pushes, observation=observation, flow=flow, oracle=oracle)
    if video is not None and flow != "dreamed":
        raise ValueError("a --video gives the flow; it cannot go with --flow scripted-sim-state")
    if video is not None and not Path(video).exists():
        raise ValueError(f"no video at {video}")
    model = dyn.load_model(dynamics, checkpoint_dir)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    say = log or (lambda m: None)
    t0 = time.perf_counter()
    flow_data = None
    if flow == "dreamed":
        from d2f.pusht.dream import dream_and_flow
        from d2f.video import FileGenerator

        say(f"[push_t seed {initial_state}] {'reading' if video else 'dreaming'} the video and extracting its flow ...")
        clip, flow_data = dream_and_flow(initial_state, generator=FileGenerator(video) if video is not None else None,
                                         oracle=oracle)
        write_video(out / "video.mp4", clip.frames, clip.fps)
        flow_data.save(out / "flow.npz")
    save_observation(initial_state, out)  # I0.png, D0.npy, camera.json: the view d2f view shows
    pushes_done = [0]
    # the front camera through every push at 30 Hz, the pusher in view, streamed to the file
    with VideoWriter(out / "rollout.mp4", ROLLOUT_FPS) as rollout:
        def record(world, step):
            if step is None:
                rollout.write(world.render(world.camera("front")).rgb)
                return
            pushes_done[0] += 1
            say(f"[push_t seed {initial_state}] push {pushes_done[0]}: cost {100 * step['cost']:.2f} cm, "
                f"t* {step['t_star']} -> subgoal {step['subgoal']}")

        res = run_episode(model, initial_state, planner_seed, r=r, max_pushes=max_pushes, observation=observation,
                          flow=flow, dreamed=flow_data, on_push=record, on_frame=rollout.write, oracle=oracle)
    summary = {"task": "push_t", "command": command, "video": video or "sim dream", "dynamics": dynamics,
               "initial_state": initial_state,
               "planner_seed": planner_seed, "r": r, "max_pushes": max_pushes, **{k: v for k, v in res.items() if k != "seed"},
               "total_s": round(time.perf_counter() - t0, 2),
               "artifacts": sorted(["rollout.mp4", "summary.json", "I0.png", "D0.npy", "camera.json"]
                                   + (["video.mp4", "flow.npz"] if flow_data else []))}
    write_text_atomic(out / "summary.json", dumps(summary, indent=1) + "\n")
    return summary
