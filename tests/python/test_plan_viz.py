"""The plan plot (d2f.plan.viz.plot_plan) and the 3D flow plot: real pictures of their data."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from d2f.plan.plan import Plan
from d2f.plan.viz import plot_plan


def _plan(N=7, K=30):
    t = np.linspace(0.0, 3.0, K)
    q = np.stack([0.5 * np.sin(t + j) for j in range(N)], axis=1)
    q[:, 0] = np.linspace(-2.8, 2.85, K)  # joint 1 runs into its upper limit
    return Plan(times=t, waypoints=q, tcp_poses=np.tile(np.eye(4), (K, 1, 1)), joint_names=[f"j{j + 1}" for j in range(N)])


def test_the_plan_plot_draws_every_joint_and_its_limits(tmp_path):
    lo, hi = np.full(7, -2.9), np.full(7, 2.9)
    plot_plan(tmp_path / "plan.png", _plan(), lo, hi)
    img = cv2.imread(str(tmp_path / "plan.png"))
    assert img is not None and img.shape[0] > 300 and img.std() > 10
    b, g, r = (img[..., k].astype(int) for k in range(3))
    blue = (b > 150) & (r < 100) & (g < 150)    # the curves (matplotlib C0)
    red = (r > 170) & (g < 90) & (b < 90)       # the limits and the points near them (C3)
    assert blue.sum() > 2000 and red.sum() > 2000
    assert not list(tmp_path.glob("*.tmp*"))


def test_the_plan_plot_refuses_limits_of_the_wrong_size(tmp_path):
    with pytest.raises(ValueError, match="limits for 7 joints"):
        plot_plan(tmp_path / "p.png", _plan(), np.zeros(6), np.ones(6))
    assert not (tmp_path / "p.png").exists()
