"""The two Open Door rewards of the paper's appendix ("Open Door Reinforcement Learning Details",
"Reward Functions"), as reusable pieces any Gymnasium environment can call.

`FlowReward` is the 3D-object-flow reward: give it the reference flow P_{1:T} (the object's particles
in the object's own frame, from a video through `d2f.flow`), then call it each step with the *current*
particle positions x̂ (n, 3) and the end-effector position, both in that same object frame::

    reward = FlowReward(points_in_object_frame)          # (T, n, 3), e.g. ReferenceFlow.points
    r, info = reward(current_particles, ee_in_object_frame)

r = r_particle + r_ee with r_particle = 0.75 · t*/t_end, t* = argmin_{t ∈ 1..t_end} mean_i ‖x̂[i] − P_t[i]‖,
and r_ee = 0.25 · (1 − tanh(10 · ‖ee − x̄‖)), x̄ the mean of x̂. How the caller gets x̂ is its own
business; the paper (and `d2f.rl.DoorEnv`) moves the initial particles P_1 with the object's joint
angles instead of tracking them (`initial` gives P_1).

`state_reward` is the handcrafted object-state reward (robosuite's Door): r_reach + r_rot, or 1.0 once
the hinge is past 0.3 rad.
"""

from __future__ import annotations

import numpy as np

__all__ = ["FlowReward", "state_reward"]


def state_reward(gripper_to_handle: float, handle_angle: float, hinge_angle: float) -> float:
    """Paper appendix, object-state reward: r_reach = 0.25 (1 − tanh(10 d)) with d the gripper–handle
    distance [m], r_rot = clip(0.25 |θ_handle| / (0.5π), −0.25, 0.25); 1.0 when θ_hinge > 0.3 rad."""
    if hinge_angle > 0.3:
        return 1.0
    r_reach = 0.25 * (1.0 - np.tanh(10.0 * gripper_to_handle))
    r_rot = float(np.clip(0.25 * abs(handle_angle) / (0.5 * np.pi), -0.25, 0.25))
    return float(r_reach + r_rot)


class FlowReward:
    """The 3D-object-flow reward (paper appendix, "3D Object Flow Reward") for any environment.

    ``flow``: the reference P_{1:T}, (T, n, 3) [m] in the object's frame, or an object with ``points``
    (and optionally ``visible`` (T, n) bool) such as `d2f.rl.ReferenceFlow` or a `d2f.flow.ObjectFlow`
    already expressed in the object frame. ``visible``: which entries to use; an invisible entry's
    position is never read (docs/design.rst), a frame's mean runs over its visible particles among those
    visible in frame 1. ``t_end``: the last frame of the object's motion (1-based, as the paper's
    t ∈ {1 … t_end}); default: the last frame. ``particle_weight`` 0.75 and ``ee_weight`` 0.25 are the
    paper's."""

    def __init__(self, flow, visible: np.ndarray | None = None, *, t_end: int | None = None,
                 particle_weight: float = 0.75, ee_weight: float = 0.25):
        points = np.asarray(getattr(flow, "points", flow), dtype=np.float64)
        if visible is None:
            visible = getattr(flow, "visible", None)
        if points.ndim != 3 or points.shape[2] != 3 or points.shape[0] < 2 or points.shape[1] < 1:
            raise ValueError(f"expected the reference flow as (T, n, 3) with T >= 2, n >= 1, got shape {points.shape}")
        vis = np.ones(points.shape[:2], bool) if visible is None else np.asarray(visible, bool)
        if vis.shape != points.shape[:2]:
            raise ValueError(f"expected visible of shape {points.shape[:2]}, got {vis.shape}")
        keep = vis[0]
        if not keep.any():
            raise ValueError("no particle of the reference flow is visible in its first frame")
        self.points, self.visible = points[:, keep], vis[:, keep]
        if not np.isfinite(self.points[self.visible]).all():
            raise ValueError("the reference flow has non-finite visible positions")
        T = self.points.shape[0]
        self.t_end = T if t_end is None else int(t_end)
        if not 1 <= self.t_end <= T:
            raise ValueError(f"expected 1 <= t_end <= {T}, got {t_end}")
        self.particle_weight, self.ee_weight = float(particle_weight), float(ee_weight)
        # invisible entries never enter a distance: zero them and count the visible ones per frame
        self._P = np.where(self.visible[: self.t_end, :, None], self.points[: self.t_end], 0.0)
        self._w = self.visible[: self.t_end].astype(np.float64)
        self._count = np.maximum(self._w.sum(axis=1), 1.0)

    @property
    def initial(self) -> np.ndarray:
        """P_1: (n, 3) the particles at the reference's first frame, in the object frame."""
        return self.points[0].copy()

    @property
    def n(self) -> int:
        return self.points.shape[1]

    def t_star(self, particles: np.ndarray) -> int:
        """t* ∈ {1 … t_end}: the reference frame closest to ``particles`` (n, 3) (object frame)."""
        x = np.asarray(particles, dtype=np.float64)
        if x.shape != (self.n, 3):
            raise ValueError(f"expected particles of shape ({self.n}, 3), got {x.shape}")
        d = np.linalg.norm(self._P - x[None], axis=2) * self._w  # (t_end, n)
        return int(np.argmin(d.sum(axis=1) / self._count)) + 1

    def __call__(self, particles: np.ndarray, ee: np.ndarray) -> tuple[float, dict]:
        """r = 0.75 · t*/t_end + 0.25 · (1 − tanh(10 ‖ee − x̄‖)); ``particles`` (n, 3) and ``ee`` (3) in
        the object frame [m]. Returns the reward and {"t_star", "r_particle", "r_ee"}."""
        t = self.t_star(particles)
        x_bar = np.asarray(particles, dtype=np.float64).mean(axis=0)
        ee = np.asarray(ee, dtype=np.float64)
        if ee.shape != (3,):
            raise ValueError(f"expected ee with 3 values, got shape {ee.shape}")
        r_particle = self.particle_weight * t / self.t_end
        r_ee = self.ee_weight * (1.0 - np.tanh(10.0 * np.linalg.norm(ee - x_bar)))
        return float(r_particle + r_ee), {"t_star": t, "r_particle": float(r_particle), "r_ee": float(r_ee)}
