"""One task end to end in simulation (issues 6 and 12): observe → video → flow → grasp → approach →
plan → execute → judge, with every artefact written and a summary whose failures are values.

The perception boundary (issue 12): the pipeline reads only the `d2f.observation.Observation` of
the task camera (I0, D0, the calibrated camera, joints, gripper) — `d2f.sim.robot.observe` — and the
video. The simulator's truth (`d2f.sim.oracle.SimOracle`) goes only to the dreamer (the stand-in for
a video model, `d2f.tasks.dreamer`), to the judge (`d2f.tasks.judge`), and to the user's one click
(the object's visible centre, standing in for a person's click; named so in the summary).
``RunOptions.oracle`` keeps the older shortcuts as a named upper bound (`d2f.tasks.oracle`).

Stages (paper Sec. III): the object from the click grown over D0 (`d2f.flow.localize.DepthRegion`);
the dream (``sim`` dreamer or a file); the flow in rigid mode (PnP against D0 per part, the parts by
the movable-part filter) or from the dream's relative depth aligned to D0; grasp candidates on D0
inside the mask (the movable part's pixels for an articulated object), obstacles D0 minus the object
minus the RANSAC table plane; the thumb (mediapipe) or the movable part chooses; approach, pre-grasp,
grasp with the fingers closing physically; the rigid-grasp plan; release; retreat; the judge.
"""

from __future__ import annotations

import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from d2f._json import write_json_atomic
from d2f.pipeline.clearance import RobotClearance
from d2f.pipeline.plan import (INTERFACES, MODEL_MIN_CONFIDENCE, grasp_plans, grasp_rolls, grasp_tilts, grasp_window, hand_contact_frame, plan_flow,
                              plan_longest, rigid_inliers, seen_prefix, trusted_joint)
from d2f.tasks.judge import Judge
from d2f.tasks.specs import TaskSpec, task_spec

__all__ = ["RunOptions", "grasp_window", "hand_contact_frame", "plan_flow", "run_task"]


@dataclass
class RunOptions:
    """Settings of a run. ``frames``/``fps``: the dreamed video; ``num_points``: flow query points
    (None: the flow default); ``steps``: plan steps; ``rollout_fps``: rollout video rate (0: none);
    ``video``: a file for the ``file`` generator; ``optimizer``: the flow-tracking solver
    (``"lm"``, ``"lbfgs"``, …); ``max_evaluations``: its budget;
    ``oracle``: simulator truth stands in for perception (an upper bound, named in the summary);
    ``depth``: ``"auto"`` (the video's relative depth aligned to D0 when it has one — the sim dreamer's
    does — else rigid mode), ``"video"`` or ``"rigid"`` (PnP of the tracks against D0);
    ``hand``: look for the hand's thumb with mediapipe; ``scene``: a scene file instead of the task's.

    ``generator``: ``"sim"`` (the dreamer), ``"file"`` or a video model (``"wan"``, ``"cogvideox"``,
    ``"ltx"``: `d2f.video.diffusion`, ``video_model`` picking the variant, weights from ``models_dir``;
    ``video_steps``/``video_guidance``/``video_max_area`` override the model's defaults; ``frames`` is
    rounded to the model's rule). ``candidates``: K videos from seeds ``video_seed`` + k (None: the scene
    seed for the dreamer, 0 for a model), each through the flow and its health check; the best usable
    one is kept (issue 18; the summary's ``provenance.video_candidates`` says why each other was not).
    ``dream_failure_candidates``: the candidates whose dream ``dream_failure`` spoils (None: all).
    ``interface``: how the video becomes motion (issue 16, the paper's Table "Comparisons of
    intermediate representations"): ``"flow"`` (ours: the rigid-grasp flow-tracking optimisation),
    ``"avdc"`` (`d2f.plan.avdc`) or ``"rigvid"`` (`d2f.plan.rigvid`): rigid transforms played back."""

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
    oracle: bool = False
    depth: str = "auto"
    hand: bool = True
    scene: str | None = None
    force: bool = False           # plan even from a flow its health check calls unusable
    dream_failure: str | None = None  # the sim dreamer's video goes wrong on purpose (issue 13): morph | hallucinate | camera
    tracker: str | None = None    # d2f.flow.track.make_tracker name (None: the offline default, the real-video tracker)
    video_seed: int | None = None  # the first candidate's video seed (None: the scene seed for sim, 0 for a model)
    candidates: int = 1           # videos generated; the best usable one by flow health is kept
    dream_failure_candidates: list | None = None  # which candidates dream_failure spoils (None: every one)
    video_model: str | None = None   # d2f.video.diffusion.MODELS key (None: the generator's default)
    models_dir: str | None = None    # the video model's weights folder (None: $D2F_MODELS_DIR)
    video_steps: int | None = None   # denoising steps (None: the model's default)
    video_guidance: float | None = None  # classifier-free guidance (None: the model's default)
    video_max_area: int | None = None    # the model's frame area [px^2] (None: the model's; smaller needs less memory)
    optimizer: str = "lm"         # the flow-tracking solver (RigidGraspOptions.algorithm): lm, lbfgs, … (issue 19)
    interface: str = "flow"       # flow (ours) | avdc | rigvid: d2f.pipeline.plan.INTERFACES (issue 16)
    compliant: bool = True        # a part followed by its joint model is pulled compliantly (d2f.tasks.compliant); False: the rigid plan


GENERATORS = ("sim", "file", "wan", "cogvideox", "ltx")


def _tracker_name(name: str | None) -> str:
    from d2f.flow.track import DEFAULT_TRACKER

    return name or DEFAULT_TRACKER


GRASP_CLEARANCE = 0.008  # [m] each side: d2f::cloud::GraspOptions::clearance, in the candidates' widths
PINCH_SHARE = 0.6  # a grasp closing to under this share of the object's width there has pinched an edge
APPROACH_BLOCKED_M = 0.025  # [m] the TCP this far short of the grasp along its approach: the hand was stopped
# (the Franka's finger pads are about 2 cm long: a hand pressed onto the top of a bar closes on it still)


class _Failure(Exception):
    """An expected way for a run to end without success; its message is the summary's reason."""

    def __init__(self, stage: str, reason: str):
        super().__init__(reason)
        self.stage, self.reason = stage, reason


def _perception(opts: RunOptions, click=None):
    from d2f.pipeline.summary import Perception

    if opts.oracle:
        from d2f.tasks.oracle import ORACLE_PERCEPTION

        return Perception(**ORACLE_PERCEPTION)
    return Perception(oracle=False, localizer="depth-region: the click grown over D0 above the RANSAC table plane",
                      depth="rigid: PnP of the 2D tracks against D0, per part (movable-part filter)" if opts.depth == "rigid"
                      else "video: the dream's relative depth video, scale-and-shift aligned to D0 (rigid PnP for a video without one)",
                      hand="mediapipe on the video's frames; else the nearest grasp to the movable part" if opts.hand
                      else "none: the nearest grasp to the movable part",
                      grasp_cloud="D0 inside the localised mask (its moving part's pixels by the movable-part filter)",
                      obstacles="D0 minus the object minus the RANSAC table plane (PCL)",
                      click=None if click is None else f"({click[0]}, {click[1]}): the user's click, played by the oracle "
                                                       "(the object's visible centre); nothing else of its mask",
                      tracker=_tracker_name(opts.tracker))


def run_task(task: str, seed: int = 0, out: str | Path | None = None, options: RunOptions | None = None,
             log=None) -> dict[str, Any]:
    """Runs a task once and returns its summary (a `d2f.pipeline.summary.RunSummary` as a dict, also
    written to ``out/summary.json`` with the artefacts when ``out`` is given). Expected failures are
    values: ``success`` False, ``stage`` and ``reason`` set. Raises ValueError only for misuse
    (unknown task or generator, missing video file)."""
    import d2f
    import d2f.sim
    from d2f.flow import write_video
    from d2f.flow.viz import plot_flow_3d
    from d2f.pipeline.summary import RunSummary
    from d2f.plan.viz import plot_plan
    from d2f.sim.oracle import SimOracle
    from d2f.sim.robot import observe
    from d2f.tasks.dreamer import SimDreamer
    from d2f.tasks.compliant import pull_about_joint
    from d2f.tasks.execute import Driver, IkFailure
    from d2f.video import FileGenerator, prompt_for

    spec = task_spec(task)
    opts = options or RunOptions()
    if opts.generator not in GENERATORS:
        raise ValueError(f"unknown video generator {opts.generator!r}; expected one of {', '.join(GENERATORS)}")
    if not 1 <= int(opts.candidates) <= 64:
        raise ValueError(f"expected 1 to 64 candidates, got {opts.candidates}")
    if opts.generator == "file" and opts.candidates > 1:
        raise ValueError("a file is one video: --candidates needs a generator (sim, wan, cogvideox, ltx)")
    if opts.dream_failure_candidates is not None and (opts.dream_failure is None or opts.generator != "sim"):
        raise ValueError("dream_failure_candidates names the sim dreamer's candidates that dream_failure spoils: "
                         "it needs the sim generator and a dream_failure")
    if opts.dream_failure_candidates is not None and not all(0 <= int(k) < opts.candidates
                                                             for k in opts.dream_failure_candidates):
        raise ValueError(f"expected dream_failure_candidates in 0..{opts.candidates - 1}, got {list(opts.dream_failure_candidates)}")
    model_gen = None
    if opts.generator in ("wan", "cogvideox", "ltx"):
        from d2f.video.diffusion import make_generator

        # checks the weights folder now: bad input before any world is built or file written
        model_gen = make_generator(opts.generator, opts.models_dir, model=opts.video_model, frames=opts.frames,
                                   steps=opts.video_steps, guidance=opts.video_guidance, max_area=opts.video_max_area)
    if opts.generator == "file" and not opts.video:
        raise ValueError("the 'file' video generator needs --video PATH")
    if opts.generator == "file" and not Path(opts.video).exists():
        raise ValueError(f"no video at {opts.video}")
    if opts.interface not in INTERFACES:
        raise ValueError(f"expected interface one of {', '.join(INTERFACES)}, got {opts.interface!r}")
    if opts.depth not in ("auto", "rigid", "video"):
        raise ValueError(f"expected depth 'auto', 'rigid' or 'video', got {opts.depth!r}")
    scene = opts.scene or spec.scene
    out = Path(out) if out is not None else None
    say = log or (lambda msg: None)
    S = RunSummary(task=spec.name, title=spec.title, seed=int(seed), perception=_perception(opts), options=asdict(opts))
    t_start = time.perf_counter()
    world = d2f.sim.World.from_scene(scene, seed)
    oracle = SimOracle(world, opts.camera)
    robot = d2f.RobotModel.from_urdf(d2f.robots.path("franka_panda"), "panda_link0", "panda_grasptarget")
    driver = Driver(world, robot, world.camera(opts.camera), opts.rollout_fps if (out is not None and opts.write_artifacts) else 0.0)

    def stage(name):
        class _S:
            def __enter__(self):
                self.t = time.perf_counter()
                say(f"[{spec.name} seed {seed}] {name} ...")

            def __exit__(self, *exc):
                S.timings_s[name] = round(time.perf_counter() - self.t, 3)
        return _S()

    def artefact(name: str, write, key: str | None = None):
        if out is not None and opts.write_artifacts:
            path = out / name
            write(path)
            S.artifacts[key or name.split(".")[0]] = str(path)

    def warn(msg: str):
        S.warnings.append(msg)
        print(f"d2f: warning: {msg}", file=sys.stderr)

    judge = Judge(oracle, spec, scene)
    try:
        # --- observe: I0, D0 without the robot in view (paper Sec. III-B), calibrated to the base
        prompt = prompt_for(spec.name)
        with stage("observe"):
            obs = observe(world, opts.camera, prompt)
        if out is not None and opts.write_artifacts:  # I0.png, D0.npy, camera.json: the view d2f view shows
            S.artifacts.update({f"observation_{k}": v for k, v in obs.save(out).items()})

        def generator(k: int):
            """The generator of candidate k (its seed the first one's + k)."""
            base = opts.video_seed if opts.video_seed is not None else (seed if opts.generator == "sim" else 0)
            if opts.generator == "sim":
                depth_kind = "metric" if opts.oracle else ("none" if opts.depth == "rigid" else "relative")
                spoil = opts.dream_failure_candidates is None or k in opts.dream_failure_candidates
                return SimDreamer(spec, seed, frames=opts.frames, fps=opts.fps, camera=opts.camera, scene=scene,
                                  oracle=oracle, depth=depth_kind, report_thumb=opts.oracle,
                                  failure=opts.dream_failure if spoil else None, dream_seed=base + k)
            if model_gen is not None:
                model_gen.seed = base + k
                return model_gen
            return FileGenerator(opts.video)

        # K candidate videos, each through the flow and its health check; the best usable one is kept
        tried = []
        for k in range(int(opts.candidates)):
            with stage("video" if k == 0 else f"video_{k}"):
                video = generator(k).generate(prompt, obs.rgb)
            # a model's frames show a central crop of I0 at I0's scale: the flow sees that crop of I0, D0, K
            obs_k = obs.cropped(video.crop) if video.crop is not None else obs
            warn_k = warn if opts.candidates == 1 else (lambda msg, k=k: warn(f"candidate {k}: {msg}"))
            with stage("flow" if k == 0 else f"flow_{k}"):
                try:
                    result, failure = _flow(obs_k, video, spec, oracle, opts, S, warn_k, crop=video.crop), None
                except _Failure as f:
                    result, failure = None, f
            tried.append(_Candidate(k, video, obs_k, result, failure))
        best, S.provenance["video_candidates"] = _choose_candidate(tried, opts)
        if best.obs is not obs and out is not None and opts.write_artifacts:
            # a model's crop: the view the flow, the grasps and the plan read is the crop of I0, D0 and K
            S.artifacts.update({f"observation_{k}": v for k, v in best.obs.save(out).items()})
        video, obs = best.video, best.obs
        S.provenance["video"] = video.provenance
        S.prompt = video.prompt
        artefact("video.mp4", lambda p: write_video(p, video.frames, video.fps))
        for c in tried:
            if c is not best:
                artefact(f"video.candidate{c.index}.mp4", lambda p, c=c: write_video(p, c.video.frames, c.video.fps),
                         key=f"video_candidate{c.index}")
        if best.failure is not None:
            raise best.failure
        flow, mask, oracle_masks = best.result
        if not opts.oracle:
            S.provenance["flow"] = best.flow_provenance
        artefact("flow.npz", flow.save)
        artefact("flow_3d.png", lambda path: plot_flow_3d(path, flow), key="flow_plot")
        health = flow.provenance.get("health")
        if health is not None:
            S.provenance["flow_health"] = health
            artefact("flow.health.json", lambda p: write_json_atomic(p, health), key="flow_health")
            if not health["usable"] and not opts.force:
                why = "; ".join(f"{k}: {c['reason']}" for k, c in health["checks"].items() if c["severity"] == "reject")
                raise _Failure("flow", f"the flow is unusable ({why}); --force plans from it anyway")
        if not flow.visible[0].any():
            raise _Failure("flow", "the flow has no point visible at frame 0: nothing to attach to the gripper")
        if flow.visible[1:].sum() == 0:
            raise _Failure("flow", "the flow has no visible point after frame 0: no motion to follow")

        with stage("grasp"):
            grasps, articulated = _grasps(obs, flow, mask, spec, opts, oracle_masks, seed)
            S.grasp = {"candidates": len(grasps), "index": grasps.chosen, "reason": grasps.reasons[0],
                       "order": grasps.order, **grasps.info}
        artefact("grasps.json", grasps.save)

        # the part of the flow while the hand holds the object: from its grasp frame to its release
        # (without --oracle the thumb is mediapipe's guess: it may start the window, only rigidity ends it)
        t_hand = grasps.info.get("timestep")
        if t_hand is None:
            t_hand = hand_contact_frame(flow.points, flow.visible, flow.thumb)
        # the held part moves rigidly: tracks that slid off it (onto the hand, the background) are not
        # followed, nor do they end the grasp window (without --oracle)
        if spec.kind == "cloth":  # the grasped region (points near the pinch) drives the plan (paper Sec. III-C)
            from d2f.pipeline.grasp import pinch_region

            region_points, region_vis, (t0, t1) = pinch_region(flow, grasps.poses[grasps.chosen][:3, 3])
            fvis = flow.visible  # a baseline interface reads the whole flow
        else:
            fvis = flow.visible if opts.oracle else rigid_inliers(flow.points, flow.visible)
            t0, t1 = grasp_window(flow.points, fvis, flow.thumb if opts.oracle else None, t_hand)
            region_points, region_vis = flow.points, fvis
        keep = np.r_[0, np.arange(max(t0, 1), t1)]
        points, visible = seen_prefix(region_points[keep], region_vis[keep])  # robot base frame (the camera's calibration)
        S.flow_window = {"frames": [int(t0), int(t1)], "of": int(flow.num_frames)}
        model = _model_flow(flow, S, articulated and spec.kind != "cloth" and opts.interface == "flow")
        if model is not None:  # the part's motion under its joint model, to the dream's final opening
            points, visible = model
        kw = {"algorithm": opts.optimizer}
        if opts.max_evaluations is not None:
            kw["max_evaluations"] = opts.max_evaluations
        jp = {"velocity_scale": opts.speed, "acceleration_scale": opts.speed}
        if opts.interface != "flow":  # a baseline: its rigid transforms, played back after the grasp
            points, visible, kw = _interface(opts, S, flow, fvis, keep, video, obs, stage, seed)

        with stage("approach"):
            # the grasps with a working plan, best first; one that the fingers feel go wrong (closed on
            # nothing, or pinching an edge: much narrower than the candidate's contact distance) is let
            # go and the next one tried — proprioception, what the robot's own gripper tells it
            revolute = model is not None and flow.articulation.kind == "revolute"
            scene_info = grasps.info.get("scene") or {}
            extra = {}
            if revolute and "plane_normal" in scene_info:
                # about a hinge: also front grasps of the bar (rolled about it), none whose hand would
                # meet the table along the arc, none approaching from inside the part (away from the camera)
                cam = np.asarray(obs.camera.T_robot_cam)[:3, 3]
                n, off = scene_info["plane_normal"], float(scene_info["plane_offset"])
                rc = RobotClearance(robot, d2f_robot_path())
                extra = {"clearance": lambda plan: rc.height_above(plan.waypoints, n, off),
                         "approach_ok": lambda G: float(G[:3, 2] @ (G[:3, 3] - cam)) >= -0.2 * float(np.linalg.norm(G[:3, 3] - cam))}
            rolls = grasp_rolls()
            if revolute:
                # a roll turns the grasp about its TCP x: the fingers stay on the bar only where that x
                # runs along the bar, i.e. the hinge (within 20°)
                hinge = np.asarray(flow.articulation.axis)
                extra["tilt_ok"] = lambda P, Tm: not any(Tm is R for R in rolls) or abs(float(P[:3, 0] @ hinge)) >= np.cos(np.radians(20.0))
            options = _choose_approach(driver, robot, grasps, points, visible, opts, jp, kw,
                                       tilts=(grasp_tilts() + rolls) if revolute else (), **extra)
            attempts, flips = [], []
            for choice in options:  # `d2f.pipeline.plan.GraspChoice`s
                G, pre, q_pre, gi = choice.pose, choice.pre, choice.q_pre, choice.index
                width = float(grasps.widths[gi])
                contact = width - 2 * GRASP_CLEARANCE
                world.gripper_open(min(0.08, width), 0.6)  # the candidate's width has its clearance
                driver.move_joints(q_pre)
                try:
                    driver.line(pre, G, q_pre, steps=6, duration=1.0)
                except IkFailure as e:  # this grasp's way in flips the arm (checked before it moves): the next
                    flips.append({"index": int(gi), "approach": str(e)})
                    continue
                short = float((G[:3, 3] - driver.tcp()[:3, 3]) @ G[:3, 2])  # along the approach
                if short > APPROACH_BLOCKED_M and spec.kind != "cloth":
                    # the hand stopped short of the grasp (the joint encoders say so): the fingers met
                    # something the view did not show (a handle's post behind its bar). Closing there and
                    # lifting would drag the part: back out open, the next grasp
                    attempts.append({"index": int(gi), "blocked_m": round(short, 4)})
                    driver.line(driver.tcp(), pre, np.asarray(world.robot_q), steps=6, duration=0.8)
                    continue
                g = world.gripper_close(opts.grip_force, 0.6)
                driver.step(24)
                felt = float(world.gripper_width)
                attempts.append({"index": int(gi), "closed_width_m": round(felt, 4), "contact_m": round(contact, 4)})
                if spec.kind == "cloth" or (felt >= 0.004 and felt >= PINCH_SHARE * contact):
                    break  # a cloth: the fingers close fully on it (the pinch), nothing to feel
                world.gripper_open(min(0.08, width), 0.4)
                driver.line(G, pre, np.asarray(world.robot_q), steps=6, duration=0.8)
            else:
                if not attempts:
                    raise IkFailure(flips[-1]["approach"])
                closed = [a for a in attempts if "closed_width_m" in a]
                if not closed:
                    raise _Failure("grasp", f"the hand was stopped short of the grasp in {len(attempts)} grasp(s) "
                                            f"(by {1000 * max(a['blocked_m'] for a in attempts):.0f} mm at most)")
                last = closed[-1]
                raise _Failure("grasp", f"the fingers closed on nothing or on an edge in {len(closed)} grasp(s) "
                                        f"(width {1000 * last['closed_width_m']:.1f} mm, the object "
                                        f"{1000 * last['contact_m']:.1f} mm across)"
                                        + (f", stopped short of {len(attempts) - len(closed)}" if len(closed) < len(attempts) else ""))
            if gi != grasps.chosen:
                S.grasp.update(index=gi, note="a later grasp in the order: the first had no working plan or did not hold")
            S.grasp.update(pose=G.round(5).tolist(), width_m=round(width, 4), view=grasps.views[gi], attempts=attempts)
            if "clearance" in extra and choice.plan is not None:
                S.grasp["table_clearance_m"] = round(extra["clearance"](choice.plan), 4)
            if flips:
                S.grasp["approach_flips"] = flips
            S.grasp["closed_width_m"] = round(float(g.width), 4)
            judge.grasped(driver.tcp_world(), S.grasp)

        with stage("plan"):
            q0 = np.asarray(world.robot_q)
            try:
                p, _ = plan_longest(robot, q0, points, visible, opts.steps, jp, **kw)
                if not p.success and choice.works and np.abs(q0 - choice.q_grasp).max() < 0.05:
                    # the plan from the commanded grasp configuration (the measured one differs by the
                    # tracking error only)
                    p = choice.plan
                    p.metadata["planned_from"] = "the commanded grasp configuration"
            except ValueError as e:
                raise _Failure("plan", str(e)) from None
            S.plan = {"status": p.status, "message": p.message, "waypoints": int(len(p.times)),
                      "duration_s": round(p.duration, 3),
                      "optimisation": {k: p.optimisation[k] for k in ("status", "iterations", "solve_time", "cost")},
                      "mean_point_error_m": float(np.nanmean(p.optimisation["mean_point_error"])),
                      "flow_frames_followed": p.metadata.get("flow_frames"), "of": int(len(points))}
        artefact("plan.npz", p.save)
        artefact("plan.png", lambda path: plot_plan(path, p, robot.lower, robot.upper), key="plan_plot")
        pulled = model is not None and opts.compliant
        if not p.success and not pulled:
            raise _Failure("plan", f"planning failed ({p.status}): {p.message}")

        with stage("execute"):
            S.executed = True
            art = flow.articulation if model is not None else None
            pull = None
            if pulled:
                # about the joint model: a compliant closed-loop pull (`d2f.tasks.compliant`), the rigid
                # plan its posture; the goal the dream's final opening (a prismatic part: on to its stop).
                # A rigid plan that failed leaves the pull its posture only: the grasp configuration
                if p.success:
                    traj = p.trajectory
                    posture = lambda f: traj.sample(np.array([f * float(traj.times[-1])]))[0][0]  # noqa: E731
                else:
                    q_grasped = q0.copy()
                    posture = lambda f: q_grasped  # noqa: E731
                    S.plan["posture"] = f"the grasp configuration (the rigid plan failed: {p.status}: {p.message})"
                pull = pull_about_joint(driver, art, float(art.q_final), posture=posture,
                                        until_stopped=art.kind == "prismatic")
                if pull.status == "slipped" and pull.progress < 0.1 * float(art.q_final):
                    # the handle slid out of the compliant hand at once (a pinch near its edge: measured on
                    # a drawer, lost in 0.17 s): grasp it again as before and follow the rigid plan, which
                    # holds such a pinch (the summary's execution.pull says so)
                    pull.notes.append("slipped at the start: grasped again, the rigid plan followed instead")
                    world.gripper_open(min(0.08, width), 0.4)
                    try:
                        driver.line(driver.tcp(), pre, np.asarray(world.robot_q), steps=6, duration=0.8)
                        driver.line(pre, G, q_pre, steps=6, duration=1.0)
                    except IkFailure as e:
                        raise _Failure("execute", f"the handle slipped at the start of the pull and could not be grasped again ({e})") from None
                    world.gripper_close(opts.grip_force, 0.6)
                    driver.step(24)
                    q_now = np.asarray(world.robot_q)
                    p_again, _ = plan_longest(robot, q_now, points, visible, opts.steps, jp, **kw)
                    if not p_again.success and not p.success:
                        raise _Failure("plan", f"the handle slipped at the start of the pull and no rigid plan works "
                                               f"({p_again.status}: {p_again.message})")
                    driver.follow((p_again if p_again.success else p).trajectory, settle=0.25)
            else:
                driver.follow(p.trajectory, settle=0.25)
            tcp_end = driver.tcp()
            S.execution = {"max_tracking_error_rad": round(driver.max_tracking_error, 4),
                           "tcp_error_m": round(float(np.linalg.norm(tcp_end[:3, 3] - p.tcp_poses[-1][:3, 3])), 4)
                           if len(p.tcp_poses) else None,
                           "gripper_width_m": round(float(world.gripper_width), 4)}
            judge.held(driver.tcp_world(), S.execution)
            closed_on_nothing = world.gripper_width < 0.004 and spec.kind != "cloth"
            # release: a rigid object fully; a part no wider than the grasp came in (a finger behind a
            # handle would push the part back)
            if pull is not None:
                S.execution["pull"] = pull.to_dict()
                held_at = driver.tcp()  # where the handle is let go: the hand's own kinematics
            world.gripper_open(0.08 if not articulated else min(0.08, width), 0.4)
            S.execution["retreat_steps_done"], backed = _retreat(driver, robot, world, art)
            if backed is not None:
                S.execution["retreat_fallback"] = backed
            driver.step(int(1.0 / world.timestep))
            if closed_on_nothing:
                S.execution["lost_grasp"] = True
            if pull is not None and art.kind == "revolute":
                try:
                    S.execution["finish"] = _finish_opening(driver, robot, world, obs, flow, art, pull, held_at, width,
                                                            scene_info, opts)
                except (IkFailure, ValueError) as e:  # a finishing move is an addition: its failure is its own
                    S.execution["finish"] = {"status": f"the finishing move failed: {e}"}
    except _Failure as f:
        S.fail(f.stage, f.reason)
    except IkFailure as e:
        S.fail("approach", str(e))
    except FloatingPointError as e:
        S.fail("execute", str(e))
    except ValueError as e:  # bad data met on the way (an empty mask, a degenerate cloud): this trial's failure
        S.fail(S.stage or "perception", str(e))

    judge.verdict(S)
    if opts.interface != "flow" and not S.success and "interface" in S.provenance:
        _explain(S)
    S.provenance["oracle_reads"] = dict(oracle.reads)
    S.timings_s["total"] = round(time.perf_counter() - t_start, 3)
    if out is not None:
        if opts.write_artifacts and driver.frames:
            write_video(out / "rollout.mp4", np.stack(driver.frames), opts.rollout_fps)
            S.artifacts["rollout"] = str(out / "rollout.mp4")
        S.save(out / "summary.json")
    return S.to_dict()


# --- stages ------------------------------------------------------------------------------------------
@dataclass
class _Candidate:
    """One candidate video: its index, the video, the observation its frames show (I0 or a crop of it),
    `_flow`'s (flow, mask, oracle masks) or the `_Failure` that stopped it."""

    index: int
    video: Any
    obs: Any
    result: tuple | None
    failure: Any

    @property
    def health(self) -> dict | None:
        return None if self.result is None else self.result[0].provenance.get("health")

    @property
    def flow_provenance(self) -> dict:
        flow = self.result[0]
        return {k: flow.provenance.get(k) for k in ("backends", "mask", "localizer", "hand", "num_points",
                                                   "visible_fraction", "timings_s")}

    def rank(self) -> tuple:
        """Smaller is better: a flow before none, usable before unusable, fewer rejections and warnings, earlier."""
        h = self.health
        if self.result is None:
            return (2, 0, 0, self.index)
        if h is None:  # --oracle: no health check
            return (0, 0, 0, self.index)
        sev = [c["severity"] for c in h["checks"].values()]
        return (0 if h["usable"] else 1, sev.count("reject"), sev.count("warn"), self.index)

    def record(self) -> dict:
        h = self.health
        r = {"candidate": self.index, "seed": self.video.provenance.get("dream_seed", self.video.provenance.get("seed")),
             "failure": self.video.provenance.get("failure")}
        if self.result is None:
            r.update(usable=False, rejected_by=[f"flow: {self.failure.reason}"], warnings=[])
        elif h is not None:
            r.update(usable=bool(h["usable"]),
                     rejected_by=[f"{k}: {c['reason']}" for k, c in h["checks"].items() if c["severity"] == "reject"],
                     warnings=[k for k, c in h["checks"].items() if c["severity"] == "warn"])
        else:
            r.update(usable=True, rejected_by=[], warnings=[], note="--oracle: no health check")
        return r


def _choose_candidate(tried: list, opts: RunOptions):
    """The best candidate (`_Candidate.rank`) and the summary's record: which was kept and why each
    other was not. Without a usable one the best is kept all the same (--force plans from it)."""
    best = min(tried, key=lambda c: c.rank())
    records = []
    for c in tried:
        r = c.record()
        if c is best:
            r["kept"] = True
            r["why"] = ("the only candidate" if len(tried) == 1 else
                        "usable, the fewest health warnings" + (" (the earliest of equals)" if any(
                            o is not c and o.rank()[:3] == c.rank()[:3] for o in tried) else "")
                        if r["usable"] else "no candidate is usable: the least bad one")
        else:
            r["kept"] = False
            if not r["usable"]:
                r["why"] = "unusable: " + "; ".join(r["rejected_by"])
            elif c.rank()[:3] == best.rank()[:3]:
                r["why"] = f"usable, as good as candidate {best.index}, which came first"
            else:
                r["why"] = f"usable, but {c.rank()[2]} health warning(s) ({', '.join(r['warnings'])}) against {best.rank()[2]}"
        records.append(r)
    return best, {"kept": best.index, "of": len(tried), "generator": opts.generator, "candidates": records}


def _flow(obs, video, spec: TaskSpec, oracle, opts: RunOptions, S, warn, crop=None):
    """The flow, the object's mask on I0, and (``--oracle``: `d2f.tasks.oracle.oracle_flow`) the
    oracle's masks for the grasp stage. ``crop``: the box of the full I0 that ``obs`` shows (a video
    model's crop); the user's click is moved into it."""
    from d2f.pipeline.flow import LocalizerSpec, make_localizer, perceive_flow

    if opts.oracle:
        from d2f.tasks.oracle import oracle_flow

        if crop is not None:
            raise _Failure("flow", "--oracle reads the simulator's full camera image: it does not take a video model's crop")
        try:
            return oracle_flow(obs, video, spec, oracle, num_points=opts.num_points, warn=warn)
        except ValueError as e:
            raise _Failure("flow", str(e)) from None
    try:
        click = oracle.click(spec.object)
    except ValueError as e:
        raise _Failure("flow", str(e)) from None
    if crop is not None:
        click = (click[0] - crop[0], click[1] - crop[1])
        if not (0 <= click[0] < crop[2] - crop[0] and 0 <= click[1] < crop[3] - crop[1]):
            raise _Failure("flow", f"the click on the {spec.object} lies outside the video model's crop {list(crop)} of I0")
    tracker = opts.tracker or spec.tracker  # a task's own tracker (a cloth's: DIS) unless the run names one
    S.perception = _perception(opts, click)
    S.perception.tracker = _tracker_name(tracker)
    try:
        loc = make_localizer(LocalizerSpec(point=click), obs)
        depth = opts.depth if opts.depth != "auto" else ("video" if getattr(video, "depth", None) is not None else "rigid")
        flow = perceive_flow(obs, video, loc, num_points=opts.num_points, depth=depth, hand=opts.hand,
                             object_name=spec.object, warn=warn, tracker=tracker, deformable=spec.kind == "cloth")
    except ValueError as e:
        raise _Failure("flow", str(e)) from None
    flow.provenance["mask"] = "depth-region from the user's click (played by the oracle)"
    S.provenance["flow"] = {k: flow.provenance.get(k) for k in ("backends", "mask", "localizer", "hand", "num_points",
                                                               "visible_fraction", "timings_s")}
    return flow, flow.mask, None


def _interface(opts: RunOptions, S, flow, fvis, keep, video, obs, stage, seed: int):
    """A baseline's planner input at the grasp window's frames ``keep``: its transforms (F, 4, 4), which
    frames have one (F,), and the planner keywords (`d2f.plan.transforms.plan_playback`); the diagnosis
    of the transforms in ``S.provenance["interface"]``. No transform after frame 0: the plan fails."""
    from d2f.pipeline.plan import interface_track
    from d2f.plan.transforms import describe, diagnose, plan_playback

    with stage("interface"):
        depth = opts.depth if opts.depth != "auto" else ("video" if getattr(video, "depth", None) is not None else "rigid")
        track = interface_track(opts.interface, flow, fvis, keep, video_frames=video.frames,
                                depth_video=video.depth if depth == "video" else None, obs=obs, seed=seed)
    d = diagnose(track)
    # the 3D object flow's own motion over the same frames (for the diagnosis only, never planned from)
    fv = fvis[keep]
    last = max((t for t in range(len(keep)) if (fv[0] & fv[t]).sum() >= 3), default=0)
    both = fv[0] & fv[last]
    d["flow_displacement_m"] = round(float(np.median(np.linalg.norm(flow.points[keep][last, both] - flow.points[0, both],
                                                                   axis=1))) if both.any() else 0.0, 4)
    S.provenance["interface"] = {"name": opts.interface, "source": track.source, **track.info, "diagnosis": d}
    if not track.ok[1:].any():
        raise _Failure("plan", f"{opts.interface}: no rigid transform after the first frame — {describe(d)}")
    return track.poses, track.ok, {"planner": plan_playback}


def _explain(S) -> None:
    """A baseline's failure: its reason gains why (`d2f.plan.transforms.diagnose`): insufficient motion
    (the transforms move the object's points less than 70 % as far as the 3D object flow does over the
    same frames), few visible points, noisy transforms, deformation; ``cause`` names the first."""
    from d2f.plan.transforms import describe

    info = S.provenance["interface"]
    d = dict(info["diagnosis"])
    causes = list(d["causes"])
    if d["final"]["displacement_m"] < 0.7 * d.get("flow_displacement_m", 0.0):
        causes.insert(0, "insufficient motion")  # the most direct of the reasons: the object was not moved far enough
        d["causes"] = causes
    info["cause"] = causes[0] if causes else "none found in the transforms"
    if S.reason and S.reason.startswith(f"{info['name']}:"):
        return  # the baseline's own failure (no transform): its reason says why already
    why = describe(d)
    if "insufficient motion" in causes:
        why += f" (the 3D object flow moves {100 * d['flow_displacement_m']:.1f} cm)"
    S.reason = f"{S.reason} — {info['name']}: {why}" if S.reason else f"{info['name']}: {why}"


def _grasps(obs, flow, mask, spec: TaskSpec, opts: RunOptions, oracle_masks, seed: int):
    """The grasp candidates and the order to try them (a `GraspSet`), and whether the object was
    treated as articulated."""
    from d2f.pipeline.grasp import grasp_set, pinch_grasps

    if spec.kind == "cloth":  # a top-down pinch where the flow moves first (the taken corner)
        try:
            return pinch_grasps(obs, flow, mask, seed=seed), False
        except ValueError as e:
            raise _Failure("grasp", str(e)) from None
    if oracle_masks is not None:
        articulated = spec.kind == "articulated"
        return grasp_set(obs, flow, mask, articulated=articulated, grasp_mask=oracle_masks["grasp"],
                         obstacle_mask=oracle_masks["obstacles"], solid_below_surface=spec.solid_below_surface,
                         seed=seed), articulated
    try:
        gs = grasp_set(obs, flow, mask, seed=seed)
    except ValueError as e:
        raise _Failure("grasp", str(e)) from None
    return gs, gs.info["articulated"]


def _choose_approach(driver, robot, grasps, points, visible, opts: RunOptions, jp: dict, kw: dict, tilts=(),
                     clearance=None, approach_ok=None, tilt_ok=None):
    """Up to three grasps whose flow-following plan from the grasp works (kinematically, before
    moving), from the arm where it is (`d2f.pipeline.plan.grasp_plans`, as ``d2f plan`` chooses):
    its `d2f.pipeline.plan.GraspChoice` list, the one to try first first. ``tilts``: grasp variants
    (`d2f.pipeline.plan.grasp_tilts`) for a door's arc."""
    choices = grasp_plans(robot, grasps, points, visible, np.asarray(driver.world.robot_q), opts.steps, jp,
                          tilts=tilts, tilt_ok=tilt_ok, clearance=clearance, approach_ok=approach_ok, **kw)
    if not choices:
        raise _Failure("approach", "no grasp in the order is reachable (no IK solution for it or its pre-grasp)")
    return choices


def _model_flow(flow, S, wanted: bool):
    """(points, visible) of the part's motion under the flow's joint model (`d2f.pipeline.plan.model_flow`)
    when the object is articulated and the model is revolute or prismatic with a confidence of at
    least `MODEL_MIN_CONFIDENCE`; else None (the raw flow is followed). The summary's
    ``provenance.articulation`` says which, and the model."""
    from d2f.pipeline.plan import model_flow

    if not wanted:
        return None
    rec = flow.provenance.get("articulation") or {"status": "not fitted"}
    art = flow.articulation
    info = {"status": rec.get("status", "ok"), "followed": False}
    if art is not None:
        unit = "deg" if art.kind == "revolute" else "m"
        conv = np.degrees if art.kind == "revolute" else float
        info.update(kind=art.kind, axis=np.round(art.axis, 4).tolist(), origin=np.round(art.origin, 4).tolist(),
                    confidence=round(art.confidence, 3), criterion=art.criterion,
                    residual_mm=round(1000 * art.residual_m, 2), trusted_frames=int(art.trusted.sum()),
                    last_evidence_frame=int(art.last_evidence),
                    sources={k: art.q_source.count(k) for k in sorted(set(art.q_source))},
                    **{f"final_{unit}": round(float(conv(art.q_final)), 3) if np.isfinite(art.q_final) else None})
    S.provenance["articulation"] = info
    if trusted_joint(art) is None:
        info["why_not"] = ("no joint model" if art is None else "a free part: no joint" if art.kind == "free"
                           else f"confidence {art.confidence:.2f} < {MODEL_MIN_CONFIDENCE}")
        return None
    try:
        pts, vis, _ = model_flow(art, flow.points)
    except ValueError as e:
        info["why_not"] = str(e)
        return None
    info["followed"] = True
    info["frames"] = int(len(pts))
    return pts, vis


def _finish_opening(driver, robot, world, obs, flow, art, pull, held_at, width: float, scene_info: dict,
                    opts: RunOptions, tries: int = 2) -> dict:
    """After a compliant pull of a revolute part: re-observe with the task camera (RGB-D only, the robot
    in view), estimate the part's opening from the depth (`d2f.flow.articulation.opening_from_depth`,
    about the axis the pull refitted from the hand's path), and while it is short of the dream's final
    opening by more than 3° (at most ``tries`` times): grasp the handle again where it now is (where
    the hand let it go, ``held_at``, moved by the joint if the part was seen elsewhere since) and pull on (`d2f.tasks.compliant.plan_regrasp`), or push the part on with the closed fingers on its
    inner face (`d2f.tasks.compliant.plan_push`) — whichever the arm can follow farther — then observe
    again. Returns what was seen and done."""
    from dataclasses import replace

    from d2f.flow.articulation import opening_from_depth
    from d2f.sim.robot import observe
    from d2f.tasks.compliant import plan_push, plan_regrasp, pull_about_joint
    from d2f.tasks.execute import IkFailure

    est = replace(art, axis=np.asarray(pull.axis), origin=np.asarray(pull.origin)) if pull.refits else art
    p0 = np.asarray(flow.points)[0, art.part]
    # the part's surface as the observation's own depth D0 shows it at the query pixels (the flow's
    # frame-0 points carry the video's depth: the dream's relative depth aligned to D0, centimetres off)
    uv = np.round(np.asarray(flow.query_px)[art.part]).astype(int)
    H, W = obs.depth.shape
    ok = (uv[:, 0] >= 0) & (uv[:, 0] < W) & (uv[:, 1] >= 0) & (uv[:, 1] < H)
    z = np.zeros(len(uv))
    z[ok] = obs.depth[uv[ok, 1], uv[ok, 0]]
    ok &= z > 0
    if ok.sum() >= 20:
        p0 = obs.camera.cam_to_robot(obs.camera.backproject(uv[ok].astype(np.float64), z[ok]))
    goal = float(art.q_final)

    def seen():
        got = opening_from_depth(est, p0, observe(world, opts.camera, hide_robot=False).depth, obs.depth, obs.camera)
        return None if got is None else got[0]

    out = {"axis_from": "the hand's path" if pull.refits else "the flow's model", "goal_deg": round(float(np.degrees(goal)), 2),
           "moves": []}
    rc = RobotClearance(robot, d2f_robot_path()) if "plane_normal" in scene_info else None
    n, off = scene_info.get("plane_normal"), float(scene_info.get("plane_offset", 0.0))
    def fused(q_obs, q_hand):
        # the hand's measured progress about the refitted axis (proprioception, while the grasp held) is
        # the finer estimate (the observation's ran 2-4° low on development seeds); the observation
        # decides where they disagree by more than 10° (the part moved after the release) or the hand's
        # value is unknown
        if q_obs is None:
            return q_hand
        if q_hand is not None and abs(q_obs - q_hand) <= np.radians(10.0):
            return q_hand
        return q_obs

    q_obs = seen()
    q_hand = float(pull.progress) if pull.status != "slipped" else None
    q_seen = fused(q_obs, q_hand)
    q_held = q_hand if q_hand is not None else q_seen  # the part's opening when the hand let go at held_at
    out["observed_deg"] = None if q_obs is None else round(float(np.degrees(q_obs)), 2)
    out["hand_deg"] = None if q_hand is None else round(float(np.degrees(q_hand)), 2)
    for _ in range(tries):
        if q_seen is None:
            out["status"] = "the part was not found in the observation"
            return out
        if q_seen >= goal - np.radians(3.0):
            out["status"] = "open as dreamed"
            return out
        target = goal + np.radians(5.0)
        handle = est.pose(q_seen - q_held) @ held_at
        regrasp = plan_regrasp(robot, est, q_seen, target, handle, np.asarray(world.robot_q),
                               clearance=None if rc is None else (lambda qs: rc.height_above(qs, n, off, width=width)))
        push = plan_push(robot, est, q_seen, target, p0, np.asarray(world.robot_q),
                         clearance=None if rc is None else (lambda qs: rc.height_above(qs, n, off, width=0.0)))
        move = max((m for m in (regrasp, push) if m is not None), key=lambda m: m.to, default=None)
        if move is None:
            out["status"] = "short, and no second pull or push the arm can make"
            return out
        kind = "pull" if move is regrasp else "push"
        rec = {"kind": kind, "from_deg": round(float(np.degrees(q_seen)), 2), "planned_to_deg": round(float(np.degrees(move.to)), 2)}
        out["moves"].append(rec)
        try:
            # over the part, not through it: up above its highest point (a push: the pre-push lies
            # beyond the part), across, down to the pre-pose
            Tq = est.pose(q_seen)
            top = float((p0 @ Tq[:3, :3].T + Tq[:3, 3])[:, 2].max()) + (0.12 if kind == "push" else 0.0)
            top = max(top, float(move.pre[2, 3]))
            rise = top - float(driver.tcp()[2, 3])
            if rise > 0.02:
                driver.back_out(np.array([0.0, 0.0, 1.0]), distance=rise, step=0.01, duration=1.0, min_distance=0.0)
            over = move.pre.copy()
            over[2, 3] = max(over[2, 3], top)
            q_over = driver.ik(over, move.q_pre)
            world.gripper_open(0.0 if kind == "push" else min(0.08, width), 0.4)
            driver.move_joints(q_over)
            if np.abs(over[:3, 3] - move.pre[:3, 3]).max() > 1e-6:
                driver.line(over, move.pre, q_over, steps=6, duration=0.8)
            driver.line(move.pre, move.start, move.q_pre, steps=6, duration=0.8)
        except IkFailure as e:
            rec["status"] = f"its approach failed ({e})"
            break
        if kind == "pull":
            world.gripper_close(opts.grip_force, 0.6)
            driver.step(24)
            if float(world.gripper_width) < 0.004:
                rec["status"] = "the fingers closed on nothing"
                world.gripper_open(min(0.08, width), 0.4)
                break
        res = pull_about_joint(driver, est, (move.gap / move.radius if kind == "push" else 0.0) + (move.to - q_seen),
                               until_stopped=True, holding=kind == "pull")
        rec.update(res.to_dict())
        if kind == "pull":
            held_at = driver.tcp()
        world.gripper_open(min(0.08, width) if kind == "pull" else 0.0, 0.4)
        _retreat(driver, robot, world, est)
        driver.step(int(0.5 / world.timestep))
        q_obs = seen()
        q_hand = q_seen + float(res.progress) if kind == "pull" and res.status != "slipped" else None
        rec["observed_after_deg"] = None if q_obs is None else round(float(np.degrees(q_obs)), 2)
        q_seen = fused(q_obs, q_hand)
        if kind == "pull":
            q_held = q_hand if q_hand is not None else q_seen
        elif q_seen is not None:  # a push moved the part away from where the hand last let it go
            held_at = est.pose(q_seen - q_held) @ held_at
            q_held = q_seen
    out["status"] = "finished" if q_seen is not None and q_seen >= goal - np.radians(3.0) else "short after the finishing moves"
    return out


def d2f_robot_path():
    import d2f.robots

    return d2f.robots.path("franka_panda")


def _retreat(driver, robot, world, articulation=None) -> tuple[int, str | None]:
    """Back out along the approach, then up (clear of a door that falls open); a step the IK cannot do
    straight is skipped; no straight way out at all: back out along the approach with the hand's
    orientation free (`Driver.back_out`), and only when that cannot either, lift the arm back with the
    shoulder — except from a part moved about its joint model (``articulation``), which the open hand
    may still touch: the hand first moves 2 cm on along the part's motion (a finger that touches it
    then opens it further, never back: a spring-balanced door stays where it is left, so a retreat
    that drags it undoes the task) and is left where it is when no way out works. Returns the
    straight steps done and, when none was, the fallback taken."""
    from d2f.tasks.execute import IkFailure

    back = driver.tcp()
    up = np.array([0.0, 0.0, 0.06])

    def step(offset) -> bool:
        # a straight TCP line by `offset` from where the hand is; False (not moved) when the IK cannot
        away = driver.tcp()
        away[:3, 3] += offset
        try:
            driver.line(driver.tcp(), away, np.asarray(world.robot_q), steps=6, duration=0.5)
            return True
        except IkFailure:
            return False

    if articulation is not None:
        # about a joint: on along the part's motion, then out along the approach (straight, else with
        # the hand free to turn); up only once out — the fingers still around a handle would lift it
        # back (measured: a 66.7° oven door dragged to 47.3° by the two lifts after a failed back-out)
        p = back[:3, 3]
        if articulation.kind == "revolute":
            on = np.cross(articulation.axis, p - articulation.origin)
        else:
            on = np.asarray(articulation.axis, dtype=np.float64)
        out_steps = [step(0.02 * on / max(float(np.linalg.norm(on)), 1e-9))]
        approach = -driver.tcp()[:3, 2]
        free = step(0.06 * approach) or driver.back_out(approach) >= 0.04
        out_steps.append(free)
        if not free:
            return int(sum(out_steps)), "left where it let go (no way out that cannot drag the part back)"
        out_steps += [step(up) for _ in range(2)]
        return int(sum(out_steps)), None
    done = [step(offset) for offset in (-0.06 * back[:3, 2], up, -0.06 * back[:3, 2], up)]
    if any(done):
        return int(sum(done)), None
    backed = driver.back_out(-back[:3, 2])
    if backed > 0.0:
        return 0, f"backed out {100 * backed:.1f} cm along the approach, the hand free to turn"
    # no way out along the approach even with the hand free to turn: lift the arm back with the
    # shoulder (a last resort: it drags what the open hand still touches — at a 68° oven door, with
    # the elbow at its limit, this closed the door to 37° before the position-only back-out existed)
    q_now = np.asarray(world.robot_q)
    driver.move_joints(np.clip(q_now + [0.0, -0.35, 0.0, 0.0, 0.0, 0.0, 0.0], robot.lower, robot.upper))
    return 0, "lifted the arm back with the shoulder"
