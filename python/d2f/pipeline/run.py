"""The real robot's face (issue 12): a calibrated RGB-D view, a video of the task and the user's click,
box or mask → ``flow.npz``, ``grasps.json``, ``plan.npz``, ``plan.d2ftraj`` (for ``<d2f/control.h>``) and
``summary.json`` with ``"executed": false``. No simulator is created or imported on this path.

Stages, each a saved value: `d2f.observation.Observation.from_files` → `d2f.pipeline.flow.perceive_flow`
→ `d2f.pipeline.grasp.grasp_set` → :func:`plan_from_grasps` (IK of the grasp and its pre-grasp from
``q0`` and seeds around it, the rigid-grasp plan from the grasp configuration over the longest prefix of
the flow the arm can follow; the grasp chosen as ``d2f run`` chooses it, `d2f.pipeline.plan.grasp_plans`).
Bad input raises ValueError / FileNotFoundError before anything is written; a run that ends short (no
grasp, no plan) writes what it has and a summary that says why.
"""

from __future__ import annotations

import shutil
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from d2f._json import write_json_atomic

__all__ = ["READY_Q", "grasps_from_files", "load_robot", "plan_from_files", "plan_from_grasps", "run_files"]

# the Franka's "ready" posture (franka_ros), the default start of a plan
READY_Q = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])


def load_robot(name: str = "franka_panda"):
    import d2f

    return d2f.RobotModel.from_urdf(d2f.robots.path(name), "panda_link0", "panda_grasptarget")


def _q0(robot, q0) -> np.ndarray:
    q = READY_Q.copy() if q0 is None else np.asarray(q0, dtype=np.float64).ravel()
    if q.shape != (robot.dof,) or not np.isfinite(q).all():
        raise ValueError(f"expected --q0 with {robot.dof} finite joint positions [rad], got {np.ravel(q0).tolist()}")
    if not robot.within_limits(q):
        raise ValueError(f"--q0 {np.round(q, 4).tolist()} lies outside the robot's joint limits")
    return q


@dataclass
class GraspPlan:
    """A plan (`d2f.plan.Plan`) from the arm's current configuration q0: the approach q0 → ``q_pre``
    (10 cm back along the grasp's approach) → ``q_grasp``, a rest while the gripper closes, then the
    flow-following motion (`d2f.pipeline.plan.with_approach`; ``plan.metadata["approach"]`` has the
    times); and the grasp tried (index into the grasp set)."""

    plan: object
    index: int
    q_pre: np.ndarray
    q_grasp: np.ndarray
    window: tuple[int, int]
    pull: dict | None = None

    def info(self) -> dict:
        out = {"grasp_index": int(self.index), "q_pregrasp": np.round(self.q_pre, 6).tolist(),
               "q_grasp": np.round(self.q_grasp, 6).tolist(), "flow_window": [int(self.window[0]), int(self.window[1])]}
        if self.pull is not None:
            out["pull"] = {"kind": self.pull["kind"], "q_goal": round(float(self.pull["q_goal"]), 5),
                           "axis": np.round(self.pull["axis"], 5).tolist(), "origin": np.round(self.pull["origin"], 5).tolist()}
        return out


def plan_from_grasps(robot, flow, grasps, q0, *, steps: int = 48, speed: float = 0.3, max_evaluations: int | None = None):
    """The grasp `d2f.pipeline.plan.grasp_plans` ranks first (as ``d2f run`` chooses in simulation: of
    up to three grasps in ``grasps.order`` whose flow-following plan works, the one following the most
    of the flow; else the best attempt), its pre-grasp and grasp solved from ``q0`` and a few IK seeds
    around it. Returns a `GraspPlan` whose plan starts at ``q0`` (the approach prepended), or None when
    no grasp in the order is reachable or the planner refused the flow for each."""
    from d2f.pipeline.plan import (grasp_plans, grasp_window, hand_contact_frame, rigid_inliers, seen_prefix, trusted_joint,
                                   with_approach)
    from d2f.plan.compliance import controller_pull

    t_hand = grasps.info.get("timestep")
    if t_hand is None:
        t_hand = hand_contact_frame(flow.points, flow.visible, flow.thumb)
    fvis = rigid_inliers(flow.points, flow.visible)
    t0, t1 = grasp_window(flow.points, fvis, None, t_hand)
    keep = np.r_[0, np.arange(max(t0, 1), t1)]
    points, visible = seen_prefix(flow.points[keep], fvis[keep])  # nothing to follow after the last seen frame
    jp = {"velocity_scale": speed, "acceleration_scale": speed}
    kw = {} if max_evaluations is None else {"max_evaluations": max_evaluations}
    best = next((c for c in grasp_plans(robot, grasps, points, visible, q0, steps, jp, **kw) if c.plan is not None), None)
    if best is None:
        return None
    # an articulated part with a trusted joint model: the compliant pull about it that a controller makes
    # from the grasp to the dream's final opening (the plan's motion its posture), for the controller file
    joint = trusted_joint(getattr(flow, "articulation", None))
    pull = None if joint is None else controller_pull(joint, best.pose, robot.dof)
    gp = GraspPlan(best.plan, best.index, best.q_pre, best.q_grasp, (int(t0), int(t1)), pull)
    # the plan starts where the arm is, never with a jump (issue 14)
    gp.plan = with_approach(robot, gp.plan, q0, via=(gp.q_pre,), speed=speed)
    return gp


def _load_flow(path):
    from d2f.flow import ObjectFlow

    if not Path(path).is_file():
        raise FileNotFoundError(f"flow file not found: {path}")
    return ObjectFlow.load(path)


def grasps_from_files(*, rgb, depth, camera, flow=None, point=None, box=None, mask=None, localizer: str | None = None,
                      models_dir=None, robot: str = "franka_panda"):
    """``d2f grasp``: the grasp candidates (`d2f.pipeline.grasp.grasp_set`, a `GraspSet` in the order to
    try them) on the object in the calibrated RGB-D view (I0 ``rgb``, D0 ``depth``, ``camera`` JSON). The
    object: ``point`` (u, v), ``box``, ``mask`` or ``localizer="grounded-sam"`` (`d2f.pipeline.flow`), else
    the mask of ``flow`` (a flow.npz, which also orders the grasps by its thumb or moving part).
    ValueError / FileNotFoundError for bad input, before any work."""
    from d2f.observation import Observation
    from d2f.pipeline.flow import LocalizerSpec, make_localizer
    from d2f.pipeline.grasp import grasp_set

    obs = Observation.from_files(rgb, depth, camera)
    load_robot(robot)
    fl = _load_flow(flow) if flow else None
    if fl is not None and fl.mask.shape != obs.size:
        raise ValueError(f"{flow}: the flow is for {fl.mask.shape[1]}x{fl.mask.shape[0]} images, I0 is {obs.size[1]}x{obs.size[0]}")
    if any(v is not None for v in (point, box, mask, localizer)):
        spec = LocalizerSpec(point=point, box=box, mask=mask, grounded_sam=localizer == "grounded-sam", models_dir=models_dir)
        object_mask = make_localizer(spec, obs).localize(obs.rgb)
    elif fl is not None:
        object_mask = fl.mask
    else:
        raise ValueError("give the object: --point U V, --box X0 Y0 X1 Y1, --mask FILE, or --flow (its mask)")
    gs = grasp_set(obs, fl, object_mask)
    gs.robot = robot
    return gs


def plan_from_files(*, flow, grasps, out, controller=None, robot: str = "franka_panda", q0=None, steps: int = 48):
    """``d2f plan``: `plan_from_grasps` for a saved flow (flow.npz, robot base frame) and grasp set
    (grasps.json) from ``q0`` (default: `READY_Q`). Writes the plan (with the grasp's `GraspPlan.info` in
    its metadata) to ``out`` (plan.npz) and, when it is ok, the controller's trajectory file to
    ``controller``. Returns the `GraspPlan`, or None (nothing written) when no grasp in the order is
    reachable. ValueError / FileNotFoundError for bad input, before any work."""
    from d2f.pipeline.grasp import GraspSet

    model = load_robot(robot)
    q = _q0(model, q0)
    fl = _load_flow(flow)
    if not Path(grasps).is_file():
        raise FileNotFoundError(f"grasps file not found: {grasps}")
    gs = GraspSet.load(grasps, robot=robot)
    gp = plan_from_grasps(model, fl, gs, q, steps=steps)
    if gp is None:
        return None
    gp.plan.metadata.update(gp.info())
    gp.plan.save(out)
    if gp.plan.success and controller:
        gp.plan.save_controller(controller, lower=model.lower, upper=model.upper, pull=gp.pull)
    return gp


def run_files(*, rgb, depth, camera, video, instruction: str = "", point=None, box=None, mask=None,
              localizer: str | None = None, models_dir=None, depth_video=None, robot: str = "franka_panda", q0=None,
              out, num_points: int = 600, steps: int = 48, speed: float = 0.3, hand: bool = True, force: bool = False,
              deformable: bool = False, tracker: str | None = None, log=None) -> dict:
    """``d2f run --rgb … --depth … --camera … --video … (--point|--box|--mask) --out DIR`` (module doc).
    Returns the summary (a `RunSummary` as a dict)."""
    from d2f.flow import read_video
    from d2f.flow.track import DEFAULT_TRACKER
    from d2f.pipeline.flow import LocalizerSpec, make_localizer, perceive_flow
    from d2f.pipeline.grasp import grasp_set
    from d2f.pipeline.summary import Perception, RunSummary
    from d2f.observation import Observation
    from d2f.video import Video

    say = log or (lambda m: None)
    t_start = time.perf_counter()
    # --- every input checked before anything is written
    obs = Observation.from_files(rgb, depth, camera, instruction=instruction)
    rm = load_robot(robot)
    q_start = _q0(rm, q0)
    spec = LocalizerSpec(point=point, box=box, mask=mask, grounded_sam=localizer == "grounded-sam", models_dir=models_dir)
    loc = make_localizer(spec, obs)
    if not Path(video).exists():
        raise FileNotFoundError(f"video not found: {video}")
    try:
        frames, fps = read_video(video)
    except ValueError as e:
        raise ValueError(f"{video}: {e}") from None
    if len(frames) < 2:
        raise ValueError(f"{video}: a video needs at least 2 frames to show motion, got {len(frames)}")
    dv = None
    if depth_video is not None:
        if not Path(depth_video).is_file():
            raise FileNotFoundError(f"depth video not found: {depth_video}")
        dv = np.load(depth_video, allow_pickle=False)
        if dv.ndim != 3 or dv.shape[0] != len(frames):
            raise ValueError(f"{depth_video}: expected a relative depth video of {len(frames)} frames (T×H×W), got shape {dv.shape}")
    vid = Video(frames=frames, fps=float(fps or 10.0), prompt=instruction, provenance={"generator": "file", "source": str(video)})
    vid.depth = dv

    S = RunSummary(task=None, title=instruction or "run from files", seed=None,
                   perception=Perception(oracle=False, localizer=spec.describe(),
                                         depth="video: the given relative depth video aligned to D0" if dv is not None
                                         else "rigid: PnP of the 2D tracks against D0, per part (movable-part filter)",
                                         hand="mediapipe on the video's frames; else the nearest grasp to the movable part"
                                         if hand else "none: the nearest grasp to the movable part",
                                         grasp_cloud="D0 inside the localised mask (its moving part's pixels by the movable-part filter)",
                                         obstacles="D0 minus the object minus the RANSAC table plane (PCL)",
                                         tracker=tracker or DEFAULT_TRACKER),
                   options={"robot": robot, "q0": q_start.tolist(), "num_points": num_points, "steps": steps, "speed": speed},
                   success=None, prompt=instruction)
    S.provenance["inputs"] = {"rgb": str(rgb), "depth": str(depth), "camera": str(camera), "video": str(video),
                              "depth_video": None if depth_video is None else str(depth_video)}
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    stage_dir = Path(tempfile.mkdtemp(prefix=".d2f-run-", dir=out.parent))
    try:
        def warn(msg):
            S.warnings.append(msg)
            print(f"d2f: warning: {msg}", file=sys.stderr)

        try:
            t = time.perf_counter()
            say("flow ...")
            flow = perceive_flow(obs, vid, loc, num_points=num_points, depth="video" if dv is not None else "rigid",
                                 hand=hand, warn=warn, deformable=deformable, tracker=tracker)
            S.timings_s["flow"] = round(time.perf_counter() - t, 3)
            flow.save(stage_dir / "flow.npz")
            S.artifacts["flow"] = str(out / "flow.npz")
            for k, v in obs.save(stage_dir).items():  # I0.png, D0.npy, camera.json: the view d2f view shows
                S.artifacts[f"observation_{k}"] = str(out / Path(v).name)
            from d2f.flow.viz import plot_flow_3d

            plot_flow_3d(stage_dir / "flow_3d.png", flow)
            S.artifacts["flow_plot"] = str(out / "flow_3d.png")
            health = flow.provenance["health"]
            S.provenance["flow_health"] = health
            write_json_atomic(stage_dir / "flow.health.json", health)
            S.artifacts["flow_health"] = str(out / "flow.health.json")
            if not health["usable"] and not force:
                why = "; ".join(f"{k}: {c['reason']}" for k, c in health["checks"].items() if c["severity"] == "reject")
                raise _Short("flow", f"the flow is unusable ({why}); --force plans from it anyway")
            if not flow.visible[0].any() or flow.visible[1:].sum() == 0:
                raise _Short("flow", "the flow has no point that moves: nothing to follow")
            t = time.perf_counter()
            say("grasp ...")
            try:
                grasps = grasp_set(obs, flow, flow.mask)
            except ValueError as e:
                raise _Short("grasp", str(e)) from None
            grasps.robot = robot
            grasps.save(stage_dir / "grasps.json")
            S.artifacts["grasps"] = str(out / "grasps.json")
            S.timings_s["grasp"] = round(time.perf_counter() - t, 3)
            S.grasp = {"candidates": len(grasps), "index": grasps.chosen, "reason": grasps.reasons[0], **grasps.info}
            t = time.perf_counter()
            say("plan ...")
            gp = plan_from_grasps(rm, flow, grasps, q_start, steps=steps, speed=speed)
            S.timings_s["plan"] = round(time.perf_counter() - t, 3)
            if gp is None:
                raise _Short("plan", "no grasp in the order is reachable from q0 (no IK solution for it or its pre-grasp)")
            p = gp.plan
            p.metadata.update(gp.info())
            S.plan = {"status": p.status, "message": p.message, "waypoints": int(len(p.times)), "duration_s": round(p.duration, 3),
                      "mean_point_error_m": float(np.nanmean(p.optimisation["mean_point_error"])), **gp.info()}
            S.flow_window = {"frames": list(gp.window), "of": int(flow.num_frames)}
            p.save(stage_dir / "plan.npz")
            S.artifacts["plan"] = str(out / "plan.npz")
            from d2f.plan.viz import plot_plan

            plot_plan(stage_dir / "plan.png", p, rm.lower, rm.upper)
            S.artifacts["plan_plot"] = str(out / "plan.png")
            if not p.success:
                raise _Short("plan", f"planning failed ({p.status}): {p.message}")
            p.save_controller(stage_dir / "plan.d2ftraj", lower=rm.lower, upper=rm.upper, pull=gp.pull)
            S.artifacts["controller"] = str(out / "plan.d2ftraj")
        except _Short as e:
            S.fail(e.stage, e.reason)
        S.timings_s["total"] = round(time.perf_counter() - t_start, 3)
        S.save(stage_dir / "summary.json")
        out.mkdir(parents=True, exist_ok=True)
        for f in stage_dir.iterdir():
            f.replace(out / f.name)
    finally:
        shutil.rmtree(stage_dir, ignore_errors=True)
    return S.to_dict()


class _Short(Exception):
    def __init__(self, stage: str, reason: str):
        super().__init__(reason)
        self.stage, self.reason = stage, reason
