"""Where Push-T reads the simulator's truth (issue 12), each read inside a role of the episode's
`d2f.sim.oracle.SimOracle`: the renderer's segmentation of the T (``--oracle``, and training data), the
T's pose (``--observation sim-state`` under ``--oracle``; training data, whose labels the paper's
appendix takes from the simulator's poses) and the task's success as the replanning stop
(``--oracle``). The judge's reads are in `d2f.pusht.judge`; nothing else of Push-T reads the truth.
"""

from __future__ import annotations

import numpy as np

__all__ = ["SegmentedT", "oracle_at_goal", "tblock_pose"]


def tblock_pose(sim, role: str, body: str = "tblock") -> np.ndarray:
    """The T's 4x4 pose in the world, read in ``role`` (``"oracle"`` or ``"data"``)."""
    with sim.role(role):
        return np.asarray(sim.body_pose(body))


def oracle_at_goal(sim) -> bool:
    """The simulator's success test as the stop (``--oracle`` only)."""
    with sim.role("oracle"):
        return bool(sim.success().success)


class SegmentedT:
    """The T from the renderer's segmentation, read in ``role``: the stand-in for perception under
    ``--oracle`` and for training data (`d2f.pusht.perception.Perception` delegates to it)."""

    def __init__(self, sim, role: str = "oracle", body: str = "tblock"):
        self.sim, self.role, self.body = sim, role, body

    def _ids(self) -> list[int]:
        return self.sim.ids(self.body)

    def fused(self, world, cameras, stride: int) -> dict:
        """`d2f.sim.fused_point_cloud` with ``t`` (N,) bool: the T's points by the segmentation."""
        from d2f.sim import fused_point_cloud

        with self.sim.role(self.role):
            fused = fused_point_cloud(world, cameras, stride=stride, segmentation=True)
            fused["t"] = np.isin(fused.pop("seg"), self._ids())
        return fused

    def mask(self, view) -> np.ndarray:
        """(H, W) bool: the T's pixels in a rendered view, by its segmentation."""
        with self.sim.role(self.role):
            return np.isin(np.asarray(view.seg), self._ids())
