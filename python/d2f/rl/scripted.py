"""A hand-written opener of Open Door for every embodiment (issue 15): proof that each body can solve
the task as built, through `DoorEnv`'s public action space (TCP delta pose + gripper) alone.

The script, robosuite Door's motion: the TCP comes in front of the lever, fingers across it (closing on
its 0.04 m height), advances onto it and closes; then it turns the lever down about its axis past the
latch; then it pulls the door open along the hinge's arc, the grasp turning with the panel. Each
phase servoes the TCP to a target pose that leads the door's current state by a small step (the lever
or panel pose one increment further), so a grasp that slips is followed, not fought. It reads the
door's state from the environment (privileged: it is a script, not a policy); the bodies differ only
in which TCP axis their fingers close along (`FINGER_AXIS`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["FINGER_AXIS", "SYMMETRIC", "ScriptedOpener", "run_scripted"]

# The TCP axis the fingers close along (every TCP's z is its approach direction).
FINGER_AXIS = {"franka_panda": 1, "spot_arm": 1, "gr1_arm": 0}
# Whether the hand is the same turned half a turn about its approach axis (two like fingers; GR1's
# thumb and finger plate are not).
SYMMETRIC = {"franka_panda": True, "spot_arm": True, "gr1_arm": False}

GRASP_ALONG_LEVER = 0.10  # [m] from the lever's axis: where the fingers close (the lever is 0.15 long)
LEVER_OFFSET = -0.10      # [m] the lever's centre line in its link frame (x: out of the panel is −x)


def _rot(axis: np.ndarray, angle: float) -> np.ndarray:
    a = axis / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def _rotvec(R: np.ndarray) -> np.ndarray:
    c = np.clip((np.trace(R) - 1) / 2, -1.0, 1.0)
    th = np.arccos(c)
    if th < 1e-9:
        return np.zeros(3)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if th > np.pi - 1e-6:  # near π: the axis from the symmetric part
        v = np.sqrt(np.maximum((np.diag(R) + 1) / 2, 0))
        return th * v
    return th * w / (2 * np.sin(th))


class ScriptedOpener:
    """``opener(obs) -> action`` for ``env`` (a `d2f.rl.DoorEnv`); call `reset` after each env reset.
    ``phase`` is "approach", "grasp", "turn", "pull" or "hold"."""

    def __init__(self, env, *, turn_to: float = 0.7, pull_to: float = 1.05, lead: float = 0.08, pull_lead: float = 0.05):
        self.env, self.turn_to, self.pull_to, self.lead, self.pull_lead = env, turn_to, pull_to, lead, pull_lead
        self.finger = FINGER_AXIS[env.embodiment]
        self.reset()

    def reset(self):
        self.phase, self.k, self.regrasps = "approach", 0, 0
        self.sign = None  # +1 or −1: which way the fingers' axis points along the lever's height

    # --- geometry (world frame) ----------------------------------------------------------------
    def _grasp_pose(self, T_handle: np.ndarray, sign: float | None = None) -> np.ndarray:
        """The TCP pose closing on the lever: at the lever's centre line GRASP_ALONG_LEVER from its
        axis, the approach (z) into the door, the fingers along the lever's height."""
        R_h = T_handle[:3, :3]
        x_in, along, up = R_h[:, 0], R_h[:, 1], R_h[:, 2]  # link frame: +x into the panel, +y along the lever
        R = np.zeros((3, 3))
        R[:, 2] = x_in
        R[:, self.finger] = (self.sign if sign is None else sign) * up
        other = 1 - self.finger  # the remaining axis completes a right-handed frame
        R[:, other] = np.cross(R[:, (other + 1) % 3], R[:, (other + 2) % 3])
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = T_handle[:3, 3] + R_h @ np.array([LEVER_OFFSET, GRASP_ALONG_LEVER, 0.0])
        return T

    def _servo(self, T_target: np.ndarray, grip: float, gain: float = 1.0) -> np.ndarray:
        core = self.env.core
        T = np.asarray(core.ee_pose())
        opts = core.options
        dp = (T_target[:3, 3] - T[:3, 3]) * gain / opts.max_translation
        dr = _rotvec(T_target[:3, :3] @ T[:3, :3].T) * gain / opts.max_rotation
        a = np.concatenate([np.clip(dp, -1, 1), np.clip(dr, -1, 1), [grip]])
        return a.astype(np.float32)

    def __call__(self, obs=None) -> np.ndarray:
        core, w = self.env.core, self.env.core.world
        T_h = np.asarray(w.link_pose("door", "handle"))
        T_door = np.asarray(core.door_pose())
        ee = np.asarray(core.ee_pose())
        if self.sign is None:  # a symmetric parallel gripper may close either way round: the nearer one
            self.sign = 1.0
            if SYMMETRIC[self.env.embodiment]:
                turn = [np.linalg.norm(_rotvec(self._grasp_pose(T_h, s)[:3, :3] @ ee[:3, :3].T)) for s in (1.0, -1.0)]
                self.sign = 1.0 if turn[0] <= turn[1] else -1.0
        G = self._grasp_pose(T_h)
        self.k += 1
        if self.phase == "approach":  # in front of the lever, fingers open and across it
            pre = G.copy()
            pre[:3, 3] -= 0.09 * G[:3, 2]
            err = np.linalg.norm(ee[:3, 3] - pre[:3, 3]) + 0.1 * np.linalg.norm(_rotvec(pre[:3, :3] @ ee[:3, :3].T))
            if err < 0.01 or self.k > 150:
                self.phase, self.k = "grasp", 0
            return self._servo(pre, -1.0)
        if self.phase == "grasp":  # onto the lever, then close
            near = np.linalg.norm(ee[:3, 3] - G[:3, 3]) < 0.008
            if near or self.k > 60:
                self.phase, self.k = "close", 0
            return self._servo(G, -1.0)
        if self.phase == "close":
            if self.k > 10:
                self.phase, self.k = "turn", 0
            return self._servo(G, 1.0)
        if self.phase == "turn":  # the lever one step further down about its axis (−x of its link points out)
            if core.handle >= self.turn_to:
                self.phase, self.k = "pull", 0
            R = _rot(-T_h[:3, 0], self.lead)
            T_t = np.eye(4)
            T_t[:3, :3] = R @ G[:3, :3]
            T_t[:3, 3] = T_h[:3, 3] + R @ (G[:3, 3] - T_h[:3, 3])
            return self._servo(T_t, 1.0)
        if self.phase == "pull" and np.linalg.norm(ee[:3, 3] - G[:3, 3]) > 0.05 and core.hinge < 0.3:
            self.phase, self.k = "approach", 0  # the grasp slipped off the lever before the door opened: again
            self.regrasps += 1
            return self._servo(G, -1.0)
        if self.phase == "pull" and core.hinge >= self.pull_to:
            self.phase = "hold"
        # pull: the TCP one step further along the hinge's arc (the door's −z through the panel link's origin)
        hinge_origin = np.asarray(core.panel_pose())[:3, 3]
        R = _rot(-T_door[:3, 2], self.pull_lead if self.phase == "pull" else 0.0)
        T_p = np.eye(4)
        T_p[:3, :3] = R @ ee[:3, :3]
        T_p[:3, 3] = hinge_origin + R @ (ee[:3, 3] - hinge_origin)
        return self._servo(T_p, 1.0)


def run_scripted(embodiment: str, reward: str = "state", *, seed: int = 0, flow=None, horizon: int = 500,
                 stop_at_success: bool = False) -> dict:
    """One seeded episode of `ScriptedOpener` on `DoorEnv(embodiment, reward)`. Returns ``success``,
    ``steps_to_success`` (None if never), ``max_hinge``, ``max_handle`` [rad], ``rewards`` (per step)
    ``r_particle`` (per step, the flow reward's 0.75 t*/t_end; NaN under the state reward), ``phases``
    (per step) and ``regrasps``."""
    from d2f.rl.env import DoorEnv

    env = DoorEnv(embodiment, reward, flow=flow, horizon=horizon)
    obs, _ = env.reset(seed=seed)
    opener = ScriptedOpener(env)
    rewards, particle, phases, first = [], [], [], None
    max_hinge = max_handle = 0.0
    for t in range(horizon):
        a = opener(obs)
        phases.append(opener.phase)
        obs, r, term, trunc, info = env.step(a)
        rewards.append(float(r))
        particle.append(float(info.get("r_particle", np.nan)))
        max_hinge, max_handle = max(max_hinge, info["hinge"]), max(max_handle, info["handle"])
        if info["is_success"] and first is None:
            first = t + 1
            if stop_at_success:
                break
        if term or trunc:
            break
    return {"success": first is not None, "steps_to_success": first, "max_hinge": max_hinge, "max_handle": max_handle,
            "rewards": np.asarray(rewards), "r_particle": np.asarray(particle), "phases": phases, "regrasps": opener.regrasps}
