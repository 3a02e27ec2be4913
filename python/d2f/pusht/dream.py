"""The Push-T dream and its 3D object flow (paper Sec. IV "Push-T": Wan2.1 prompted with the start
frame and a goal image of the T centred on the board; Sec. III-B for the flow).

`PushTDreamer` is the offline ``sim`` video generator for this task. In a copy of the scene (the
original world's sampled T pose written in, `d2f.tasks.dreamer.compose_scene`) a skin-coloured
finger enters, and the T slides and rotates at constant speed along the straight pose path to the
goal (translation and the shortest yaw change together) while the finger stays on its trailing side;
then the finger lifts away and the last frames show the T at rest at the goal — the goal image. The
frames are rendered from the task camera. The dreamer is the stand-in for a video model, so it may
know the scene: it reads the simulator inside its oracle role (``"dreamer"``, `d2f.sim.oracle`). What
it hands over is what a video model gives — frames, and, as a video-depth model would, a *relative*
depth video (the simulator's depth through an unknown affine map with noise) — unless asked for the
oracle's extras: metric depth and per-frame masks of the T (``--oracle``).

Nothing of the planner reads the dream's T poses: the flow comes out of `d2f.flow.extract_flow`, like
the other tasks' flow: the T localised on I0 by the same segmentation the planner uses
(`d2f.pusht.segment`, from D0), Lucas–Kanade tracks, and rigid-mode lifting (PnP of the tracks
against D0's points — the T is rigid) by default; ``depth="relative"`` lifts with the dream's relative
depth aligned to D0 by scale and shift instead. Under ``--oracle``: the renderer's segmentation of I0,
the dream's metric depth and masks (today's shortcuts, the upper bound).

Defaults: 81 frames (Wan2.1's clip length) at 16 fps; the T's tip then moves at most ~4 mm per frame,
under half of its texture's 1 cm checker period, which the tracker needs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from d2f.pusht.shape import TShape, pose2d, pose_from_2d, wrap_angle

__all__ = ["DEPTHS", "PushTDreamer", "boundary_points", "dream_and_flow", "dreamed_flow", "finger_body", "relative_depth"]

DEPTHS = ("relative", "metric", "none")  # what the dream's depth video is

_SKIN = [0.86, 0.64, 0.52]
_SKIN2 = [0.74, 0.52, 0.42]
_AWAY = np.array([0.0, 0.0, 5.0])
FINGER_RADIUS = 0.009


def _hide_robot(world) -> None:
    """The robot out of the picture (paper Sec. III-B), when the scene has one; the pusher likewise."""
    from d2f.tasks.dreamer import hide

    hide(world, "robot", "pusher")


def relative_depth(depth: np.ndarray, seed: int) -> np.ndarray:
    """A video-depth model's view of metric ``depth`` (T,H,W) [m]: s·z·(1 + 0.005 n) + b with s in
    [0.5, 2] and b in [−0.3, 0.3] m drawn from ``seed`` (unknown to the pipeline, which aligns it to
    D0), n standard normal per pixel; 0 stays 0. The same map as the tasks' sim dreamer."""
    rng = np.random.default_rng([int(seed), 7])
    s, b = float(rng.uniform(0.5, 2.0)), float(rng.uniform(-0.3, 0.3))
    noisy = depth * (1.0 + 0.005 * rng.standard_normal(depth.shape))
    return np.where(depth > 0, s * noisy + b, 0.0).astype(np.float32)


def finger_body(radius: float = FINGER_RADIUS, name: str = "finger") -> dict:
    """A pushing finger as a scene body (a long upright capsule: a hand above it would hide the T from
    the oblique task camera, and Lucas–Kanade, unlike CoTracker3, does not pick lost points up again);
    origin on its axis at table height."""
    return {
        "name": name,
        "mass": 0.1,
        "shapes": [
            {"type": "capsule", "radius": radius, "length": 0.16, "pose": {"xyz": [0.0, 0.0, 0.105]}},
        ],
        "material": {"friction": 0.8, "pattern": "noise", "color": _SKIN, "color2": _SKIN2, "texture_scale": 0.01,
                     "texture_seed": 11},
        "pose": {"xyz": _AWAY.tolist()},
    }


def boundary_points(shape: TShape, spacing: float = 0.005) -> tuple[np.ndarray, np.ndarray]:
    """Points (M,2) on the outline of the T's footprint in the block frame and their outward unit
    normals (M,2) (the rectangles' edges, without the parts inside another rectangle)."""
    pts, nrm = [], []
    for c, h in zip(shape.centres, shape.halves):
        for axis in (0, 1):
            other = 1 - axis
            ts = np.arange(-h[other] + spacing / 2, h[other], spacing)
            for sign in (-1.0, 1.0):
                p = np.zeros((len(ts), 2))
                p[:, axis] = c[axis] + sign * h[axis]
                p[:, other] = c[other] + ts
                n = np.zeros_like(p)
                n[:, axis] = sign
                pts.append(p)
                nrm.append(n)
    pts, nrm = np.concatenate(pts), np.concatenate(nrm)
    outside = shape.distance((0.0, 0.0, 0.0), pts + 1e-4 * nrm) > 0  # drop edges shared with another box
    return pts[outside], nrm[outside]


def _contact(shape: TShape, start, goal) -> np.ndarray:
    """The block-frame point where the dream's finger rests: the outline point whose motion along the
    whole path most pushes into the block (largest −n·d)."""
    p, n = boundary_points(shape)
    a = pose_from_2d(start)[:2, :2]
    b = pose_from_2d(goal)[:2, :2]
    d = (p @ b.T + goal[:2]) - (p @ a.T + start[:2])       # world displacement of each outline point
    n0 = n @ a.T
    score = -(n0 * d).sum(axis=1)
    i = int(np.argmax(score))
    return np.r_[p[i] + n[i] * (FINGER_RADIUS + 0.001)]


class PushTDreamer:
    """``VideoGenerator`` "sim" for Push-T (see the module doc). ``seed`` is the scene seed whose T
    pose starts the dream. ``depth``: the depth video it hands over — ``"relative"`` (default: what a
    video-depth model gives, `relative_depth`), ``"metric"`` (the simulator's, oracle only) or
    ``"none"``; ``masks``: also hand over the T's per-frame masks (oracle only). ``oracle``: the
    episode's `d2f.sim.oracle.SimOracle`, whose ``"dreamer"`` role it reads the simulator in."""

    name = "sim"

    def __init__(self, seed: int = 0, *, frames: int = 81, fps: float = 16.0, camera: str = "front",
                 scene: str | Path = "push_t", hold_frames: int = 6, depth: str = "relative", masks: bool = False,
                 oracle=None):
        if int(frames) < hold_frames + 8:
            raise ValueError(f"the Push-T dreamer needs at least {hold_frames + 8} frames, got {frames}")
        if depth not in DEPTHS:
            raise ValueError(f"expected depth in {DEPTHS}, got {depth!r}")
        self.seed, self.frames, self.fps, self.camera = int(seed), int(frames), float(fps), camera
        self.scene, self.hold, self.depth_kind, self.report_masks = scene, int(hold_frames), depth, bool(masks)
        self.shape = TShape.from_scene(scene)
        self.oracle = oracle

    def _role(self):
        """The dreamer's oracle role (roles are the thread's: without the episode's oracle, any opens it)."""
        from d2f.sim.oracle import SimOracle

        return (self.oracle if self.oracle is not None else SimOracle(None)).role("dreamer")

    def _world(self):
        from d2f.tasks.dreamer import dream_world

        world = dream_world(self.scene, self.seed, finger_body())[1]
        _hide_robot(world)  # the pusher too
        return world

    def poses(self, start) -> np.ndarray:
        """(frames, 3) planar T poses of the dream from ``start`` (x, y, yaw): still at frame 0, constant
        speed to the goal, then held for the last ``hold_frames``."""
        start = np.asarray(start, float)
        goal = self.shape.goal
        delta = np.r_[goal[:2] - start[:2], wrap_angle(goal[2] - start[2])]
        moving = self.frames - self.hold
        s = np.clip(np.arange(self.frames) / (moving - 1), 0.0, 1.0)
        return start + s[:, None] * delta

    def generate(self, instruction: str = "", rgb0: np.ndarray | None = None, goal: np.ndarray | None = None):
        with self._role():
            return self._generate(instruction, rgb0, goal)

    def _generate(self, instruction, rgb0, goal):
        from d2f.tasks.dreamer import DreamVideo
        from d2f.video import prompt_for

        world = self._world()
        cam = world.camera(self.camera)
        T0 = np.asarray(world.body_pose("tblock"))
        z = float(T0[2, 3])
        poses = self.poses(pose2d(T0))
        tip = _contact(self.shape, poses[0], poses[-1])
        frames, depths, masks = [], [], []
        t_id = world.segmentation_id("tblock")
        finger = np.full((self.frames, 3), np.nan)
        moving = self.frames - self.hold
        for t, p in enumerate(poses):
            T = pose_from_2d(p, z)
            world.set_body_pose("tblock", T0 if t == 0 else T)
            F = np.eye(4)
            if 0 < t < moving:
                F[:3, 3] = (T @ np.r_[tip, -z + self.shape.platform_lower[2] + 0.005, 1.0])[:3]
                finger[t] = F[:3, 3]
            elif t >= moving and t < moving + 3:  # lifting away
                F[:3, 3] = (T @ np.r_[tip, 0.0, 1.0])[:3] + [0.0, 0.0, 0.08 * (t - moving + 1)]
            else:
                F[:3, 3] = _AWAY
            world.set_body_pose("finger", F)
            view = world.render(cam)
            frames.append(view.rgb.copy())
            depths.append(view.depth.copy())
            masks.append(view.seg == t_id)
        frames = np.stack(frames)
        prov = {"generator": "sim", "task": "push_t", "scene": str(self.scene), "seed": self.seed, "frames": self.frames,
                "fps": self.fps, "camera": self.camera,
                "motion": "constant-speed straight pose path (x, y, shortest yaw) to the goal, then held",
                "finger": "skin-coloured finger moved kinematically on the T's trailing side; the robot hidden"}
        for name, given, ours in (("I0", rgb0, frames[0]), ("goal_image", goal, frames[-1])):
            if given is not None:
                g = np.asarray(given)
                prov[f"{name}_max_diff"] = int(np.abs(ours.astype(int) - g.astype(int)).max()) if g.shape == ours.shape else None
        depth = np.stack(depths)
        if self.depth_kind == "metric":
            prov["depth"] = "the simulator's exact depth of each dreamed frame (oracle)"
        elif self.depth_kind == "relative":
            depth = relative_depth(depth, self.seed)
            prov["depth"] = ("relative: the simulator's depth through an unknown affine map with 0.5 % noise "
                             "(stands in for a video-depth model; align it to D0)")
        else:
            depth = None
            prov["depth"] = "none"
        if self.report_masks:
            prov["masks"] = "the renderer's segmentation of the T in each frame (oracle; stands in for SAM 2's video propagation)"
        else:
            prov["masks"] = "none (a video model reports no masks)"
        return DreamVideo(frames=frames, fps=self.fps, prompt=instruction or prompt_for("push_t"), provenance=prov,
                          thumb=finger, depth=depth, masks=np.stack(masks) if self.report_masks else None)

    def goal_image(self) -> np.ndarray:
        """The goal image the paper prompts with: the T at rest at the goal, the robot hidden, from the
        task camera."""
        with self._role():
            return self._goal_image()

    def _goal_image(self) -> np.ndarray:
        world = self._world()
        T0 = np.asarray(world.body_pose("tblock"))
        world.set_body_pose("tblock", pose_from_2d(self.shape.goal, float(T0[2, 3])))
        return world.render(world.camera(self.camera)).rgb.copy()


def dreamed_flow(initial_state: int, *, scene: str | Path = "push_t", frames: int = 81, camera: str = "front",
                 num_points: int = 256, seed: int = 0, oracle: bool = False, depth: str = "planar"):
    """The T's 3D object flow for the scene seed ``initial_state``: observe I0/D0, dream the video, run
    `d2f.flow.extract_flow` (see `dream_and_flow`). Returns the `d2f.flow.ObjectFlow` (robot frame)."""
    return dream_and_flow(initial_state, scene=scene, frames=frames, camera=camera, num_points=num_points, seed=seed,
                          oracle=oracle, depth=depth)[1]


FLOW_DEPTHS = ("planar", "rigid", "relative")  # how the non-oracle flow is lifted


def dream_and_flow(initial_state: int, *, scene: str | Path = "push_t", frames: int = 81, camera: str = "front",
                   num_points: int = 256, seed: int = 0, generator=None, oracle: bool = False, depth: str = "planar",
                   world=None, sim=None):
    """(the `Video`, its `d2f.flow.ObjectFlow`) for the scene seed ``initial_state``.

    The pipeline's side reads only the task camera's RGB-D and calibration (I0, D0, K, T_robot_cam):
    the T's mask on I0 is segmented from D0 (`d2f.pusht.segment`), and the flow is lifted by planar
    rigid PnP against D0 (``depth="planar"``, the default: `d2f.pusht.lift`, the T slides on the board),
    by general rigid mode (``"rigid"``, 6-DoF PnP against D0) or with the dream's relative depth aligned
    to D0 by scale and shift (``"relative"``). ``world``: the episode's world, whose cameras the
    pipeline renders, with ``sim``, its `SimOracle`, for the dreamer (else both are made here from the
    scene seed). ``oracle``: today's shortcuts, the upper bound — the renderer's segmentation of I0,
    the dream's metric depth and per-frame masks.

    ``generator``: a `d2f.video.VideoGenerator` (e.g. `d2f.video.FileGenerator`) to take the video from
    instead of the dream; it gets the prompt, I0 and the goal image. Without a depth video its flow is
    lifted against D0 (planar PnP; 6-DoF rigid mode under the oracle) and there are no per-frame masks."""
    import d2f.sim
    from d2f.flow import Camera, FlowOptions, FlowStages, GivenMask, ProvidedDepth, extract_flow, make_inputs
    from d2f.pusht.perception import Perception
    from d2f.pusht.segment import TLocalizer
    from d2f.sim.oracle import SimOracle
    from d2f.video import prompt_for

    if depth not in FLOW_DEPTHS:
        raise ValueError(f"expected depth in {FLOW_DEPTHS}, got {depth!r}")
    if world is None:
        world = d2f.sim.World.from_scene(scene, initial_state)
        sim = SimOracle(world, camera)
    elif sim is None:
        raise ValueError("dream_and_flow with a world needs its SimOracle (sim) for the dreamer")
    cam = world.camera(camera)
    view = world.render(cam)  # the pusher is parked out of sight; I0 and D0 are what the camera gives
    fcam = Camera.of(cam)
    shape = TShape.from_scene(scene)
    perception = Perception(shape, oracle=sim if oracle else None)
    if oracle:
        localizer = GivenMask(perception.mask(view, cam))
    else:
        localizer = TLocalizer(view.depth, fcam, perception.segmenter)
    dreamer = PushTDreamer(initial_state, frames=frames, camera=camera, scene=scene,
                           depth="metric" if oracle else ("relative" if depth == "relative" else "none"), masks=oracle,
                           oracle=sim)
    video = (generator or dreamer).generate(prompt_for("push_t"), view.rgb, dreamer.goal_image())
    dv = getattr(video, "depth", None)
    masks = getattr(video, "masks", None) if oracle else None
    inputs = make_inputs(video.frames, view.rgb.copy(), view.depth.copy(), fcam, fps=video.fps,
                         instruction=video.prompt, object_name="tblock", depth_video=dv)
    if dv is None:
        source = "rigid"
    elif oracle:
        source = ProvidedDepth(dv)
    else:
        source = ProvidedDepth(dv, align=True)
    # Push-T keeps Lucas–Kanade: its dynamics models and the 100/100 table were made on LK flows of
    # these top-down renders, and the real-video tracker hides more of the T under the pusher there
    from d2f.flow.track import LucasKanade

    stages = FlowStages(localizer, tracker=LucasKanade(), depth=source, part_masks=masks)
    flow = extract_flow(inputs, stages, FlowOptions(n=num_points, seed=seed))
    if isinstance(source, str) and depth == "planar" and not oracle:
        from d2f.pusht.lift import planar_lift

        flow = planar_lift(flow, view.depth, perception.segmenter.fit(_board_points(view, fcam)))
    flow.provenance["video"] = video.provenance
    flow.provenance["mask"] = ("given: the simulator's segmentation of I0 (oracle)" if oracle else
                               "the T segmented from D0: board plane + the T's height band (d2f.pusht.segment)")
    flow.provenance["part_masks"] = video.provenance.get("masks", "none") if masks is not None else "none"
    flow.provenance["perception"] = {"oracle": bool(oracle),
                                     "localizer": "simulator segmentation of I0 (oracle)" if oracle else localizer.name,
                                     "depth": _depth_name(source, oracle, depth)}
    return video, flow


def _board_points(view, camera) -> np.ndarray:
    d = np.asarray(view.depth)
    v, u = np.nonzero(d[::4, ::4] > 0)
    v, u = 4 * v, 4 * u
    return camera.cam_to_robot(camera.backproject(np.stack([u, v], axis=1).astype(np.float64), d[v, u]))


def _depth_name(source, oracle: bool, depth: str = "rigid") -> str:
    """How the flow was lifted, in words (``source`` None: as the default dream would be)."""
    if source is None:
        source = object() if oracle else "rigid"
    if isinstance(source, str):
        return ("planar-pnp (the tracks against D0, planar motion on the board's plane)" if depth == "planar" and not oracle
                else "rigid-pnp (PnP of the tracks against D0)")
    return "dream metric depth (oracle)" if oracle else "dream relative depth aligned to D0 (scale and shift)"
