"""The reference 3D object flow P_{1:T} of Open Door's RL reward (paper appendix, "3D Object Flow
Reward"): a video of the door opening by itself — the paper's prompt, ``prompt_for("open_door")``: "The
door opens all the way by itself to the right" — dreamed offline in simulation (`d2f.rl.dreamer`: the
robot hidden, the door's handle turned and its hinge swung open frame by frame, rendered from a camera
on the opening side with a relative, affinely distorted depth video), then extracted by the real
front end (`d2f.pipeline.flow.perceive_flow`: tracking on pixels, the depth video aligned to D0,
lifting, the movable-part filter) and expressed in the door's own frame, so that one reference serves
every door pose and every embodiment.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from d2f.rl.dreamer import SCENE, dream_door_opening  # the dream (it alone reads the simulated scene)

__all__ = ["ReferenceFlow", "dream_door_opening", "reference_flow"]


@dataclass
class ReferenceFlow:
    """P_{1:T}: ``points`` (T, n, 3) [m] in the door frame (its articulation base), ``visible`` (T, n)
    bool, ``t_end`` the last frame (1-based) of the door's motion, ``scene`` the scene it was dreamed
    in, ``provenance`` (the dream and the flow's)."""

    points: np.ndarray
    visible: np.ndarray
    t_end: int
    scene: str = SCENE
    provenance: dict = field(default_factory=dict)

    def save(self, path: str | Path) -> Path:
        from d2f._atomic import atomic_path

        path = Path(path)
        with atomic_path(path, suffix=".npz") as tmp:
            np.savez_compressed(tmp, points=self.points, visible=self.visible, t_end=self.t_end, scene=self.scene,
                                provenance=json.dumps(self.provenance, default=str))
        return path

    @classmethod
    def load(cls, path: str | Path, scene: str = SCENE) -> "ReferenceFlow":
        """Reads a saved reference; ValueError if it is not one, or was dreamed in another scene."""
        try:
            with np.load(path, allow_pickle=False) as z:
                ref = cls(np.asarray(z["points"], float), np.asarray(z["visible"], bool), int(z["t_end"]), str(z["scene"]),
                          json.loads(str(z["provenance"])))
        except (OSError, KeyError, ValueError, EOFError):
            raise ValueError(f"{path}: not a reference flow (an .npz written by d2f.rl.ReferenceFlow.save)") from None
        if ref.scene != scene:
            raise ValueError(f"{path}: a reference flow for the scene {ref.scene!r}, not {scene!r}")
        return ref


def reference_flow(seed: int = 0, *, frames: int = 40, num_points: int = 128) -> ReferenceFlow:
    """Dreams the door opening (`dream_door_opening`), extracts its 3D object flow with `d2f.flow`
    (the user's click on the panel grown over D0, the relative depth video aligned to D0) and
    expresses it in the door frame. ``t_end``: the first frame by which the particles have covered
    97 % of their largest mean displacement (the depth noise keeps a resting flow jittering)."""
    from d2f.pipeline.flow import LocalizerSpec, make_localizer, perceive_flow
    from d2f.flow.camera import Camera
    from d2f.observation import Observation
    from d2f.video import prompt_for

    from d2f.sim.oracle import SimOracle

    video, world, cam, T_door = dream_door_opening(seed, frames=frames)
    view = world.render(cam)  # I0 and D0: the robot's calibrated view of the closed door (the robot hidden)
    obs = Observation(np.array(view.rgb, copy=True), np.array(view.depth, np.float32, copy=True),
                      Camera(cam.width, cam.height, np.asarray(cam.K), np.asarray(cam.T_robot_cam)), instruction=prompt_for(SCENE))
    # the user's one click on the door panel (the oracle plays the person, as for the tasks)
    click = SimOracle(world).click("door", link="hinge", view=view)
    loc = make_localizer(LocalizerSpec(point=click), obs)
    flow = perceive_flow(obs, video, loc, num_points=num_points, depth="video", hand=False, object_name="door", seed=seed)
    pts = np.asarray(flow.points, float)
    vis = np.asarray(flow.visible, bool)
    inv = np.linalg.inv(T_door)
    door = np.where(vis[..., None], pts @ inv[:3, :3].T + inv[:3, 3], np.nan)
    # t_end: the last frame of motion (paper: "the last timestep of the object motion")
    keep = vis.all(axis=0)
    if keep.sum() < 3:
        raise ValueError(f"the door's flow keeps only {int(keep.sum())} particles visible in every frame: too few for a reference")
    disp = np.linalg.norm(door[:, keep] - door[:1, keep], axis=2).mean(axis=1)
    t_end = int(np.argmax(disp >= 0.97 * disp.max())) + 1  # 1-based; where 97 % of the way is done
    prov = {"dream": video.provenance, "flow": {k: flow.provenance.get(k) for k in ("backends", "num_points", "visible_fraction")},
            "click": f"({click[0]}, {click[1]}): the user's click on the door panel, played by the oracle (its visible centre)",
            "T_world_door": T_door.tolist(), "frame": "door (the articulation's base)"}
    return ReferenceFlow(door, vis, t_end, SCENE, prov)
