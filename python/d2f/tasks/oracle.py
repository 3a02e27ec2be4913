"""``--oracle`` for the tasks (issue 12): the simulator's truth standing in for perception — a named
upper bound for ablations, never the default. Everything here reads the run's
`d2f.sim.oracle.SimOracle` in its ``"oracle"`` role: the object's mask and its movable link's from
the renderer's segmentation of I0, the other segmented bodies as obstacles, the dreamer's metric
depth and its scripted pinch point as the thumb.
"""

from __future__ import annotations

import numpy as np

from d2f.tasks.specs import TaskSpec

__all__ = ["ORACLE_PERCEPTION", "oracle_flow"]

# the summary's "perception" record of an oracle run (`d2f.pipeline.summary.Perception`)
ORACLE_PERCEPTION = dict(oracle=True, localizer="oracle: the simulator's segmentation of I0",
                         depth="oracle: the dreamer's exact metric depth video",
                         hand="oracle: the dreamer's scripted pinch point",
                         grasp_cloud="oracle: D0 inside the segmentation of the object (its movable link)",
                         obstacles="oracle: D0 of the other segmented bodies; the table at its true height")


def oracle_flow(obs, video, spec: TaskSpec, oracle, *, num_points=None, warn=None):
    """The flow from the segmentation's mask of the object on I0 (the dreamer's metric depth video
    when it has one, else rigid mode with the movable link as a part), the dreamer's pinch point as
    the thumb (robot base frame); returns (flow, mask, {"grasp": mask, "obstacles": mask}) for the
    grasp stage. ValueError when the object is not in view."""
    from d2f.flow import GivenMask
    from d2f.pipeline.flow import perceive_flow

    articulated = spec.kind == "articulated"
    with oracle.role("oracle"):
        view = oracle.render()
        mask = oracle.mask(spec.object, view=view)
        moving = oracle.mask(spec.object, link=spec.joint, view=view) if articulated else None
        others = (np.asarray(view.seg) > 0) & ~mask & ~oracle.mask("table", view=view)
    if not mask.any():
        raise ValueError(f"the {spec.object} is not in the camera's view")
    dv = getattr(video, "depth", None)
    flow = perceive_flow(obs, video, GivenMask(mask), num_points=num_points,
                         depth="metric-video" if dv is not None else "rigid",
                         parts=None if (dv is not None or not articulated) else moving.astype(np.int32),
                         hand=False, movable_only=articulated, warn=warn)
    if video.thumb is not None:  # the dreamer's pinch point, world frame → the robot base
        th = np.asarray(video.thumb, dtype=np.float64)
        with oracle.role("oracle"):
            T_base = np.asarray(oracle.world.robot_base_pose)
        flow.thumb = (th - T_base[:3, 3]) @ T_base[:3, :3]
    flow.provenance["mask"] = "oracle: the simulator's segmentation of I0"
    return flow, mask, {"grasp": moving if articulated else mask, "obstacles": others}
