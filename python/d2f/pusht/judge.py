"""The judge of a Push-T episode (issue 12): the task's success test after the episode, and each
push's true T pose as a diagnostic for the record (never read back by the planner). Reads the
episode's `d2f.sim.oracle.SimOracle` in the ``"judge"`` role.
"""

from __future__ import annotations

import numpy as np

from d2f.pusht.shape import pose2d

__all__ = ["true_pose2d", "verdict"]


def verdict(sim):
    """The scene's success test (`d2f.sim.TaskResult`: success, position error ``value`` [m], angle
    error ``value2`` [rad])."""
    with sim.role("judge"):
        return sim.success()


def true_pose2d(sim, body: str = "tblock") -> np.ndarray:
    """The T's true (x, y, yaw)."""
    with sim.role("judge"):
        return pose2d(np.asarray(sim.body_pose(body)))
