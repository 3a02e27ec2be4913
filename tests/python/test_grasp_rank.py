"""The order of grasps on an articulated part (`d2f.pipeline.grasp.rank_grasps`) and the straight way
in that the grasp planner and the executor share (`d2f.pipeline.plan.tcp_line_ik`)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from d2f.pipeline.grasp import rank_grasps
from d2f.pipeline.plan import tcp_line_ik


def _door_flow(frames: int = 30, opening_deg: float = 60.0):
    """A side-hinged door seen as points: the panel (x = 0, 0.3 x 0.3 m, hinge on the z axis at y = 0)
    and a vertical handle bar standing 5 cm out at its free edge, swinging open towards -x; and a
    static frame beside it."""
    ys, zs = np.meshgrid(np.linspace(0.02, 0.3, 8), np.linspace(0.02, 0.3, 8))
    panel = np.c_[np.zeros(ys.size), ys.ravel(), zs.ravel()]
    bar = np.c_[np.full(9, -0.05), np.full(9, 0.26), np.linspace(0.07, 0.23, 9)]
    frame = np.c_[np.full(10, 0.1), np.full(10, -0.05), np.linspace(0.0, 0.3, 10)]
    p0 = np.vstack([panel, bar, frame])
    moving = np.r_[np.ones(len(panel) + len(bar), bool), np.zeros(len(frame), bool)]
    P = np.repeat(p0[None], frames, axis=0)
    for t, a in enumerate(np.radians(np.linspace(0.0, opening_deg, frames))):
        c, s = np.cos(a), np.sin(a)
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])  # the free edge (+y) swings to -x
        P[t, moving] = p0[moving] @ R.T
    return SimpleNamespace(points=P, visible=np.ones(P.shape[:2], bool), movable=moving, thumb=None)


def test_a_handle_standing_off_the_door_comes_before_the_panels_edge():
    flow = _door_flow()
    # 0: a top-down pinch of the panel's top edge, fingers closing along the pull (through the panel)
    # 1: the handle bar's top, fingers closing across the bar (along y)
    # 2: the same bar, fingers closing along the pull (one behind the bar)
    centers = np.array([[0.0, 0.14, 0.29], [-0.05, 0.26, 0.22], [-0.05, 0.26, 0.20]])
    closings = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    order, reasons, t = rank_grasps(centers, flow, articulated=True, closings=closings)
    assert order[:2] == [2, 1] and order[-1] == 0, order
    assert reasons == ["movable_part"] * 3 and t is None


def test_on_a_flush_part_the_fingers_closing_along_the_pull_come_first():
    flow = _door_flow()
    # no handle grasp: two pinches of the panel's free edge region, only one closes along the pull
    centers = np.array([[0.0, 0.28, 0.15], [0.0, 0.27, 0.16]])
    closings = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    order, _, _ = rank_grasps(centers, flow, articulated=True, closings=closings)
    assert order == [1, 0]


def test_tcp_line_ik_follows_a_straight_line_without_a_flip(panda):
    q0 = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])
    a = np.asarray(panda.fk(q0))
    b = a.copy()
    b[:3, 3] += [0.05, -0.03, -0.10]
    qs = tcp_line_ik(panda, a, b, q0, steps=6)
    assert qs.shape == (6, 7)
    np.testing.assert_allclose(qs[0], q0)
    for s, q in zip(np.linspace(0.0, 1.0, 6), qs):
        np.testing.assert_allclose(np.asarray(panda.fk(q))[:3, 3], (1 - s) * a[:3, 3] + s * b[:3, 3], atol=1e-4)
    assert np.abs(np.diff(qs, axis=0)).max() < 0.6


def test_tcp_line_ik_names_the_point_it_cannot_reach(panda):
    q0 = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])
    a = np.asarray(panda.fk(q0))
    b = a.copy()
    b[:3, 3] = [2.0, 0.0, 0.3]  # beyond the arm's reach
    with pytest.raises(ValueError, match="no IK solution for the TCP at"):
        tcp_line_ik(panda, a, b, q0, steps=6)
