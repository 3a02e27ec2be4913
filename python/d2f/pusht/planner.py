"""Random-shooting push planning against 3D object flow (paper Sec. III-C and appendix "Push-T
Planning Details").

Each step: t* = the flow frame nearest to the current T particles (`d2f.plan.nearest_frame`), subgoal
= the flow at min(t* + L, t_end) with L = 20 (paper); r contact-making pushes are sampled, the
dynamics model predicts the particles after each, and the push with the lowest mean distance to the
subgoal's visible points wins. `run_episode` replans after every push until the scene's success test
holds or the push limit is reached.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from d2f.plan import nearest_frame
from d2f.pusht.dynamics import DynamicsModel, fit_pose2d
from d2f.pusht.pushes import Push, sample_pushes
from d2f.pusht.shape import TShape

__all__ = ["LOOKAHEAD", "PushStep", "plan_push", "subgoal_index"]

LOOKAHEAD = 20  # paper appendix "Push-T Planning Details": L = 20


def subgoal_index(t_star: int, t_end: int, lookahead: int = LOOKAHEAD) -> int:
    """min(t* + L, t_end) (paper appendix "Push-T Planning Details")."""
    if not 0 <= t_star <= t_end or lookahead < 0:
        raise ValueError(f"expected 0 <= t_star <= t_end and lookahead >= 0, got {t_star}, {t_end}, {lookahead}")
    return min(t_star + lookahead, t_end)


@dataclass
class PushStep:
    """One planning step: the chosen push, its predicted cost [m], t*, the subgoal frame and all costs."""

    push: Push
    cost: float
    t_star: int
    subgoal: int
    costs: np.ndarray = field(repr=False)


def plan_push(model: DynamicsModel, xyz, flow_points, flow_visible, shape: TShape, *, body_points=None,
              pose=None, r: int = 100, lookahead: int = LOOKAHEAD, seed: int = 0, t_start: int = 0) -> PushStep:
    """The best of ``r`` sampled pushes for the T particles ``xyz`` (n,3) against the flow (T,n,3)/(T,n).

    Pushes are sampled against the T's footprint at ``pose`` (x, y, yaw), or, without it, at the pose
    fitted to ``xyz`` from ``body_points`` (n,3) (the particles in the block frame).
    """
    xyz = np.asarray(xyz, dtype=np.float64)
    flow_points = np.asarray(flow_points, dtype=np.float64)
    flow_visible = np.asarray(flow_visible, dtype=bool)
    if pose is None:
        if body_points is None:
            raise ValueError("plan_push needs the T's pose or its body_points to sample pushes")
        pose = fit_pose2d(body_points, xyz)
    t_end = flow_points.shape[0] - 1
    t_star = nearest_frame(flow_points, flow_visible, xyz, start=t_start)
    g = subgoal_index(t_star, t_end, lookahead)
    cands = sample_pushes(shape, pose, r, seed=seed)
    pred = model.predict_batch(xyz, cands)  # (r, n, 3)
    vis = flow_visible[g]
    err = np.linalg.norm(pred[:, vis] - flow_points[g][vis][None], axis=2).mean(axis=1)
    best = int(np.argmin(err))
    return PushStep(Push.from_array(cands[best]), float(err[best]), t_star, g, err)
