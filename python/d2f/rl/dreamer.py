"""The dreamer of Open Door's RL reference (docs/design.rst, "the dreamer"): a video of the door opening by
itself, performed in the dream's own copy of the scene — the robot hidden, the handle turned and the
hinge swung open frame by frame, rendered from a camera on the opening side, with a relative,
affinely distorted depth video. Like `d2f.tasks.dreamer` it plays the video model and so may move and
read the simulated scene (under `d2f.sim.oracle.role("dreamer")`); `d2f.rl.reference` sees only its
video, the frame-0 view and the door frame the dream was performed in.
"""

from __future__ import annotations

import numpy as np

__all__ = ["SCENE", "dream_camera", "dream_door_opening"]

SCENE = "open_door"


def _smooth(u: float) -> float:
    u = min(max(u, 0.0), 1.0)
    return u * u * u * (10 - 15 * u + 6 * u * u)


EYE, TARGET = (0.15, 0.6, 0.55), (0.68, 0.0, 0.2)  # the dream's camera: from the side the door's face turns to


def dream_camera(world, eye=EYE, target=TARGET):
    """The dream's camera (the scene's front camera's intrinsics, placed at ``eye`` looking at ``target``,
    robot-base calibrated): the scene's front camera sees the door's face turn edge-on as it opens, and
    every track dies; from the opening side it stays in view."""
    import d2f.sim

    front = world.camera("front")
    return d2f.sim.Camera(width=front.width, height=front.height, K=np.asarray(front.K),
                          T_robot_cam=np.asarray(d2f.sim.look_at(np.asarray(eye, float), np.asarray(target, float))),
                          name="door_view")


def dream_door_opening(seed: int = 0, *, frames: int = 40, fps: float = 10.0, open_angle: float = 1.0,
                       handle_angle: float = 0.5, depth: str = "relative"):
    """The dreamed video of the door opening by itself: the handle turns (first 20 %), the hinge swings
    from closed to ``open_angle`` [rad] (15 %–85 %), then holds, seen by `dream_camera`. Returns
    (`d2f.tasks.dreamer.DreamVideo`, the dream's world at frame 0 (for I0 and D0), its camera, T_world_door)."""
    import d2f.sim
    from d2f.sim.oracle import role
    from d2f.tasks.dreamer import DreamVideo
    from d2f.video import prompt_for

    with role("dreamer"):  # the dream performs the motion in its own copy of the scene (d2f.sim.oracle)
        return _dream(seed, frames, fps, open_angle, handle_angle, depth, d2f.sim, DreamVideo, prompt_for)


def _dream(seed, frames, fps, open_angle, handle_angle, depth, sim, DreamVideo, prompt_for):
    world = sim.World.from_scene(SCENE, seed)
    world.set_visible("robot", False)  # paper Sec. III-B: no robot in the generated video
    cam = dream_camera(world)
    names = list(world.joint_names("door"))
    i_hinge, i_handle = names.index("hinge"), names.index("handle")
    q0 = np.asarray(world.joint_positions("door"), float).copy()
    T_door = np.asarray(world.link_pose("door", "base"))
    rgb, dep, joint = [], [], []
    for t in range(frames):
        u = t / (frames - 1)
        q = q0.copy()
        q[i_handle] = handle_angle * (_smooth(u / 0.2) if u < 0.85 else _smooth((1.0 - u) / 0.15))
        q[i_hinge] = open_angle * _smooth((u - 0.15) / 0.7)
        world.set_joint_positions("door", q)
        view = world.render(cam)
        rgb.append(np.array(view.rgb, copy=True))
        dep.append(np.array(view.depth, np.float32, copy=True))
        joint.append(q[i_hinge])
    world.set_joint_positions("door", q0)
    depth_video = np.stack(dep)
    if depth == "relative":  # what a video-depth model gives: an unknown affine map of the depth (dreamer.py)
        rng = np.random.default_rng([seed, 7])
        s, b = float(rng.uniform(0.5, 2.0)), float(rng.uniform(-0.3, 0.3))
        noisy = depth_video * (1.0 + 0.005 * rng.standard_normal(depth_video.shape))
        depth_video = np.where(depth_video > 0, s * noisy + b, 0.0).astype(np.float32)
    prov = {"generator": "sim (door opening by itself)", "scene": SCENE, "seed": int(seed), "frames": frames, "fps": fps,
            "camera": {"eye": list(EYE), "target": list(TARGET)}, "open_angle": open_angle, "handle_angle": handle_angle, "depth": depth,
            "hinge_per_frame": [round(float(h), 5) for h in joint]}
    video = DreamVideo(frames=np.stack(rgb), fps=fps, prompt=prompt_for(SCENE), provenance=prov, depth=depth_video)
    return video, world, cam, T_door
