"""Compliant pulling of articulated parts (issue 28 item 4): the Bullet arm's torque interface, the C
controller's Cartesian impedance law through the bindings, the circle refit from a hand path, the
robot-above-table clearance, the opening seen in a depth image, and a pull about a hinge estimate that is
off by 1.5 cm and 3°. The simulator's truth here only sets up scenes and judges results."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import d2f
import d2f.robots
import d2f.sim
from d2f import _core
from d2f.geometry import axis_angle
from d2f.pipeline.clearance import RobotClearance
from d2f.tasks.compliant import fit_circle_axis, plan_push, plan_regrasp, pull_about_joint
from d2f.tasks.execute import Driver

OVEN = "scenes/open_oven.yaml"


@pytest.fixture(scope="module")
def robot():
    return d2f.RobotModel.from_urdf(d2f.robots.path("franka_panda"), "panda_link0", "panda_grasptarget")


def _gains(**kw):
    base = dict(frame=np.eye(3), stiffness=[800.0] * 3 + [30.0] * 3, damping=[60.0] * 3 + [1.0] * 3, force_limit=30.0,
                moment_limit=5.0, nullspace_stiffness=5.0, nullspace_damping=1.0, torque_limit=[80.0] * 7)
    base.update(kw)
    return _core.CartesianImpedance(**base)


def test_the_torque_controlled_arm_is_gravity_compensated_and_returns_to_its_motors(robot):
    world = d2f.sim.World.from_scene(OVEN, 1000)
    q0 = np.asarray(world.robot_q).copy()
    world.set_robot_torques(np.zeros(7))
    assert world.robot_torque_control
    world.step(240)  # 1 s with no command: gravity alone would drop the arm
    p0, p1 = np.asarray(robot.fk(q0))[:3, 3], np.asarray(robot.fk(np.asarray(world.robot_q)))[:3, 3]
    assert np.linalg.norm(p1 - p0) < 0.003, np.linalg.norm(p1 - p0)
    world.set_robot_targets(np.asarray(world.robot_q), np.zeros(7))
    assert not world.robot_torque_control
    with pytest.raises(ValueError, match="tau"):
        world.set_robot_torques(np.full(7, np.nan))


def test_the_cartesian_law_holds_a_pose_and_refuses_gains_out_of_range(robot):
    world = d2f.sim.World.from_scene(OVEN, 1000)
    imp = _gains()
    q_null = np.asarray(world.robot_q).copy()
    T0 = np.asarray(robot.fk(q_null))
    target = T0.copy()
    target[:3, 3] += [0.0, 0.03, -0.02]
    for _ in range(480):
        q, qd = np.asarray(world.robot_q), np.asarray(world.robot_qd)
        T, J = (np.asarray(a) for a in robot.fk_jacobian(q))
        tau, _ = imp.torque(J, np.r_[target[:3, 3] - T[:3, 3], np.zeros(3)], -J @ qd, q, qd, q_null)
        world.set_robot_torques(tau)
        world.step(1)
    T = np.asarray(robot.fk(np.asarray(world.robot_q)))
    assert np.linalg.norm(T[:3, 3] - target[:3, 3]) < 0.005  # gravity compensated: no droop to hold up
    with pytest.raises(ValueError, match=r"stiffness\[0\]"):
        _gains(stiffness=[1e5] + [100.0] * 5)
    with pytest.raises(ValueError, match="force_limit"):
        _gains(force_limit=-1.0)
    with pytest.raises(ValueError, match="rotation"):
        _gains(frame=np.diag([1.0, 1.0, -1.0]))


def test_a_circle_is_refit_from_a_hand_path():
    rng = np.random.default_rng(3)
    axis = np.array([0.1, -0.98, 0.05])
    axis /= np.linalg.norm(axis)
    centre = np.array([0.5, -0.1, 0.03])
    r0 = np.cross(axis, [0.0, 0.0, 1.0])
    r0 = 0.19 * np.cross(r0, axis) / np.linalg.norm(r0)
    path = np.stack([centre + axis_angle(axis, t) @ r0 for t in np.linspace(0, np.radians(60), 40)])
    path += rng.normal(0, 0.0003, path.shape)
    a, c, r, res = fit_circle_axis(path, axis + [0.05, 0, 0])
    assert np.degrees(np.arccos(abs(a @ axis))) < 3.0
    assert np.linalg.norm(np.cross(axis, c - centre)) < 0.005 and abs(r - 0.19) < 0.005 and res < 0.002
    assert fit_circle_axis(np.linspace([0, 0, 0], [0.1, 0, 0], 20), axis) is None  # a straight path


def test_the_clearance_is_the_lowest_finger_above_the_table(robot):
    rc = RobotClearance(robot, d2f.robots.path("franka_panda"))
    down = np.array([[1.0, 0, 0, 0.5], [0, -1.0, 0, 0.0], [0, 0, -1.0, 0.25], [0, 0, 0, 1]])
    q = np.asarray(robot.ik(down, np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])).q)
    # top-down at 25 cm: the fingertips (7 mm beyond the TCP) are the lowest
    assert rc.height_above(q[None], [0, 0, 1], 0.0, width=0.04) == pytest.approx(0.25 - 0.007, abs=0.002)
    assert rc.height_above(q[None], [0, 0, 1], 0.3) < 0  # a plane above the hand


def _oven_setup(robot, seed=1000):
    """The oven scene with the gripper closed on the door's bar, top-down (set up with the simulator's
    truth, as a test may); returns (world, driver, hinge axis, a point on it, the grasp), base frame."""
    world = d2f.sim.World.from_scene(OVEN, seed)
    Tb = np.asarray(world.robot_base_pose)
    to_base = np.linalg.inv(Tb)
    Tdoor = to_base @ np.asarray(world.link_pose("oven", "door"))
    Toven = to_base @ np.asarray(world.link_pose("oven", "base"))
    axis = Toven[:3, :3] @ np.array([0.0, -1.0, 0.0])
    origin = Toven[:3, :3] @ np.array([-0.15, 0.0, 0.03]) + Toven[:3, 3]
    bar = Tdoor[:3, :3] @ np.array([-0.062, 0.0, 0.19]) + Tdoor[:3, 3]
    G = np.eye(4)
    x = axis / np.linalg.norm(axis)
    z = np.array([0.0, 0.0, -1.0])
    G[:3, :3], G[:3, 3] = np.c_[x, np.cross(z, x), z], bar
    pre = G.copy()
    pre[2, 3] += 0.10
    driver = Driver(world, robot, None, 0.0)
    # the IK branch (of the seeds the pipeline's grasp choice tries) whose arm follows the arc farthest
    # with the most room to its joint limits, as the grasp choice's plan would
    from d2f.tasks.compliant import _Joint, _seeds

    joint = _Joint("revolute", axis, origin)
    lo, hi = np.asarray(robot.lower), np.asarray(robot.upper)
    best = None
    for sd in _seeds(np.asarray(world.robot_q)):
        r = robot.ik(pre, sd)
        if not r.success:
            continue
        q, room, reach = np.asarray(robot.ik(G, np.asarray(r.q)).q), np.inf, 0
        for t in np.radians(np.arange(5.0, 45.0, 5.0)):
            rt = robot.ik(joint.motion(t) @ G, q)
            if not rt.success or np.abs(np.asarray(rt.q) - q).max() > 0.5:
                break
            q = np.asarray(rt.q)
            room, reach = min(room, float(np.minimum(q - lo, hi - q).min())), t
        if best is None or (reach, room) > best[0]:
            best = ((reach, room), np.asarray(r.q))
    q_pre = best[1]
    world.set_robot_q(q_pre)
    world.gripper_open(0.05, 0.3)
    driver.line(pre, G, q_pre, steps=6, duration=1.0)
    world.gripper_close(70.0, 0.6)
    driver.step(24)
    return world, driver, axis, origin, G


def test_a_pull_about_a_wrong_hinge_follows_the_true_one(robot):
    """The estimate 1.5 cm off the hinge and tilted 3°: the rigid plan of such an arc wedges the fingers
    open on the bar; the compliant pull slides onto the true arc, refits the axis from the hand's path
    nearer the truth than its start, and opens the door without a slip."""
    world, driver, axis, origin, _ = _oven_setup(robot)
    tilt = axis_angle(np.cross(axis, [0.0, 0.0, 1.0]) / np.linalg.norm(np.cross(axis, [0.0, 0.0, 1.0])), np.radians(3.0))
    wrong = SimpleNamespace(kind="revolute", axis=tilt @ axis, origin=origin + np.array([0.0, 0.0, 0.015]))
    res = pull_about_joint(driver, wrong, np.radians(25.0))
    opened = np.degrees(world.joint_positions("oven")[0])
    assert res.status == "reached" and opened >= 22.0, (res, opened)
    assert res.refits >= 1 and res.max_force_n <= 25.0 + 1e-6
    off_before = np.linalg.norm(np.cross(axis, wrong.origin - origin))
    off_after = np.linalg.norm(np.cross(axis, np.asarray(res.origin) - origin))
    assert off_after < off_before, (off_before, off_after)
    assert not world.robot_torque_control  # back on its motors, holding


def test_a_pull_stops_where_it_cannot_go_on(robot):
    """Asked for 110° (past the door's stop at the table, near 77°, and past what this top-down grasp's
    arm can follow), the pull ends in a stall with the force limited, not at the goal."""
    world, driver, axis, origin, _ = _oven_setup(robot)
    est = SimpleNamespace(kind="revolute", axis=axis, origin=origin)
    res = pull_about_joint(driver, est, np.radians(110.0))
    assert res.status in ("stalled", "slipped"), res
    assert res.max_force_n <= 25.0 + 1e-6 and np.degrees(world.joint_positions("oven")[0]) < 95.0


def test_finishing_moves_need_a_revolute_joint_and_a_goal_beyond(robot):
    slide = SimpleNamespace(kind="prismatic", axis=np.array([1.0, 0, 0]), origin=np.zeros(3))
    pts = np.random.default_rng(0).normal(size=(50, 3)) * 0.05 + [0.5, 0, 0.2]
    q = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])
    assert plan_push(robot, slide, 0.2, 0.5, pts, q) is None
    assert plan_regrasp(robot, slide, 0.2, 0.5, np.eye(4), q) is None
    hinge = SimpleNamespace(kind="revolute", axis=np.array([0, 1.0, 0]), origin=np.array([0.5, 0, 0.03]))
    assert plan_push(robot, hinge, 0.8, 0.5, pts, q) is None  # already beyond the goal
    with pytest.raises(ValueError, match="goal"):
        pull_about_joint(SimpleNamespace(world=None, robot=robot), hinge, -0.1)


def test_a_push_about_an_axis_saved_to_six_decimals_builds_rigid_targets(robot):
    """An axis 3e-6 off unit length (a record's rounding) gave contact frames that the IK refuses as not
    rigid ('target must be a rigid 4x4 transform'): the push normalises it."""
    rng = np.random.default_rng(1)
    # a 0.4 m wide, 0.3 m tall panel standing on a hinge along y at x = 0.55
    pts = np.c_[np.full(200, 0.55), rng.uniform(-0.2, 0.2, 200), rng.uniform(0.05, 0.35, 200)]
    hinge = SimpleNamespace(kind="revolute", axis=np.array([0.0, -1.0, 0.0]) * (1.0 + 3e-6), origin=np.array([0.55, 0.0, 0.03]))
    q = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785])
    got = plan_push(robot, hinge, np.radians(30.0), np.radians(70.0), pts, q)  # must not raise
    if got is not None:
        R = got.start[:3, :3]
        assert np.abs(R.T @ R - np.eye(3)).max() < 1e-9


def test_the_opening_is_seen_in_one_depth_image():
    """`opening_from_depth` on a render of the door set to 50°, posing the door's frame-0 surface points
    (taken from the closed door's depth, as a flow's are) about the true hinge."""
    from d2f.flow.articulation import opening_from_depth
    from d2f.sim.robot import observe

    world = d2f.sim.World.from_scene(OVEN, 1001)
    obs0 = observe(world, "front")
    cam = obs0.camera
    seg = world.render(world.camera("front")).seg
    door = np.asarray(seg) == world.segmentation_id("oven", "door")
    v, u = np.nonzero(door)
    pick = np.linspace(0, len(u) - 1, 300).astype(int)
    z = obs0.depth[v[pick], u[pick]]
    pts = cam.cam_to_robot(cam.backproject(np.c_[u[pick], v[pick]].astype(float), z))
    Tb = np.linalg.inv(np.asarray(world.robot_base_pose))
    Toven = Tb @ np.asarray(world.link_pose("oven", "base"))
    art = SimpleNamespace(kind="revolute", axis=Toven[:3, :3] @ np.array([0.0, -1.0, 0.0]),
                          origin=Toven[:3, :3] @ np.array([-0.15, 0.0, 0.03]) + Toven[:3, 3])
    from d2f.flow.articulation import Articulation

    art.pose = lambda q: Articulation.pose(art, q)
    world.set_joint_positions("oven", np.array([np.radians(50.0)]))
    obs1 = observe(world, "front", hide_robot=False)
    got = opening_from_depth(art, pts, obs1.depth, obs0.depth, cam)
    assert got is not None and abs(np.degrees(got[0]) - 50.0) <= 3.0, got
