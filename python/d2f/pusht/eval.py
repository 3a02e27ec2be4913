"""Push-T episodes and the dynamics ablation (paper Sec. IV, Table "Dynamics model ablation": 10
initial states x 10 seeds).

The perception boundary (issue 12). Each episode builds its world and one `d2f.sim.oracle.SimOracle`
over it, handed only to the dreamer (`d2f.pusht.dream`, role ``"dreamer"``) and the judge (role
``"judge"``: success after the episode, and each push's true pose as a diagnostic that nothing reads
back). The planner reads only the four cameras' RGB-D and calibration: the T is segmented from RGB-D
(`d2f.pusht.segment`), its pose registered from its points (`d2f.pusht.observe.estimate_pose`), and
the replanning loop stops when the planner's own estimate of the T is within the task's tolerance
(the scene file's, paper: 2 cm and 15 deg) or at the push limit; then the judge decides.

``oracle=True`` (``--oracle``) keeps the shortcuts as a named upper bound: the renderer's segmentation
for the T's points, particles and tracked pixels, the dream's metric depth and masks for the flow,
the simulator's success test as the stop, and it allows ``observation="sim-state"``. Every result
carries a ``perception`` record saying which.

Observation and flow modes are named in every result:

* ``observation="rendered"`` (default): after every push the scene is rendered again from the four
  cameras; the T's pose is registered to its segmented points and carries the flow's points; the
  particle model gets the freshly observed scene particles.
* ``observation="tracked"`` (the paper's way): the T's pose is registered once, at the start; during
  every push the task camera is rendered at 30 fps, the flow's points are tracked through it and lifted
  with the final depth, and the T's planar motion fitted to them carries the points
  (`d2f.pusht.track`); the particle model gets freshly observed scene particles. The planner's
  estimate of the T is the pose fitted to the tracked points.
* ``observation="sim-state"`` (oracle only): the T's pose read from the simulator; the scene's
  particles observed once, then the T's moved by that pose.
* ``flow="dreamed"`` (the default): the 3D object flow extracted by `d2f.flow` from the Push-T dream
  (the T localised on I0 by the planner's segmentation, Lucas–Kanade tracks, rigid-mode lifting
  against D0; under the oracle the renderer's mask and the dream's metric depth and masks). The
  planner follows the flow's own points visible at frame 0: their block-frame positions come from
  the T's pose observed at the start, and after every push they are carried by the T's observed pose.
* ``flow="scripted-sim-state"`` (scripted, not from a video): the 3D object flow is the T's particles
  carried along a straight-line pose interpolation from the T's observed initial pose to the goal
  (translation and shortest yaw together), for fast ablations without a dream.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from d2f._json import dumps
from d2f.pusht.dynamics import DynamicsModel, fit_pose2d
from d2f.pusht.particles import observe_particles
from d2f.pusht.planner import LOOKAHEAD, plan_push
from d2f.pusht.shape import TShape, pose2d, pose_from_2d, wrap_angle

__all__ = ["INITIAL_STATES", "ablation_table", "prediction_error", "run_ablation", "run_episode", "scripted_flow"]

INITIAL_STATES = tuple(range(10))  # scene seeds of the 10 fixed initial states
OBSERVATIONS = ("sim-state", "rendered", "tracked")
FLOWS = ("dreamed", "scripted-sim-state")


def _transform(T, pts) -> np.ndarray:
    return pts @ T[:3, :3].T + T[:3, 3]


def _moved(obs, T):
    """Scene particles with the T's ones moved by ``T`` (privileged sim-state tracking)."""
    from dataclasses import replace

    xyz = obs.xyz.copy()
    xyz[obs.object] = _transform(T, obs.xyz[obs.object])
    normals = obs.normals.copy()
    normals[obs.object] = obs.normals[obs.object] @ T[:3, :3].T
    return replace(obs, xyz=xyz, normals=normals)


def scripted_flow(body_points, start, goal, frames: int = 60) -> tuple[np.ndarray, np.ndarray]:
    """Flow (frames, n, 3) and visibility of body-frame points moved from pose ``start`` to ``goal``
    ((x, y, yaw) each), linearly in x, y and the shortest yaw difference."""
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    dyaw = wrap_angle(goal[2] - start[2])
    pts = []
    for s in np.linspace(0.0, 1.0, frames):
        p = start + s * np.array([goal[0] - start[0], goal[1] - start[1], dyaw])
        pts.append(_transform(pose_from_2d(p), body_points))
    pts = np.asarray(pts)
    return pts, np.ones(pts.shape[:2], dtype=bool)


def _perception_record(perception, observation: str, flow: str, dreamed) -> dict:
    """What the episode's perception was (issue 12): every result and summary carries it."""
    rec = {"oracle": perception.oracle, "observation": observation, "segmentation": perception.segmentation}
    prov = getattr(dreamed, "provenance", None) or {}
    fp = prov.get("perception", {})
    if flow == "dreamed":
        rec["localizer"] = fp.get("localizer", prov.get("backends", {}).get("localize", "?"))
        rec["depth"] = fp.get("depth", str(prov.get("backends", {}).get("depth", {}).get("backend", "?")))
        if fp and fp.get("oracle") != perception.oracle:
            rec["flow_oracle"] = fp.get("oracle")
    else:
        rec["localizer"] = "none (scripted flow from the observed initial pose)"
        rec["depth"] = "none (scripted flow)"
    rec["stop"] = ("the simulator's success test (oracle)" if perception.oracle else
                   "the planner's own estimate of the T within the task tolerance")
    return rec


def run_episode(model: DynamicsModel, initial_state: int, seed: int, *, scene="push_t", r: int = 100,
                max_pushes: int = 30, lookahead: int = LOOKAHEAD, frames: int = 60,
                observation: str = "rendered", flow: str = "dreamed", dreamed=None, on_push=None, on_frame=None,
                oracle: bool = False) -> dict:
    """One Push-T trial (see the module doc for the modes). ``dreamed``: the `d2f.flow.ObjectFlow` of
    this initial state when already extracted (`d2f.pusht.dream.dreamed_flow`, with the same
    ``oracle``); ``frames`` is the scripted flow's length; ``on_push(world, record)``, if given, is
    called before the first push (record None) and after each push with that push's record (it may
    render the world's cameras); ``on_frame(rgb)``, if given, gets the front camera's frames while each
    push runs (30 Hz; the tracked observation's own frames in that mode). ``oracle``: the named upper
    bound (see the module doc).

    Returns the judge's outcome (success, position and angle error) with ``stop`` (why the loop
    ended), ``estimate`` (the planner's last pose estimate and its errors), ``perception`` and
    ``steps``: per push its parameters, predicted cost [m], t*, subgoal frame, the planner's estimate
    of the T after it and the T's true pose (the judge's diagnostic)."""
    import d2f.sim
    from d2f.pusht.judge import verdict
    from d2f.pusht.observe import estimate_pose
    from d2f.pusht.oracle import oracle_at_goal, tblock_pose
    from d2f.pusht.perception import Perception
    from d2f.sim.oracle import SimOracle

    if observation not in OBSERVATIONS:
        raise ValueError(f"expected observation in {OBSERVATIONS}, got {observation!r}")
    if flow not in FLOWS:
        raise ValueError(f"expected flow in {FLOWS}, got {flow!r}")
    if observation == "sim-state" and not oracle:
        raise ValueError("observation 'sim-state' reads the T's pose from the simulator: it needs the oracle (--oracle)")
    shape = TShape.from_scene(scene)
    world = d2f.sim.World.from_scene(scene, seed=initial_state)
    sim = SimOracle(world)
    perception = Perception(shape, oracle=sim if oracle else None)

    def pose_now() -> np.ndarray:  # the T's pose as the planner knows it
        if observation == "sim-state":
            return tblock_pose(sim, "oracle")
        return pose_from_2d(estimate_pose(perception.t_points(world), shape))

    T0 = pose_now()
    obs = observe_particles(world, shape, seed=seed, perception=perception)
    if flow == "dreamed":
        if dreamed is None:
            from d2f.pusht.dream import dream_and_flow

            dreamed = dream_and_flow(initial_state, scene=scene, oracle=oracle, world=world, sim=sim)[1]
        keep = dreamed.visible[0]
        if keep.sum() < 3:
            raise ValueError(f"the dreamed flow of initial state {initial_state} has {int(keep.sum())} points at frame 0")
        points, vis = np.asarray(dreamed.points)[:, keep], np.asarray(dreamed.visible)[:, keep]
        body = _transform(np.linalg.inv(T0), points[0])  # the flow's points in the block frame
    else:
        body = _transform(np.linalg.inv(T0), obs.xyz[obs.object])  # the T's particles in the block frame
        body[:, 2] = np.clip(body[:, 2], 0.0, None)
        points, vis = scripted_flow(body, pose2d(T0), shape.goal, frames)
    if hasattr(model, "track"):
        model.track(body)
    rng = np.random.default_rng([initial_state, seed])
    pushes, plan_s, steps = 0, 0.0, []
    tracker, xyz, lost = None, _transform(T0, body), 0
    T, estimate = T0, pose2d(T0)
    if observation == "tracked":
        from d2f.pusht.track import PushTracker

        tracker = PushTracker(world, perception=perception)

    def done() -> bool:
        return oracle_at_goal(sim) if oracle else shape.at_goal(estimate)

    if on_push is not None:
        on_push(world, None)
    stop = None
    while True:
        if done():
            stop = "success (oracle)" if oracle else "estimate within tolerance"
            break
        if pushes >= max_pushes:
            stop = "push limit"
            break
        if hasattr(model, "observe"):  # the particle model's view of the scene
            if observation != "sim-state":
                model.observe(obs if pushes == 0 else observe_particles(world, shape, seed=seed + pushes,
                                                                        perception=perception))
            else:  # moved like the T's points (oracle)
                model.observe(_moved(obs, T @ np.linalg.inv(T0)))
        t = time.perf_counter()
        step = plan_push(model, xyz, points, vis, shape, body_points=body, r=r, lookahead=lookahead,
                         seed=int(rng.integers(2 ** 31)))
        plan_s += time.perf_counter() - t
        if tracker is not None:
            tr = tracker.push(step.push, xyz)
            if on_frame is not None:
                for f in tracker.last_frames[1:]:
                    on_frame(f)
            xyz, lost = tr.xyz, lost + (not tr.ok)
            estimate = fit_pose2d(body, xyz)
        else:
            if on_frame is not None:  # the front camera while the pusher moves, at 30 Hz
                cam = world.camera("front")
                step.push.execute(world, on_step=lambda: on_frame(world.render(cam).rgb.copy()))
            else:
                step.push.execute(world)
            try:
                T = pose_now()
            except ValueError as e:  # the T out of the cameras' sight (off the board): nothing to plan on
                pushes += 1
                steps.append(_record(step, None, sim))
                stop = f"T lost: {e}"
                break
            xyz = _transform(T, body)  # the T's points carried by its observed pose
            estimate = pose2d(T)
        pushes += 1
        steps.append(_record(step, estimate, sim))
        if on_push is not None:
            on_push(world, steps[-1])
    res = verdict(sim)
    est_err = shape.goal_error(estimate)
    return {"initial_state": initial_state, "seed": seed, "success": bool(res.success), "pushes": pushes,
            "position_error": float(res.value), "angle_error": float(res.value2), "stop": stop,
            "estimate": {"pose": [round(float(v), 5) for v in estimate], "position_error": round(est_err[0], 5),
                         "angle_error": round(est_err[1], 5)},
            "plan_s_per_push": plan_s / max(pushes, 1), "observation": observation, "flow": flow,
            "flow_frames": int(points.shape[0]), "perception": _perception_record(perception, observation, flow, dreamed),
            "steps": steps, **({"tracking_failures": lost} if tracker is not None else {})}


def _record(step, estimate, sim) -> dict:
    from d2f.pusht.judge import true_pose2d

    true = true_pose2d(sim)  # the judge's diagnostic for the record, never read back by the planner
    return {"push": [round(float(v), 5) for v in step.push.as_array()], "cost": round(step.cost, 5),
            "t_star": step.t_star, "subgoal": step.subgoal,
            "pose_estimate": None if estimate is None else [round(float(v), 5) for v in estimate],
            "pose_after": [round(float(v), 5) for v in true]}


def _fmt_error(e: dict) -> str:
    return f"{e.get('type', 'Error')}: {e.get('message', '')}".replace("|", "/").replace("\n", " ")[:160]


def ablation_table(results: dict[str, list[dict]]) -> str:
    """A markdown table: one row per dynamics model over its trials; a trial that raised counts as a
    failure and is listed under the table with its error. The heading says whether perception was
    oracle."""
    rows = [r for rs in results.values() for r in rs]
    ran = [r for r in rows if "error" not in r]

    def named(key, privileged):
        modes = sorted({r[key] for r in ran})
        return ", ".join(f"{m} ({privileged[1]})" if m == privileged[0] else m for m in modes) or "?"

    oracle = sorted({bool(r.get("perception", {}).get("oracle", False)) for r in rows})
    label = {(False,): "non-oracle (the T segmented from RGB-D, stop on the planner's estimate)",
             (True,): "ORACLE (simulator segmentation, dream depth and masks, stop on the simulator's success: an upper bound)"}
    lines = [f"Push-T dynamics ablation — perception: {label.get(tuple(oracle), 'mixed oracle and non-oracle')} "
             f"(observation: {named('observation', ('sim-state', 'oracle'))}; "
             f"flow: {named('flow', ('scripted-sim-state', 'scripted'))})",
             "", "| dynamics | success | errors | mean pushes | median pos err [cm] | median angle err [deg] | plan s/push |",
             "|---|---|---|---|---|---|---|"]
    errors = []
    for name, rs in results.items():
        ok = sum(bool(r.get("success")) for r in rs)
        good = [r for r in rs if "error" not in r]
        bad = [r for r in rs if "error" in r]
        errors += [(name, r) for r in bad]
        if good:
            lines.append(f"| {name} | {ok}/{len(rs)} | {len(bad)} | {np.mean([r['pushes'] for r in good]):.1f} | "
                         f"{100 * np.median([r['position_error'] for r in good]):.1f} | "
                         f"{np.degrees(np.median([r['angle_error'] for r in good])):.1f} | "
                         f"{np.mean([r['plan_s_per_push'] for r in good]):.3f} |")
        else:
            lines.append(f"| {name} | {ok}/{len(rs)} | {len(bad)} | — | — | — | — |")
    if errors:
        lines += ["", "Trials that raised (counted as failures):", ""]
        lines += [f"- {name} trial {r.get('trial', '?')} (state {r.get('initial_state')}, seed {r.get('seed')}): "
                  f"{_fmt_error(r['error'])}" for name, r in errors]
    return "\n".join(lines)


def prediction_error(model: DynamicsModel, data: dict) -> dict:
    """Mean distance [m] between predicted and true positions of the T's particles over transitions
    from `d2f.pusht.data.collect_transitions` (with particles), and the same for "no motion"."""
    from d2f.pusht.particles import Particles

    off = data["offsets"]
    errs, still = [], []
    for i in range(len(off) - 1):
        rows = slice(off[i], off[i + 1])
        f = data["feats"][rows].astype(np.float64)
        obj = data["is_object"][rows]
        xyz, true = f[obj, :3], data["xyz_after"][rows][obj]
        T0 = pose_from_2d(data["pose_before"][i], 0.02)
        if hasattr(model, "track"):
            model.track(_transform(np.linalg.inv(T0), xyz))
        if hasattr(model, "observe"):
            model.observe(Particles(f[:, :3], f[:, 3:6], f[:, 6:9], np.zeros(len(f), np.int32), obj))
        pred = model.predict(xyz, data["push"][i])
        errs.append(np.linalg.norm(pred - true, axis=1).mean())
        still.append(np.linalg.norm(xyz - true, axis=1).mean())
    return {"mean": float(np.mean(errs)), "median": float(np.median(errs)), "no_motion": float(np.mean(still)),
            "transitions": len(errs)}


# --- the dynamics ablation (d2f pusht eval, d2f eval --task push_t) ---------------------------------

def perception_of_run(oracle: bool, observation: str, flow: str) -> dict:
    """The run's perception record (issue 12), before any episode has run."""
    from d2f.pusht.dream import _depth_name
    from d2f.pusht.perception import segmentation_name

    return {"oracle": bool(oracle), "observation": observation, "segmentation": segmentation_name(oracle),
            "localizer": ("simulator segmentation of I0 (oracle)" if oracle else "pusht-rgbd-segment")
            if flow == "dreamed" else "none (scripted flow)",
            "depth": _depth_name(None, oracle, "planar") if flow == "dreamed" else "none (scripted flow)",
            "stop": "the simulator's success test (oracle)" if oracle else
                    "the planner's own estimate of the T within the task tolerance"}


def _error(e: BaseException) -> dict:
    return {"type": type(e).__name__, "message": str(e)}


def check_run(*, r: int, max_pushes: int, observation: str, flow: str, oracle: bool) -> None:
    """ValueError for settings no episode can run with (before any work)."""
    if r < 1 or max_pushes < 1:
        raise ValueError(f"expected --r, --max-pushes >= 1, got {r}, {max_pushes}")
    if observation not in OBSERVATIONS or flow not in FLOWS:
        raise ValueError(f"expected --observation in {OBSERVATIONS} and --flow in {FLOWS}, got {observation!r}, {flow!r}")
    if observation == "sim-state" and not oracle:
        raise ValueError("--observation sim-state reads the T's pose from the simulator: it needs --oracle")


def run_ablation(dynamics, trials: int, *, r: int, max_pushes: int, observation: str, flow: str, checkpoint_dir=None,
                 out=None, oracle: bool = False, seed: int = 0, command: str = "", log=None) -> str:
    """Runs ``trials`` episodes per dynamics model (names, `d2f.pusht.dynamics.MODELS`; default particle,
    pose, heuristic; trial k: initial state k % 10, planner seed ``seed`` + k // 10) and returns the
    ablation table (`ablation_table`). With ``out`` it writes results.json (with ``command``), table.md
    (after every trial, so an interrupted run keeps what it did) and the dreamed flows. A trial that
    raises — or whose initial state's flow could not be extracted — is recorded with its error (type and
    message) and counts as a failure; the ablation goes on. ``oracle``: the named upper bound (see the
    module). ``log``: a callable for progress lines. ValueError for bad settings, before any work."""
    from d2f.pusht import dynamics as dyn

    say = log or (lambda m: None)
    dynamics = list(dynamics or ("particle", "pose", "heuristic"))
    if trials < 1:
        raise ValueError(f"expected --trials >= 1, got {trials}")
    check_run(r=r, max_pushes=max_pushes, observation=observation, flow=flow, oracle=oracle)
    models = {name: dyn.load_model(name, checkpoint_dir) for name in dynamics}  # fail before any work
    t_start = time.perf_counter()
    perception = perception_of_run(oracle, observation, flow)
    flows, flow_errors = {}, {}
    if flow == "dreamed":
        from d2f.pusht.dream import dreamed_flow

        for state in sorted({INITIAL_STATES[k % len(INITIAL_STATES)] for k in range(trials)}):
            try:
                flows[state] = dreamed_flow(state, oracle=oracle)
            except Exception as e:  # noqa: BLE001 - trial isolation: the state's trials record it
                flow_errors[state] = _error(e)
                say(f"dreamed flow of initial state {state} failed: {type(e).__name__}: {e}")
                continue
            f = flows[state]
            say(f"dreamed flow of initial state {state}: {int(f.visible[0].sum())} points, "
                f"{100 * f.visible[-1].sum() / max(f.visible[0].sum(), 1):.0f} % visible at the end")
    out = Path(out) if out else None
    if out:
        out.mkdir(parents=True, exist_ok=True)
        for state, f in flows.items():
            (out / "flows").mkdir(exist_ok=True)
            f.save(out / "flows" / f"state_{state}.npz")
    results = {name: [] for name in models}

    def write(final: bool) -> str:
        table = ablation_table({k: v for k, v in results.items() if v})
        if out:
            from d2f._atomic import write_text_atomic

            doc = {"command": command, "perception": perception, "complete": final,
                   "wall_s": round(time.perf_counter() - t_start, 1), "results": results}
            write_text_atomic(out / "results.json", dumps(doc, indent=1) + "\n")
            write_text_atomic(out / "table.md", table + "\n")
        return table

    for name, model in models.items():
        for k in range(trials):
            state, planner_seed = INITIAL_STATES[k % len(INITIAL_STATES)], seed + k // len(INITIAL_STATES)
            try:
                if state in flow_errors:
                    raise RuntimeError(f"no flow for initial state {state}: {flow_errors[state]['type']}: "
                                       f"{flow_errors[state]['message']}")
                res = run_episode(model, state, planner_seed, r=r, max_pushes=max_pushes, observation=observation, flow=flow,
                                  dreamed=flows.get(state), oracle=oracle)
            except Exception as e:  # noqa: BLE001 - trial isolation: recorded, the ablation goes on
                res = {"initial_state": state, "seed": planner_seed, "success": False, "pushes": 0, "error": _error(e),
                       "observation": observation, "flow": flow, "perception": perception}
            results[name].append({"trial": k, **res})
            if log:
                what = (f"error {res['error']['type']}: {res['error']['message']}" if "error" in res else
                        f"{'success' if res['success'] else 'fail'} after {res['pushes']} pushes "
                        f"({100 * res['position_error']:.1f} cm, {res['angle_error'] * 57.2958:.1f} deg; stop: {res['stop']})")
                log(f"{name} trial {k}: state {state} seed {planner_seed} {what}")
            if out:
                write(False)
    return write(True)
