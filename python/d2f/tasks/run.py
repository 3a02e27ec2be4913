"""One task end to end (issue 6): dreamed video → 3D object flow → grasp → plan → Bullet execution →
the paper's success test, with every artefact written and a summary whose failures are values.

Stages (paper Sec. III): observe I0/D0 from the task camera with the robot out of view; generate the
video (``sim`` dreamer or a file); extract the flow with the offline defaults (the object mask given
by the simulator's segmentation of I0, Lucas–Kanade tracks, rigid mode: PnP poses from D0 and the 2D
tracks; for articulated objects one pose per part, the part labels also from the segmentation, and the
movable-part filter); grasp candidates on the object's masked D0 cloud (up to 20 from the camera, 20
top-down) chosen by the thumb (2 cm), else by the movable points; approach, pre-grasp, grasp with the
fingers closing physically; the rigid-grasp plan from the grasp configuration; release; retreat.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from d2f._atomic import write_bytes_atomic
from d2f.tasks.specs import TaskSpec, handle_position, task_spec

__all__ = ["RunOptions", "run_task"]


@dataclass
class RunOptions:
    """Settings of a run. ``frames``/``fps``: the dreamed video; ``num_points``: flow query points
    (None: the flow default); ``steps``: plan steps; ``rollout_fps``: rollout video rate (0: none);
    ``video``: a file for the ``file`` generator; ``max_evaluations``: optimiser budget."""

    generator: str = "sim"
    video: str | None = None
    frames: int = 40
    fps: float = 10.0
    num_points: int | None = 600
    steps: int = 48
    rollout_fps: float = 10.0
    camera: str = "front"
    max_evaluations: int | None = None
    grip_force: float = 70.0      # [N] per finger (Franka: up to 140 N in all)
    speed: float = 0.3            # fraction of the velocity and acceleration limits the plan is timed at
    write_artifacts: bool = True


def _json(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    return str(o)


class _Failure(Exception):
    """An expected way for a run to end without success; its message is the summary's reason."""

    def __init__(self, stage: str, reason: str):
        super().__init__(reason)
        self.stage, self.reason = stage, reason


def object_labels(world, spec: TaskSpec) -> tuple[list[int], list[int]]:
    """Segmentation ids of the task object, and of its movable link (articulated; else empty)."""
    labels = list(world.segmentation_labels)
    ids = [i for i, lab in enumerate(labels) if lab == spec.object or lab.startswith(spec.object + "/")]
    moving = [i for i, lab in enumerate(labels) if lab == f"{spec.object}/{spec.joint}"] if spec.kind == "articulated" else []
    return ids, moving


def hand_contact_frame(flow_points, flow_visible, thumb, radius: float = 0.05) -> int | None:
    """The first frame at which the thumb comes within ``radius`` of the object's frame-0 points."""
    if thumb is None:
        return None
    p0 = flow_points[0, flow_visible[0]]
    for t, p in enumerate(thumb):
        if np.isfinite(p).all() and len(p0) and np.linalg.norm(p0 - p, axis=1).min() <= radius:
            return t
    return None


def _rigid_residual(a: np.ndarray, b: np.ndarray) -> float:
    """Median distance [m] left after the best rigid motion of points ``a`` (n, 3) onto ``b``."""
    ca, cb = a - a.mean(axis=0), b - b.mean(axis=0)
    U, _, Vt = np.linalg.svd(ca.T @ cb)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    R = Vt.T @ D @ U.T
    return float(np.median(np.linalg.norm(cb - ca @ R.T, axis=1)))


def grasp_window(flow_points, flow_visible, thumb, t_grasp: int, near: float = np.inf, leave: float = 0.03,
                 rigid_tol: float = 0.008):
    """Frames while the hand holds the object: from its grasp frame until the hand leaves the points
    that were within ``near`` of it (default: all; their median distance to the thumb grows by more
    than ``leave`` m), or those points no longer move as one rigid body (median residual of the best
    rigid fit to the grasp frame above ``rigid_tol`` m; fewer than 3 tracked). The rigid-grasp model
    holds only while the hand holds a rigid part (paper Sec. III-C). Returns (start, end), end exclusive."""
    T = flow_points.shape[0]
    if thumb is None or t_grasp is None or not np.isfinite(thumb[t_grasp]).all():
        return 0, T
    d0 = np.linalg.norm(flow_points[0] - thumb[t_grasp], axis=1)
    sel = flow_visible[0] & flow_visible[t_grasp] & (d0 <= near)
    if sel.sum() < 3:
        return t_grasp, T
    ref = np.linalg.norm(flow_points[t_grasp] - thumb[t_grasp], axis=1)
    for t in range(t_grasp + 1, T):
        v = sel & flow_visible[t]
        if v.sum() < 3 or _rigid_residual(flow_points[t_grasp, v], flow_points[t, v]) > rigid_tol:
            return t_grasp, t
        if not np.isfinite(thumb[t]).all():
            continue
        grow = np.linalg.norm(flow_points[t, v] - thumb[t], axis=1) - ref[v]
        if float(np.median(grow)) > leave:
            return t_grasp, t
    return t_grasp, T


def _flow_stages(world, spec: TaskSpec, view, opts: RunOptions, depth_video=None):
    from d2f.flow import FlowOptions, FlowStages, GivenMask, ProvidedDepth

    ids, moving = object_labels(world, spec)
    mask = np.isin(view.seg, ids)
    if not mask.any():
        raise _Failure("flow", f"the {spec.object} is not in the camera's view")
    parts = None
    if depth_video is not None:  # a depth video with the frames: lift the tracks with it
        stages = FlowStages(GivenMask(mask), depth=ProvidedDepth(depth_video))
    else:  # rigid mode: PnP poses from D0 and the 2D tracks, one per part for articulated objects
        if spec.kind == "articulated":
            parts = np.where(np.isin(view.seg, moving), 1, 0).astype(np.int32)
        stages = FlowStages(GivenMask(mask), depth="rigid", parts=parts)
    fo = FlowOptions(n=opts.num_points, seed=0, movable_only=spec.kind == "articulated")
    return stages, fo, mask


def _candidates(world, spec: TaskSpec, view, cam, mask, seed: int):
    import d2f.sim
    from d2f import cloud

    pts, uv = d2f.sim.backproject(view.depth, cam, 1)
    on = mask[uv[:, 1], uv[:, 0]]
    obj = pts[on]
    if len(obj) < 20:
        raise _Failure("grasp", f"only {len(obj)} points of the {spec.object} in D0")
    keep = cloud.voxel_downsample(obj, 0.004, seed=seed)
    obj = obj[keep]
    table = list(world.segmentation_labels).index("table") if "table" in world.segmentation_labels else -1
    seg = view.seg[uv[:, 1], uv[:, 0]]
    other = pts[(~on) & (seg != table) & (seg > 0)]
    if len(other):
        other = other[cloud.voxel_downsample(other, 0.01, seed=seed)]
    cams = np.asarray(cam.T_robot_cam)[:3, 3]
    grasps = cloud.grasp_candidates(obj, camera_position=cams, obstacles=other if len(other) else None,
                                    table_height=0.0, solid_below_surface=spec.solid_below_surface, seeds=600, seed=seed)
    return obj, grasps


def plan_flow(robot, q0, points, visible, steps: int, joint_plan: dict, **options):
    """``d2f.plan.plan_rigid_grasp``; where only its resampling IK fails (a branch jump) while the
    optimisation converged, the plan is timed through the optimiser's own configurations instead
    (continuous by construction; each step within ``joint_plan['velocity_scale']`` of the limits)."""
    from d2f import plan as d2fplan

    p = d2fplan.plan_rigid_grasp(robot, q0, points, visible, steps=steps, joint_plan=joint_plan, **options)
    if p.status != "ik_failed":
        return p
    qs = np.vstack([np.asarray(q0)[None], np.asarray(p.optimisation["q"])])
    dq = np.abs(np.diff(qs, axis=0))
    if dq.max() > 0.35 or not robot.within_limits(qs[-1]):
        return p
    vmax = np.asarray(robot.velocity_limits) * joint_plan.get("velocity_scale", 0.5)
    dt = np.maximum((dq / vmax).max(axis=1) * 1.5, 0.04)
    times = np.r_[0.0, np.cumsum(dt)]
    tcp = np.stack([robot.fk(q) for q in qs])
    meta = dict(p.metadata, joint_plan="the optimiser's configurations (the resampled IK jumped: " + p.message + ")")
    return d2fplan.Plan(times=times, waypoints=qs, tcp_poses=tcp, joint_names=list(robot.joint_names), status="ok",
                        message="", optimisation=p.optimisation, metadata=meta)


def _flip(T: np.ndarray) -> np.ndarray:
    """The same parallel-jaw grasp turned 180° about its approach (fingers swapped)."""
    return T @ np.diag([-1.0, -1.0, 1.0, 1.0])


def run_task(task: str, seed: int = 0, out: str | Path | None = None, options: RunOptions | None = None,
             log=None) -> dict[str, Any]:
    """Runs a task once and returns its summary (also written to ``out/summary.json`` with the
    artefacts when ``out`` is given). Expected failures are values: ``success`` False, ``stage`` and
    ``reason`` set. Raises ValueError only for misuse (unknown task or generator, missing video file)."""
    import d2f
    import d2f.sim
    from d2f.flow import Camera, extract_flow, make_inputs, write_video
    from d2f.tasks.dreamer import SimDreamer
    from d2f.tasks.execute import Driver, IkFailure
    from d2f.tasks.grasp_selection import select_grasp
    from d2f.video import FileGenerator, prompt_for

    spec = task_spec(task)
    opts = options or RunOptions()
    handle = None if spec.kind == "rigid" else handle_position(spec, d2f.sim.scene_path(spec.scene))
    if opts.generator not in ("sim", "file"):
        raise ValueError(f"unknown video generator {opts.generator!r}; expected 'sim' or 'file'")
    if opts.generator == "file" and not opts.video:
        raise ValueError("the 'file' video generator needs --video PATH")
    if opts.generator == "file" and not Path(opts.video).exists():
        raise ValueError(f"no video at {opts.video}")
    out = Path(out) if out is not None else None
    say = log or (lambda msg: None)
    timings: dict[str, float] = {}
    summary: dict[str, Any] = {"task": spec.name, "title": spec.title, "seed": int(seed), "success": False,
                               "metric": None, "metric_name": None, "stage": None, "reason": None,
                               "options": asdict(opts), "timings_s": timings, "artifacts": {}, "provenance": {}}
    t_start = time.perf_counter()
    world = d2f.sim.World.from_scene(spec.scene, seed)
    robot = d2f.RobotModel.from_urdf(d2f.robots.path("franka_panda"), "panda_link0", "panda_grasptarget")
    cam = world.camera(opts.camera)
    driver = Driver(world, robot, cam, opts.rollout_fps if (out is not None and opts.write_artifacts) else 0.0)

    def stage(name):
        class _S:
            def __enter__(self):
                self.t = time.perf_counter()
                say(f"[{spec.name} seed {seed}] {name} ...")

            def __exit__(self, *exc):
                timings[name] = round(time.perf_counter() - self.t, 3)
        return _S()

    def artefact(name: str, write):
        if out is not None and opts.write_artifacts:
            path = out / name
            write(path)
            summary["artifacts"][name.split(".")[0]] = str(path)

    try:
        # --- observe: I0, D0 without the robot in view (paper Sec. III-B)
        world.set_visible("robot", False)
        view = world.render(cam)
        world.set_visible("robot", True)
        rgb0, depth0 = view.rgb.copy(), view.depth.copy()
        fcam = Camera.of(cam)
        T_base = np.asarray(world.robot_base_pose)

        with stage("video"):
            prompt = prompt_for(spec.name)
            gen = SimDreamer(spec, seed, frames=opts.frames, fps=opts.fps, camera=opts.camera) if opts.generator == "sim" \
                else FileGenerator(opts.video)
            video = gen.generate(prompt, rgb0)
            summary["provenance"]["video"] = video.provenance
            summary["prompt"] = video.prompt
        artefact("video.mp4", lambda p: write_video(p, video.frames, video.fps))

        with stage("flow"):
            dv = getattr(video, "depth", None)
            stages, fopts, mask = _flow_stages(world, spec, view, opts, dv)
            inputs = make_inputs(video.frames, rgb0, depth0, fcam, fps=video.fps, instruction=prompt, object_name=spec.object,
                                 depth_video=dv)
            flow = extract_flow(inputs, stages, fopts)
            flow.thumb = None if video.thumb is None else np.asarray(video.thumb, dtype=np.float64)
            flow.provenance["mask"] = "given: the simulator's segmentation of I0 (the offline default localiser)"
            if stages.parts is not None:
                flow.provenance["parts"] = "rigid-mode parts from the segmentation of I0 (movable link vs the rest)"
            flow.provenance["thumb"] = "reported by the video generator" if video.thumb is not None else "none"
            summary["provenance"]["flow"] = {k: flow.provenance.get(k) for k in
                                             ("backends", "mask", "parts", "thumb", "num_points", "visible_fraction", "timings_s")}
        artefact("flow.npz", flow.save)
        if not flow.visible[0].any():
            raise _Failure("flow", "the flow has no point visible at frame 0: nothing to attach to the gripper")
        if flow.visible[1:].sum() == 0:
            raise _Failure("flow", "the flow has no visible point after frame 0: no motion to follow")

        with stage("grasp"):
            # articulated: on the movable part's cloud (the part mask of the movable-part filter), the
            # rest of the object an obstacle; candidates on the whole cloud are blocked by the base
            gmask = mask if spec.kind == "rigid" else np.isin(view.seg, object_labels(world, spec)[1])
            obj_cloud, grasps = _candidates(world, spec, view, cam, gmask, seed)
            if not grasps:
                raise _Failure("grasp", "no collision-free grasp candidate on the object")
            centers = np.array([np.asarray(g.pose)[:3, 3] for g in grasps])
            movable = flow.points[0, flow.visible[0] & flow.movable] if spec.kind == "articulated" else flow.points[0, flow.visible[0]]
            try:
                choice = select_grasp(centers, thumb=flow.thumb, movable_points=movable, tie_m=0.005)
            except ValueError as e:
                raise _Failure("grasp", f"grasp selection: {e}") from None
            G = np.linalg.solve(T_base, np.asarray(grasps[choice.index].pose))
            width = float(grasps[choice.index].width)
            summary["grasp"] = {"candidates": len(grasps), "index": choice.index, "reason": choice.reason,
                                "timestep": choice.timestep, "distance_m": round(choice.distance, 4), "width_m": round(width, 4),
                                "view": str(grasps[choice.index].view.name), "pose": G.round(5).tolist()}

        # the part of the flow while the hand holds the object: from its grasp frame to its release
        t_hand = choice.timestep if choice.timestep is not None else hand_contact_frame(flow.points, flow.visible, flow.thumb)
        t0, t1 = grasp_window(flow.points, flow.visible, flow.thumb, t_hand)
        keep = np.r_[0, np.arange(max(t0, 1), t1)]
        points, visible = flow.points[keep], flow.visible[keep]
        summary["flow_window"] = {"frames": [int(t0), int(t1)], "of": int(flow.num_frames)}
        points = (points - T_base[:3, 3]) @ T_base[:3, :3]  # robot base frame (the shipped scenes: identity)

        kw = {} if opts.max_evaluations is None else {"max_evaluations": opts.max_evaluations}
        jp = {"velocity_scale": opts.speed, "acceleration_scale": opts.speed}

        with stage("approach"):
            # the two ways to hold the chosen grasp (fingers swapped): the one whose flow-following plan
            # from the grasp works (kinematically, before moving), then the nearer pre-grasp. If neither
            # does, the next grasps the thumb also picks (within 2 cm of it at that frame, nearest first).
            q_home = np.asarray(world.robot_q)
            alternatives = [choice.index]
            if choice.reason == "thumb":
                d = np.linalg.norm(centers - flow.thumb[choice.timestep], axis=1)
                alternatives += [int(i) for i in np.argsort(d) if d[i] <= 0.02 and i != choice.index][:4]
            best = None
            # IK seeds: the start, and a few arm postures with the wrist and elbow elsewhere in their
            # range (the 7th degree of freedom decides how far the wrist can turn with the part)
            facing = q_home.copy()
            facing[0] = np.arctan2(G[1, 3], G[0, 3])  # the shoulder turned towards the grasp
            moves = ([0, 0, 0, 0.4, 0, -0.8, 0], [0, 0, 0.6, 0, -0.6, -0.5, 0], [0, 0, -0.6, 0, 0.6, -0.5, 0])
            seeds = [q_home, facing] + [base + np.asarray(d) for base in (q_home, facing) for d in moves]
            poses = {i: np.linalg.solve(T_base, np.asarray(grasps[i].pose)) for i in alternatives}
            for gi, cand, seed_q in [(i, c, q) for i in alternatives for q in seeds for c in (poses[i], _flip(poses[i]))]:
                if best is not None and best[0] < 1.0 and gi != best[4]:
                    break  # a working plan for an earlier grasp
                pre = cand.copy()
                pre[:3, 3] -= 0.10 * cand[:3, 2]
                try:
                    q_pre = driver.ik(pre, seed_q)
                    q_g = driver.ik(cand, q_pre)
                except IkFailure:
                    continue
                try:
                    trial = plan_flow(robot, q_g, points, visible, opts.steps, jp, **kw)
                    plan_ok, err = trial.success, float(np.nanmean(trial.optimisation["mean_point_error"]))
                except ValueError:
                    trial, plan_ok, err = None, False, np.inf
                cost = (0.0 if plan_ok else 100.0) + err + 0.01 * float(np.abs(q_pre - q_home).sum())
                if best is None or cost < best[0]:
                    best = (cost, cand, pre, q_pre, gi, q_g, trial if plan_ok else None)
                if plan_ok and err < 0.01:
                    break
            if best is None:
                raise _Failure("approach", "the chosen grasp is unreachable (no IK solution for it or its pre-grasp)")
            _, G, pre, q_pre, gi, q_g_planned, trial_plan = best
            if gi != choice.index:
                width = float(grasps[gi].width)
                summary["grasp"].update(index=gi, pose=G.round(5).tolist(), width_m=round(width, 4),
                                        note="the thumb's nearest grasp had no working plan; the next nearest within 2 cm")
            world.gripper_open(min(0.08, width), 0.6)  # the candidate's width has its clearance
            driver.move_joints(q_pre)
            driver.line(pre, G, q_pre, steps=6, duration=1.0)
            g = world.gripper_close(opts.grip_force, 0.6)
            driver.step(24)
            if world.gripper_width < 0.004:
                raise _Failure("grasp", f"the fingers closed on nothing (width {1000 * world.gripper_width:.1f} mm)")
            summary["grasp"]["closed_width_m"] = round(float(g.width), 4)
            tcp_held = driver.tcp()
            held_ref = _held_point(world, spec, tcp_held, handle)

        with stage("plan"):
            q0 = np.asarray(world.robot_q)
            try:
                p = plan_flow(robot, q0, points, visible, opts.steps, jp, **kw)
                if not p.success and trial_plan is not None and np.abs(q0 - q_g_planned).max() < 0.05:
                    # the plan from the commanded grasp configuration (the measured one differs by the
                    # tracking error only)
                    p = trial_plan
                    p.metadata["planned_from"] = "the commanded grasp configuration"
            except ValueError as e:
                raise _Failure("plan", str(e)) from None
            summary["plan"] = {"status": p.status, "message": p.message, "waypoints": int(len(p.times)),
                               "duration_s": round(p.duration, 3), "optimisation": {k: p.optimisation[k] for k in
                                                                                   ("status", "iterations", "solve_time", "cost")}}
            summary["plan"]["mean_point_error_m"] = float(np.nanmean(p.optimisation["mean_point_error"]))
        artefact("plan.npz", p.save)
        if not p.success:
            raise _Failure("plan", f"planning failed ({p.status}): {p.message}")

        with stage("execute"):
            driver.follow(p.trajectory, settle=0.25)
            tcp_end = driver.tcp()
            lost = _held_point(world, spec, tcp_end, handle)
            slip = float(np.linalg.norm(lost - held_ref))
            summary["execution"] = {"max_tracking_error_rad": round(driver.max_tracking_error, 4),
                                    "tcp_error_m": round(float(np.linalg.norm(tcp_end[:3, 3] - (T_base @ p.tcp_poses[-1])[:3, 3])), 4),
                                    "slip_m": round(slip, 4), "gripper_width_m": round(float(world.gripper_width), 4)}
            lost_grasp = slip > 0.03 or world.gripper_width < 0.004
            world.gripper_open(min(0.08, width), 0.4)  # no wider than it came in: a finger behind a handle would push the part back
            # retreat: back out along the approach, then up (clear of a door that falls open); a
            # step the IK cannot do straight is skipped
            back = driver.tcp()
            done = []
            for offset in (-0.06 * back[:3, 2], np.array([0.0, 0.0, 0.06]), -0.06 * back[:3, 2], np.array([0.0, 0.0, 0.06])):
                away = driver.tcp()
                away[:3, 3] += offset
                try:
                    driver.line(driver.tcp(), away, np.asarray(world.robot_q), steps=6, duration=0.5)
                    done.append(True)
                except IkFailure:
                    done.append(False)
            if not any(done):  # no straight way out: lift the arm back with the shoulder
                q_now = np.asarray(world.robot_q)
                driver.move_joints(np.clip(q_now + [0.0, -0.35, 0.0, 0.0, 0.0, 0.0, 0.0], robot.lower, robot.upper))
            summary.setdefault("execution", {})["retreat_steps_done"] = int(sum(done))
            driver.step(int(1.0 / world.timestep))
            if lost_grasp:
                summary["execution"]["lost_grasp"] = True
    except _Failure as f:
        summary["stage"], summary["reason"] = f.stage, f.reason
    except IkFailure as e:
        summary["stage"], summary["reason"] = "approach", str(e)
    except FloatingPointError as e:
        summary["stage"], summary["reason"] = "execute", str(e)

    result = world.success()
    summary["success"] = bool(result.success)
    summary["metric"], summary["metric_name"] = _metric(spec, result)
    summary["judge"] = result.message
    if not result.success and summary["reason"] is None:
        summary["stage"] = "execute"
        summary["reason"] = ("lost the grasp while following the flow; " if summary.get("execution", {}).get("lost_grasp")
                             else "") + f"task not achieved: {result.message}"
    timings["total"] = round(time.perf_counter() - t_start, 3)
    if out is not None:
        if opts.write_artifacts and driver.frames:
            write_video(out / "rollout.mp4", np.stack(driver.frames), opts.rollout_fps)
            summary["artifacts"]["rollout"] = str(out / "rollout.mp4")
        write_bytes_atomic(out / "summary.json", json.dumps(summary, indent=2, default=_json).encode())
    return summary


def _held_point(world, spec: TaskSpec, tcp: np.ndarray, handle=None) -> np.ndarray:
    """The grasped thing (the body's origin; the part's handle) in the TCP frame (for slip checks)."""
    if spec.kind == "rigid":
        p = np.asarray(world.body_pose(spec.object))[:, 3]
    else:
        p = np.asarray(world.link_pose(spec.object, spec.joint)) @ np.r_[handle, 1.0]
    return np.linalg.solve(tcp, p)[:3]


def _metric(spec: TaskSpec, result) -> tuple[float, str]:
    if spec.name == "open_oven":
        return round(float(np.degrees(result.value)), 2), "door angle [deg]"
    if spec.name == "open_drawer":
        return round(100.0 * float(result.value), 2), "drawer opening [% of travel]"
    return round(100.0 * float(result.value), 2), "bread to bowl axis [cm]"
