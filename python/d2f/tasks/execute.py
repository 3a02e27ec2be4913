"""Robot motions in the Bullet world for a run: joint moves, straight TCP lines by IK, the plan, all
stepped here so that a rollout video can be rendered on the way (the same motor targets as
``World.follow_trajectory``: q(τ) and q̇(τ) of the planner's sampler every physics step)."""

from __future__ import annotations

import numpy as np

from d2f import _core

__all__ = ["Driver", "IkFailure"]


class IkFailure(Exception):
    """A TCP pose the robot cannot reach (an expected outcome: it becomes the run's failure reason)."""


class Driver:
    """Moves the simulated Franka and records frames from ``camera`` every ``1 / fps`` s (``fps`` 0: none)."""

    def __init__(self, world, robot, camera=None, fps: float = 10.0):
        self.world, self.robot, self.camera, self.fps = world, robot, camera, float(fps)
        self.frames: list[np.ndarray] = []
        self._every = max(1, int(round(1.0 / (fps * world.timestep)))) if fps > 0 else 0
        self._n = 0
        self.max_tracking_error = 0.0
        self._T_base = np.asarray(world.robot_base_pose)  # poses given to ik / line are in the base frame

    def record(self) -> None:
        if self.camera is not None and self._every:
            self.frames.append(self.world.render(self.camera).rgb.copy())

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            self.world.step(1)
            self._n += 1
            if self._every and self._n % self._every == 0:
                self.record()

    def follow(self, trajectory, settle: float = 0.25) -> None:
        """Follows a JointTrajectory from now (τ = 0) and holds its end for ``settle`` s."""
        w, dt = self.world, self.world.timestep
        t_end = float(trajectory.times[-1]) + settle
        n = int(np.ceil(t_end / dt - 1e-9))
        for s in range(n):
            q, qd, _ = trajectory.sample(np.array([(s + 1) * dt]))
            w.set_robot_targets(q[0], qd[0])
            self.step(1)
            self.max_tracking_error = max(self.max_tracking_error, float(np.abs(q[0] - w.robot_q).max()))
            if not np.isfinite(w.robot_q).all():
                raise FloatingPointError("the simulation became unstable")
        q, _, _ = trajectory.sample(np.array([t_end]))
        w.set_robot_targets(q[0], np.zeros(7))

    def move_joints(self, q_goal, speed: float = 0.8, min_time: float = 0.6) -> None:
        """A rest-to-rest joint move at about ``speed`` rad/s on the largest joint."""
        q0 = np.asarray(self.world.robot_q)
        T = max(min_time, float(np.abs(np.asarray(q_goal) - q0).max()) / speed)
        self.follow(_core.JointTrajectory(np.array([0.0, T]), np.stack([q0, q_goal])))

    def ik(self, pose, seed) -> np.ndarray:
        r = self.robot.ik(np.asarray(pose, dtype=np.float64), np.asarray(seed, dtype=np.float64))
        if not r.success:
            raise IkFailure(f"no IK solution for the TCP at {np.round(np.asarray(pose)[:3, 3], 3).tolist()}")
        return np.asarray(r.q)

    def line(self, pose_from, pose_to, q_seed, steps: int = 8, duration: float = 1.0) -> np.ndarray:
        """A straight TCP line (orientation of ``pose_to``) by IK (`d2f.pipeline.plan.tcp_line_ik`, from
        the measured configuration); returns the last configuration. IkFailure (before moving) when a
        point has no IK solution or the solutions flip."""
        from d2f.pipeline.plan import tcp_line_ik

        try:
            qs = tcp_line_ik(self.robot, pose_from, pose_to, q_seed, steps, q_from=np.asarray(self.world.robot_q))
        except ValueError as e:
            raise IkFailure(str(e)) from None
        q = qs[-1]
        self.follow(_core.JointTrajectory(np.linspace(0.0, duration, len(qs)), qs))
        return q

    def back_out(self, direction, distance: float = 0.06, step: float = 0.01, duration: float = 0.6,
                 min_distance: float = 0.02) -> float:
        """Moves the TCP ``distance`` along ``direction`` (base frame) with its orientation left free:
        damped least squares on the position rows of the Jacobian, ``step`` at a time, within the joint
        limits (0.02 rad inside them). For a hand with no straight way out (its wrist or elbow at a
        limit: the full-pose IK of a 1 cm step fails) — sliding back along its own approach frees
        fingers opened around a handle without dragging it. Follows the steps it found when they reach
        ``min_distance``; returns how far the TCP was planned to move [m] (0: it did not move)."""
        d = np.asarray(direction, dtype=np.float64)
        if d.shape != (3,) or not np.isfinite(d).all() or np.linalg.norm(d) < 1e-9:
            raise ValueError(f"back_out needs a finite, non-zero 3-vector direction, got {np.asarray(direction).tolist()}")
        if not (np.isfinite(distance) and np.isfinite(step) and 0.0 < step <= distance and duration > 0.0):
            raise ValueError(f"back_out needs 0 < step <= distance and duration > 0, got step {step}, "
                             f"distance {distance}, duration {duration}")
        d = d / np.linalg.norm(d)
        lo, hi = np.asarray(self.robot.lower) + 0.02, np.asarray(self.robot.upper) - 0.02
        q = np.asarray(self.world.robot_q, dtype=np.float64).copy()
        p0 = np.asarray(self.robot.fk(q))[:3, 3]
        qs, reached = [q.copy()], 0.0
        for k in range(1, int(round(distance / step)) + 1):
            target = p0 + k * step * d
            for _ in range(30):
                T, J = self.robot.fk_jacobian(q)  # one kinematics pass for the position and its Jacobian
                e = target - np.asarray(T)[:3, 3]
                if np.linalg.norm(e) < 1e-4:
                    break
                J = np.asarray(J)[:3]
                q = np.clip(q + J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(3), e), lo, hi)
            p = np.asarray(self.robot.fk(q))[:3, 3]
            along, off = float((p - p0) @ d), float(np.linalg.norm(np.cross(p - p0, d)))
            if along < reached + 0.5 * step or off > 0.01 or np.abs(q - qs[-1]).max() > 0.3:
                break  # no headway, drifting sideways, or a jump: stop where it was still straight
            qs.append(q.copy())
            reached = along
        if reached < min_distance:
            return 0.0
        self.follow(_core.JointTrajectory(np.linspace(0.0, duration, len(qs)), np.stack(qs)))
        return reached

    def tcp(self) -> np.ndarray:
        """The TCP pose in the robot base frame (what the robot's own kinematics give)."""
        return np.linalg.solve(self._T_base, self.tcp_world())

    def tcp_world(self) -> np.ndarray:
        """The TCP pose in the simulated world (for the judge's diagnostics)."""
        return np.asarray(self.world.robot_link_pose("panda_grasptarget"))
