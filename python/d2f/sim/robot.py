"""The simulated robot's senses: what its calibrated camera and its joints give (issue 12).

A robot's camera is calibrated to the robot's *base*, and so are the simulator's cameras: a scene's
``T_robot_cam`` / ``look_at`` place a camera relative to the robot's base (the renderer composes it
with the base's pose in the world). :func:`calibrated_camera` hands it over as that calibration, so
everything downstream is in the base frame whether or not the base sits at the world's origin (the
displaced-base scenes test it). :func:`observe` renders the robot-free RGB-D view the pipeline starts
from (paper Sec. III-B: the robot out of view) — RGB and depth only, never the segmentation.
"""

from __future__ import annotations

import numpy as np

__all__ = ["calibrated_camera", "observe"]


def calibrated_camera(world, name: str = "front"):
    """The world's camera ``name`` as a `d2f.flow.Camera` calibrated to the robot base."""
    from d2f.flow.camera import Camera

    cam = world.camera(name)
    return Camera(cam.width, cam.height, np.asarray(cam.K), np.asarray(cam.T_robot_cam))


def observe(world, camera: str = "front", instruction: str = "", *, hide_robot: bool = True):
    """An `d2f.observation.Observation` of the world from ``camera`` (the robot hidden when
    ``hide_robot``), with the arm's joints and the gripper's width."""
    from d2f.observation import Observation

    cam = world.camera(camera)
    if hide_robot:
        world.set_visible("robot", False)
    try:
        view = world.render(cam)
        rgb, depth = np.array(view.rgb, copy=True), np.array(view.depth, dtype=np.float32, copy=True)
    finally:
        if hide_robot:
            world.set_visible("robot", True)
    return Observation(rgb, depth, calibrated_camera(world, camera), q=np.asarray(world.robot_q).copy(),
                       gripper_width=float(world.gripper_width), instruction=instruction,
                       source={"sim": world.scene_name if hasattr(world, "scene_name") else "d2f.sim", "camera": camera})
