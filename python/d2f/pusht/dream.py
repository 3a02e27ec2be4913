"""The Push-T dream and its 3D object flow (paper Sec. IV "Push-T": Wan2.1 prompted with the start
frame and a goal image of the T centred on the board; Sec. III-B for the flow).

`PushTDreamer` is the offline ``sim`` video generator for this task. In a copy of the scene (the
original world's sampled T pose written in, `d2f.tasks.dreamer.compose_scene`) a skin-coloured
finger enters, and the T slides and rotates at constant speed along the straight pose path to the
goal (translation and the shortest yaw change together) while the finger stays on its trailing side;
then the finger lifts away and the last frames show the T at rest at the goal — the goal image. The
frames are rendered from the task camera with the simulator's depth (standing in for the video-depth
estimator, as for the other tasks). Nothing of the planner reads the dream's T poses: the flow comes
out of `d2f.flow.extract_flow` (given mask from the renderer's segmentation of I0, Lucas–Kanade
tracks, lifted with the depth video), like the other tasks' flow.

Defaults: 81 frames (Wan2.1's clip length) at 16 fps; the T's tip then moves at most ~4 mm per frame,
under half of its texture's 1 cm checker period, which the tracker needs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from d2f.pusht.shape import TShape, pose2d, pose_from_2d, wrap_angle

__all__ = ["PushTDreamer", "boundary_points", "dream_and_flow", "dreamed_flow", "finger_body"]

_SKIN = [0.86, 0.64, 0.52]
_SKIN2 = [0.74, 0.52, 0.42]
_AWAY = np.array([0.0, 0.0, 5.0])
FINGER_RADIUS = 0.009


def _hide_robot(world) -> None:
    """The robot out of the picture (paper Sec. III-B), when the scene has one; the pusher likewise."""
    from d2f.tasks.dreamer import hide

    hide(world, "robot", "pusher")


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
    pose starts the dream."""

    name = "sim"

    def __init__(self, seed: int = 0, *, frames: int = 81, fps: float = 16.0, camera: str = "front",
                 scene: str | Path = "push_t", hold_frames: int = 6):
        if int(frames) < hold_frames + 8:
            raise ValueError(f"the Push-T dreamer needs at least {hold_frames + 8} frames, got {frames}")
        self.seed, self.frames, self.fps, self.camera = int(seed), int(frames), float(fps), camera
        self.scene, self.hold = scene, int(hold_frames)
        self.shape = TShape.from_scene(scene)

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
                "finger": "skin-coloured finger moved kinematically on the T's trailing side; the robot hidden",
                "depth": "the simulator's depth of each dreamed frame (stands in for the video-depth estimator)"}
        for name, given, ours in (("I0", rgb0, frames[0]), ("goal_image", goal, frames[-1])):
            if given is not None:
                g = np.asarray(given)
                prov[f"{name}_max_diff"] = int(np.abs(ours.astype(int) - g.astype(int)).max()) if g.shape == ours.shape else None
        prov["masks"] = "the renderer's segmentation of the T in each frame (stands in for SAM 2's video propagation)"
        return DreamVideo(frames=frames, fps=self.fps, prompt=instruction or prompt_for("push_t"), provenance=prov,
                          thumb=finger, depth=np.stack(depths), masks=np.stack(masks))

    def goal_image(self) -> np.ndarray:
        """The goal image the paper prompts with: the T at rest at the goal, the robot hidden, from the
        task camera."""
        world = self._world()
        T0 = np.asarray(world.body_pose("tblock"))
        world.set_body_pose("tblock", pose_from_2d(self.shape.goal, float(T0[2, 3])))
        return world.render(world.camera(self.camera)).rgb.copy()


def dreamed_flow(initial_state: int, *, scene: str | Path = "push_t", frames: int = 81, camera: str = "front",
                 num_points: int = 256, seed: int = 0):
    """The T's 3D object flow for the scene seed ``initial_state``: observe I0/D0 (robot hidden), dream
    the video, run `d2f.flow.extract_flow`. Returns the `d2f.flow.ObjectFlow` (robot frame)."""
    return dream_and_flow(initial_state, scene=scene, frames=frames, camera=camera, num_points=num_points, seed=seed)[1]


def dream_and_flow(initial_state: int, *, scene: str | Path = "push_t", frames: int = 81, camera: str = "front",
                   num_points: int = 256, seed: int = 0, generator=None):
    """(the `Video`, its `d2f.flow.ObjectFlow`) for the scene seed ``initial_state``; see `dreamed_flow`.

    ``generator``: a `d2f.video.VideoGenerator` (e.g. `d2f.video.FileGenerator`) to take the video from
    instead of the dream; it gets the prompt, I0 and the goal image. Without a depth video its flow is
    lifted in rigid mode (PnP of the 2D tracks against D0's points — the T is rigid) and there are no
    per-frame masks."""
    import d2f.sim
    from d2f.flow import Camera, FlowOptions, FlowStages, GivenMask, ProvidedDepth, extract_flow, make_inputs
    from d2f.video import prompt_for

    world = d2f.sim.World.from_scene(scene, initial_state)
    _hide_robot(world)
    cam = world.camera(camera)
    view = world.render(cam)
    mask = view.seg == world.segmentation_id("tblock")
    if not mask.any():
        raise ValueError(f"the T is not in camera {camera!r}'s view for scene seed {initial_state}")
    dreamer = PushTDreamer(initial_state, frames=frames, camera=camera, scene=scene)
    video = (generator or dreamer).generate(prompt_for("push_t"), view.rgb, dreamer.goal_image())
    depth = getattr(video, "depth", None)
    masks = getattr(video, "masks", None)
    fcam = Camera.of(cam)
    inputs = make_inputs(video.frames, view.rgb.copy(), view.depth.copy(), fcam, fps=video.fps,
                         instruction=video.prompt, object_name="tblock", depth_video=depth)
    stages = FlowStages(GivenMask(mask), depth=ProvidedDepth(depth) if depth is not None else "rigid", part_masks=masks)
    flow = extract_flow(inputs, stages, FlowOptions(n=num_points, seed=seed))
    flow.provenance["video"] = video.provenance
    flow.provenance["mask"] = "given: the simulator's segmentation of I0 (the offline default localiser)"
    flow.provenance["part_masks"] = video.provenance.get("masks", "none")
    return video, flow
