"""Push-T episodes and the dynamics ablation (paper Sec. IV, Table "Dynamics model ablation": 10
initial states x 10 seeds).

Observation and flow modes are named in every result:

* ``observation="sim-state"`` (privileged): the scene's particles are observed once from the four
  rendered cameras, then after each push the T's are moved by the T's simulator pose — standing in
  for the paper's online CoTracker3 tracking lifted with depth (and for re-observing the scene the
  particle model takes as input).
* ``observation="tracked"`` (the paper's way): the T's pose is registered once, at the start; during
  every push the task camera is rendered at 30 fps, the flow's points are tracked through it and lifted
  with the final depth, and the T's planar motion fitted to them carries the points
  (`d2f.pusht.track`); the particle model gets freshly observed scene particles.
* ``observation="rendered"``: after every push the scene is rendered again from the four cameras;
  the T's pose is registered to its segmented points (`d2f.pusht.observe.estimate_pose`, the
  renderer's segmentation standing in for SAM 2) and carries the T's particles; the particle model
  gets the freshly observed scene particles. Only the success test reads the simulator.
* ``flow="dreamed"`` (the default): the 3D object flow extracted by `d2f.flow` from the Push-T dream
  (`d2f.pusht.dream`: the T sliding and rotating to the goal, rendered from the task camera, tracked
  by Lucas–Kanade and lifted with the dream's depth). The planner follows the flow's own points,
  visible at frame 0: their block-frame positions come from the T's pose observed at the start, and
  after every push they are carried by the T's observed pose (simulator's or registered) — standing
  in for the paper's online CoTracker3 tracking of the same points.
* ``flow="scripted-sim-state"`` (privileged): the 3D object flow is the T's particles carried along a
  straight-line pose interpolation from the initial to the goal pose (translation and shortest yaw
  together), for fast ablations without perception.
"""

from __future__ import annotations

import time

import numpy as np

from d2f.pusht.dynamics import DynamicsModel
from d2f.pusht.particles import observe_particles
from d2f.pusht.planner import LOOKAHEAD, plan_push
from d2f.pusht.shape import TShape, pose2d, pose_from_2d, wrap_angle

__all__ = ["INITIAL_STATES", "ablation_table", "prediction_error", "run_episode", "scripted_flow"]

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


def run_episode(model: DynamicsModel, initial_state: int, seed: int, *, scene="push_t", r: int = 100,
                max_pushes: int = 30, lookahead: int = LOOKAHEAD, frames: int = 60,
                observation: str = "rendered", flow: str = "dreamed", dreamed=None, on_push=None) -> dict:
    """One Push-T trial (observation ``sim-state`` or ``rendered``, flow ``dreamed`` or
    ``scripted-sim-state``; see the module doc). ``dreamed``: the `d2f.flow.ObjectFlow` of this initial
    state when already extracted (`d2f.pusht.dream.dreamed_flow`); ``frames`` is the scripted flow's
    length; ``on_push(world, record)``, if given, is called before the first push (record None) and
    after each push with that push's record.

    Returns the outcome with ``steps``: per push its parameters, predicted cost [m], t*, subgoal frame
    and the T's true pose (x, y, yaw) after it."""
    import d2f.sim
    from d2f.pusht.observe import estimate_pose, t_points

    if observation not in OBSERVATIONS:
        raise ValueError(f"expected observation in {OBSERVATIONS}, got {observation!r}")
    if flow not in FLOWS:
        raise ValueError(f"expected flow in {FLOWS}, got {flow!r}")
    rendered = observation in ("rendered", "tracked")
    shape = TShape.from_scene(scene)
    world = d2f.sim.World.from_scene(scene, seed=initial_state)

    def pose_now() -> np.ndarray:  # the initial pose, and after each push in the rendered/sim-state modes
        if rendered:
            return pose_from_2d(estimate_pose(t_points(world, shape), shape))
        return np.asarray(world.body_pose("tblock"))

    T0 = pose_now()
    obs = observe_particles(world, shape, seed=seed)
    if flow == "dreamed":
        if dreamed is None:
            from d2f.pusht.dream import dreamed_flow

            dreamed = dreamed_flow(initial_state, scene=scene)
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
    if observation == "tracked":
        from d2f.pusht.track import PushTracker

        tracker = PushTracker(world)
    res = world.success()
    if on_push is not None:
        on_push(world, None)
    while not res.success and pushes < max_pushes:
        T = T0
        if tracker is None and pushes > 0:
            T = pose_now()
            xyz = _transform(T, body)  # the T's points carried by its pose (simulator's or registered)
        if hasattr(model, "observe"):  # the particle model's view of the scene
            if rendered:
                model.observe(obs if pushes == 0 else observe_particles(world, shape, seed=seed + pushes))
            else:  # moved like the T's points (privileged)
                model.observe(_moved(obs, T @ np.linalg.inv(T0)))
        t = time.perf_counter()
        step = plan_push(model, xyz, points, vis, shape, body_points=body, r=r, lookahead=lookahead,
                         seed=int(rng.integers(2 ** 31)))
        plan_s += time.perf_counter() - t
        if tracker is not None:
            tr = tracker.push(step.push, xyz)
            xyz, lost = tr.xyz, lost + (not tr.ok)
        else:
            step.push.execute(world)
        pushes += 1
        res = world.success()
        steps.append({"push": [round(float(v), 5) for v in step.push.as_array()], "cost": round(step.cost, 5),
                      "t_star": step.t_star, "subgoal": step.subgoal,
                      "pose_after": [round(float(v), 5) for v in pose2d(np.asarray(world.body_pose("tblock")))]})
        if on_push is not None:
            on_push(world, steps[-1])
    return {"initial_state": initial_state, "seed": seed, "success": bool(res.success), "pushes": pushes,
            "position_error": float(res.value), "angle_error": float(res.value2),
            "plan_s_per_push": plan_s / max(pushes, 1), "observation": observation, "flow": flow,
            "flow_frames": int(points.shape[0]), "steps": steps,
            **({"tracking_failures": lost} if tracker is not None else {})}


def ablation_table(results: dict[str, list[dict]]) -> str:
    """A markdown table: one row per dynamics model over its trials."""
    def named(key, privileged):
        modes = sorted({r[key] for rs in results.values() for r in rs})
        return ", ".join(f"{m} (privileged)" if m == privileged else m for m in modes)

    lines = [f"Push-T dynamics ablation (observation: {named('observation', 'sim-state')}; "
             f"flow: {named('flow', 'scripted-sim-state')})",
             "", "| dynamics | success | mean pushes | median pos err [cm] | median angle err [deg] | plan s/push |",
             "|---|---|---|---|---|---|"]
    for name, rs in results.items():
        ok = sum(r["success"] for r in rs)
        lines.append(f"| {name} | {ok}/{len(rs)} | {np.mean([r['pushes'] for r in rs]):.1f} | "
                     f"{100 * np.median([r['position_error'] for r in rs]):.1f} | "
                     f"{np.degrees(np.median([r['angle_error'] for r in rs])):.1f} | "
                     f"{np.mean([r['plan_s_per_push'] for r in rs]):.3f} |")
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
