"""d2f.plan: time alignment, the rigid-grasp optimiser's Python face, the joint trajectory against
SciPy, and plans end to end with save/load."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

import d2f
from d2f import plan
from d2f.plan.synthetic import rigid_flow


@pytest.fixture(scope="module")
def flow(panda):
    return rigid_flow(panda, frames=96, n=120, hidden=0.3, seed=4)


# --- time alignment -----------------------------------------------------------------------------

def test_uniform_time_warping_interpolates_and_ands_visibility():
    t, n = 5, 2
    points = np.arange(t, dtype=float)[:, None, None] * np.ones((t, n, 3))
    visible = np.ones((t, n), bool)
    visible[2, 1] = False
    target, vis = plan.time_align(points, visible, steps=8)
    assert target.shape == (8, 2, 3) and vis.shape == (8, 2) and vis.dtype == bool
    s = np.arange(1, 9) * 4 / 8  # 0.5, 1.0, ..., 4.0
    np.testing.assert_allclose(target[:, 0, 0], s)
    assert vis[:, 0].all()
    # Point 1 is hidden at frame 2: steps mixing frame 2 (s in (1, 3)) are invisible, exact s = 3 is not.
    np.testing.assert_array_equal(vis[:, 1], ~((s > 1) & (s < 3)))
    assert np.isnan(target[~vis]).all()


def test_nearest_shape_spreads_steps_over_the_motion():
    t = 40
    # The object moves only during frames 10..20.
    x = np.clip((np.arange(t) - 10) / 10.0, 0.0, 1.0)
    points = np.zeros((t, 3, 3))
    points[..., 0] = x[:, None]
    visible = np.ones((t, 3), bool)
    target, vis = plan.time_align(points, visible, steps=10, method="nearest_shape")
    np.testing.assert_allclose(target[:, 0, 0], np.arange(1, 11) / 10, atol=1e-12)
    uniform, _ = plan.time_align(points, visible, steps=10)
    assert np.sum(np.diff(uniform[:, 0, 0]) == 0) > np.sum(np.diff(target[:, 0, 0]) == 0)


def test_nearest_frame():
    points = np.linspace(0, 1, 11)[:, None, None] * np.ones((11, 4, 3))
    visible = np.ones((11, 4), bool)
    assert plan.nearest_frame(points, visible, np.full((4, 3), 0.62)) == 6
    assert plan.nearest_frame(points, visible, np.zeros((4, 3)), start=3) == 3


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(points=np.zeros((5, 2)), visible=np.ones((5, 2), bool), steps=3), r"shape \(T, n, 3\)"),
        (dict(points=np.zeros((5, 2, 3)), visible=np.ones((5, 3), bool), steps=3), "to match points"),
        (dict(points=np.zeros((1, 2, 3)), visible=np.ones((1, 2), bool), steps=3), "at least 2 frames"),
        (dict(points=np.zeros((5, 2, 3)), visible=np.ones((5, 2), bool), steps=0), "positive integer"),
        (dict(points=np.zeros((5, 2, 3)), visible=np.ones((5, 2), int), steps=3), "as bool"),
        (dict(points=np.full((5, 2, 3), np.nan), visible=np.ones((5, 2), bool), steps=3), "finite where visible"),
        (dict(points=np.zeros((5, 2, 3)), visible=np.ones((5, 2), bool), steps=3, method="dtw"), "unknown"),
    ],
)
def test_time_align_errors(kwargs, message):
    with pytest.raises(ValueError, match=message):
        plan.time_align(**kwargs)


# --- optimiser -------------------------------------------------------------------------------------

def test_optimiser_recovers_the_known_trajectory(panda, flow):
    target, vis = plan.time_align(flow.points, flow.visible, 32)
    r = plan.optimize_rigid_grasp(panda, flow.q[0], flow.points_tcp, target, vis)
    assert r.status == plan.RigidGraspStatus.converged and r.success
    assert r.q.shape == (32, 7) and r.tcp_poses.shape == (32, 4, 4) and r.mean_point_error.shape == (32,)
    assert np.nanmean(r.mean_point_error) <= 5e-3
    assert all(panda.within_limits(q) for q in r.q)
    assert r.cost.total <= r.initial_cost.total + 1e-12
    assert r.solve_time > 0 and r.iterations >= 1


def test_optimiser_keywords(panda, flow):
    target, vis = plan.time_align(flow.points, flow.visible, 8)
    r = plan.optimize_rigid_grasp(panda, flow.q[0], flow.points_tcp, target, vis, w_m=0.0, initialisation="hold",
                                  algorithm="mma", max_evaluations=3)
    assert r.iterations <= 3 and r.status == plan.RigidGraspStatus.iteration_limit
    assert r.cost.manipulability == 0.0
    with pytest.raises(ValueError, match="unknown optimize_rigid_grasp option 'w_x'"):
        plan.optimize_rigid_grasp(panda, flow.q[0], flow.points_tcp, target, vis, w_x=1.0)
    with pytest.raises(ValueError, match="algorithm='newton' is not one of"):
        plan.optimize_rigid_grasp(panda, flow.q[0], flow.points_tcp, target, vis, algorithm="newton")


def test_optimiser_bad_input(panda, flow):
    target, vis = plan.time_align(flow.points, flow.visible, 8)
    q0, p = flow.q[0], flow.points_tcp
    with pytest.raises(ValueError, match="but visible is"):
        plan.optimize_rigid_grasp(panda, q0, p, target, vis[:, :5])
    with pytest.raises(ValueError, match="no target point is visible"):
        plan.optimize_rigid_grasp(panda, q0, p, target, np.zeros_like(vis))
    with pytest.raises(ValueError, match="points_tcp is empty"):
        plan.optimize_rigid_grasp(panda, q0, p[:0], target[:, :0], vis[:, :0])
    with pytest.raises(ValueError, match="H >= 2"):
        plan.optimize_rigid_grasp(panda, q0, p, target[:1], vis[:1])
    bad = target.copy()
    bad[vis] = np.nan
    with pytest.raises(ValueError, match="finite where visible"):
        plan.optimize_rigid_grasp(panda, q0, p, bad, vis)
    with pytest.raises(ValueError, match="expected q0 with 7 values"):
        plan.optimize_rigid_grasp(panda, q0[:3], p, target, vis)
    with pytest.raises(ValueError, match=r"shape \(n, 3\)"):
        plan.optimize_rigid_grasp(panda, q0, p[:, :2], target, vis)


# --- joint trajectory and plans ----------------------------------------------------------------------

def test_joint_trajectory_matches_scipy_clamped_cubic_spline():
    rng = np.random.default_rng(0)
    times = np.cumsum(rng.uniform(0.2, 1.0, 9)) - 0.2
    waypoints = rng.uniform(-1, 1, (9, 7))
    traj = plan.JointTrajectory(times, waypoints)
    ref = CubicSpline(times, waypoints, bc_type="clamped")
    t = np.linspace(times[0], times[-1], 1000)
    q, qd, qdd = traj.sample(t)
    np.testing.assert_allclose(q, ref(t), atol=1e-12)
    np.testing.assert_allclose(qd, ref(t, 1), atol=1e-10)
    # Inside; at the two ends the trajectory is held at rest (q̈ = 0), the spline's own q̈ is not.
    np.testing.assert_allclose(qdd[1:-1], ref(t[1:-1], 2), atol=1e-9)
    assert (qdd[[0, -1]] == 0).all()
    with pytest.raises(ValueError, match="NaN"):
        traj.sample([np.nan])


def test_plan_end_to_end_and_file_round_trip(panda, flow, tmp_path):
    p = plan.plan_rigid_grasp(panda, flow.q[0], flow.points, flow.visible, steps=32)
    assert p.success, p.message
    assert p.waypoints.shape[1] == 7 and p.times.shape == (p.waypoints.shape[0],)
    np.testing.assert_array_equal(p.waypoints[0], flow.q[0])
    for q, pose in zip(p.waypoints, p.tcp_poses):
        dp, da = d2f.pose_distance(panda.fk(q), pose)
        assert dp <= 1e-3 and da <= np.radians(0.5)
    for a, b in zip(p.tcp_poses[:-1], p.tcp_poses[1:]):
        dp, da = d2f.pose_distance(a, b)
        assert dp >= 0.01 or da >= np.radians(20)
    accel = np.array(d2f.robots.limits("franka_panda")["acceleration"])
    rv, ra = p.trajectory.limit_ratios(panda.velocity_limits * 0.5, accel * 0.5)
    assert rv <= 1.0 and ra <= 1.0
    # The plan ends where the flow's last frame puts the object.
    final = panda.fk(p.waypoints[-1])
    dp, _ = d2f.pose_distance(final, panda.fk(flow.q[-1]))
    assert dp < 5e-3

    path = p.save(tmp_path / "plans" / "plan.npz")
    assert [f.name for f in path.parent.iterdir()] == ["plan.npz"]  # nothing half-written left behind
    back = plan.Plan.load(path)
    np.testing.assert_array_equal(back.waypoints, p.waypoints)
    np.testing.assert_array_equal(back.optimisation["q"], p.optimisation["q"])
    assert back.status == "ok" and back.joint_names == panda.joint_names
    t = np.linspace(-1, p.duration + 1, 300)
    for a, b in zip(back.sample(t), p.sample(t)):
        np.testing.assert_array_equal(a, b)


def test_points_hidden_at_frame_zero_are_not_attached(panda, flow):
    visible = flow.visible.copy()
    visible[0, :20] = False
    p = plan.plan_rigid_grasp(panda, flow.q[0], flow.points, visible, steps=16)
    assert p.metadata["attached_points"] == flow.points.shape[1] - 20
    with pytest.raises(ValueError, match="no flow point is visible at frame 0"):
        plan.plan_rigid_grasp(panda, flow.q[0], flow.points, np.zeros_like(visible), steps=16)


def test_plan_file_errors(tmp_path):
    with pytest.raises(ValueError, match="no plan file"):
        plan.Plan.load(tmp_path / "missing.npz")
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(ValueError, match="not a readable d2f plan file"):
        plan.Plan.load(bad)
    with pytest.raises(ValueError, match="inconsistent plan"):
        plan.Plan(times=np.zeros(3), waypoints=np.zeros((2, 7)), tcp_poses=np.zeros((3, 4, 4)), joint_names=["a"] * 7)


def test_controller_file_samples_exactly_like_the_plan(panda, flow, tmp_path):
    """Issue 8: a controller reading the plan file agrees with the Python plan sampler (to 1e-9)."""
    p = plan.plan_rigid_grasp(panda, flow.q[0], flow.points, flow.visible, steps=24)
    path = p.save_controller(tmp_path / "plan.d2ftraj", lower=panda.lower, upper=panda.upper)
    ctrl = d2f._core.ControllerTrajectory.load(path)
    assert ctrl.dof == 7 and ctrl.duration == pytest.approx(p.duration, abs=0)
    t = np.random.default_rng(0).uniform(-0.5, p.duration + 0.5, 1000)
    for a, b in zip(ctrl.sample(t), p.sample(t)):
        assert np.max(np.abs(a - b)) <= 1e-9
    data = bytearray(path.read_bytes())
    data[40] ^= 1
    (tmp_path / "bad.d2ftraj").write_bytes(bytes(data))
    with pytest.raises(ValueError, match="CRC-32 mismatch"):
        d2f._core.ControllerTrajectory.load(tmp_path / "bad.d2ftraj")
    (tmp_path / "short.d2ftraj").write_bytes(bytes(data[:-20]))
    with pytest.raises(ValueError, match="truncated"):
        d2f._core.ControllerTrajectory.load(tmp_path / "short.d2ftraj")
