"""The judge of a task run in simulation (issue 12): the paper's success test after execution, and the
diagnostics only the simulator knows (how far the grasped thing slipped in the hand). It reads the
simulator's truth through the run's `d2f.sim.oracle.SimOracle` in the ``"judge"`` role, and decides
nothing for the pipeline.
"""

from __future__ import annotations

import numpy as np

from d2f.tasks.specs import TaskSpec, handle_position

__all__ = ["Judge"]


class Judge:
    """The judge's side of a run: success after execution, and the diagnostics only the simulator knows
    (how far the grasped thing slipped in the hand). Reads the oracle in its role; decides nothing
    for the pipeline."""

    def __init__(self, oracle, spec: TaskSpec, scene):
        import d2f.sim

        self.oracle, self.spec = oracle, spec
        self.handle = None if spec.kind in ("rigid", "cloth") else handle_position(spec, d2f.sim.scene_path(scene))
        self.ref = None

    def _held_point(self, tcp_world: np.ndarray) -> np.ndarray:
        """The grasped thing (the body's origin; the part's handle) in the TCP frame."""
        o, spec = self.oracle, self.spec
        with o.role("judge"):
            if spec.kind == "rigid":
                p = o.body_pose(spec.object)[:, 3]
            else:
                p = o.link_pose(spec.object, spec.joint) @ np.r_[self.handle, 1.0]
        return np.linalg.solve(tcp_world, p)[:3]

    def grasped(self, tcp_world: np.ndarray, execution: dict | None = None) -> None:
        if self.spec.kind == "cloth":  # the pinch holds cloth nodes, not a pose: how many it holds
            if execution is not None:
                with self.oracle.role("judge"):
                    execution["pinched_nodes"] = int(self.oracle.world.cloth_anchored(self.spec.object))
            return
        self.ref = self._held_point(tcp_world)

    def held(self, tcp_world: np.ndarray, execution: dict) -> None:
        if self.ref is not None:
            slip = float(np.linalg.norm(self._held_point(tcp_world) - self.ref))
            execution["slip_m"] = round(slip, 4)
            if slip > 0.03:
                execution["lost_grasp"] = True

    def verdict(self, S) -> None:
        with self.oracle.role("judge"):
            result = self.oracle.success()
        S.success = bool(result.success)
        S.metric, S.metric_name = _metric(self.spec, result)
        S.judge = result.message
        if not result.success and S.reason is None:
            S.stage = "execute"
            S.reason = ("lost the grasp while following the flow; " if (S.execution or {}).get("lost_grasp")
                        else "") + f"task not achieved: {result.message}"


def _metric(spec: TaskSpec, result) -> tuple[float, str]:
    if spec.name == "open_oven":
        return round(float(np.degrees(result.value)), 2), "door angle [deg]"
    if spec.name == "open_cabinet":  # the side-hinged cupboard door (issue 28)
        return round(float(np.degrees(result.value)), 2), "door angle [deg]"
    if spec.name == "open_drawer":
        return round(100.0 * float(result.value), 2), "drawer opening [% of travel]"
    if spec.name == "cover_bowl":
        return round(100.0 * float(result.value), 2), "bowl top covered [%]"
    return round(100.0 * float(result.value), 2), "bread to bowl axis [cm]"
