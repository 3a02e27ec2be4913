"""Grasp selection and the video-generator face."""

from __future__ import annotations

import numpy as np
import pytest

from d2f import cloud, video
from d2f.tasks import select_grasp


def _oven_like():
    """A handle bar in front of a door panel: grasp candidates on both (as a grasp planner would give)."""
    handle_grasps = np.array([[0.45, y, 0.25] for y in (-0.06, 0.0, 0.06)])
    panel_grasps = np.array([[0.47, y, z] for y in (-0.15, 0.15) for z in (0.1, 0.35)])
    return np.vstack([panel_grasps, handle_grasps])


def test_thumb_near_the_handle_picks_the_handle_grasp_at_the_earliest_frame():
    grasps = _oven_like()
    thumb = np.full((30, 3), np.nan)
    thumb[5:12] = [0.60, 0.0, 0.40]  # the hand approaches...
    thumb[12:] = [0.452, 0.055, 0.255]  # ...and closes on the handle near y = 0.06
    thumb[20:] = [0.471, -0.15, 0.10]  # later it passes a panel grasp: too late to matter
    choice = select_grasp(grasps, thumb=thumb)
    assert choice.reason == "thumb" and choice.timestep == 12
    np.testing.assert_allclose(grasps[choice.index], [0.45, 0.06, 0.25])
    assert choice.distance <= 0.02


def test_without_a_thumb_the_movable_part_decides():
    grasps = _oven_like()
    door_points = np.array([[0.45, y, 0.25 + dz] for y in np.linspace(-0.1, 0.1, 21) for dz in (-0.01, 0.0)])
    for thumb in (None, np.full((10, 3), np.nan), np.tile([0.9, 0.9, 0.9], (10, 1))):
        choice = select_grasp(grasps, thumb=thumb, movable_points=door_points)
        assert choice.reason == "movable_part" and choice.timestep is None
        assert grasps[choice.index][0] == 0.45  # a handle grasp


def test_selection_errors():
    with pytest.raises(ValueError, match=r"shape \(G, 3\)"):
        select_grasp(np.zeros((0, 3)))
    with pytest.raises(ValueError, match="no movable points"):
        select_grasp(np.zeros((2, 3)) + 1.0, thumb=np.zeros((3, 3)))


def test_selection_on_real_candidates():
    xs, ys = np.meshgrid(np.arange(-0.06, 0.0601, 0.004), np.arange(-0.025, 0.0251, 0.004))
    top = np.stack([0.5 + xs.ravel(), ys.ravel(), np.full(xs.size, 0.06)], axis=1)
    grasps = cloud.grasp_candidates(top, camera_position=[0.0, 0.0, 0.6], table_height=0.0)
    centers = np.array([g.pose[:3, 3] for g in grasps])
    thumb = np.tile([0.53, 0.0, 0.05], (5, 1))
    choice = select_grasp(centers, thumb=thumb)
    assert np.linalg.norm(centers[choice.index] - thumb[0]) <= 0.02


def test_prompts_are_the_papers():
    assert video.prompt_for("bread_in_bowl") == (
        "The bread is grabbed and placed into the green bowl by one hand. "
        "The camera holds a still pose, not zooming in or out.")
    assert video.prompt_for("push_t").startswith("The T-shaped block slides")
    with pytest.raises(ValueError, match="no prompt for task 'fly'"):
        video.prompt_for("fly")


def test_file_generator_reads_frames(tmp_path):
    frames = (np.random.default_rng(0).random((6, 24, 32, 3)) * 255).astype(np.uint8)
    v = video.FileGenerator(frames, fps=5).generate("anything", frames[0])
    assert v.frames.shape == (6, 24, 32, 3) and v.fps == 5
    with pytest.raises(ValueError, match="at least 2 frames"):
        video.Video(frames=frames[:1], fps=5)


def test_back_out_frees_a_hand_whose_straight_way_out_is_blocked():
    # the end of a 68-degree oven opening (a scene variant, docs/notes/2026-12-15-interfaces-and-open-oven.md, "Open Oven, before and after the
    # door"): the elbow at -3.06 of -3.07 rad, where the full-pose IK of even a 1 cm step back fails;
    # with the orientation free the hand slides back along its approach instead of the shoulder lift
    # that dragged the door shut
    import d2f
    import d2f.sim as sim
    from d2f.tasks.execute import Driver, IkFailure

    world = sim.World.from_scene("bread_in_bowl", 0)
    robot = d2f.RobotModel.from_urdf(d2f.robots.path("franka_panda"), "panda_link0", "panda_grasptarget")
    q = np.array([-0.27, 0.15, -0.21, -3.06, 2.35, 1.95, -0.82])
    world.set_robot_q(q)
    driver = Driver(world, robot, None, 0.0)
    T0 = np.asarray(robot.fk(q))
    away = T0.copy()
    away[:3, 3] -= 0.06 * T0[:3, 2]
    with pytest.raises(IkFailure):
        driver.line(T0, away, q, steps=6, duration=0.5)
    moved = driver.back_out(-T0[:3, 2], distance=0.06)
    T1 = np.asarray(robot.fk(np.asarray(world.robot_q)))
    d = T1[:3, 3] - T0[:3, 3]
    assert moved >= 0.05 and float(d @ -T0[:3, 2]) >= 0.04, (moved, d)  # the simulated arm followed it
    assert np.linalg.norm(np.cross(d, T0[:3, 2])) < 0.015
    assert np.all(np.asarray(world.robot_q) >= np.asarray(robot.lower)) and np.all(np.asarray(world.robot_q) <= np.asarray(robot.upper))
    # less headway than min_distance: it does not move at all
    world.set_robot_q(q)
    assert driver.back_out(-T0[:3, 2], distance=0.01, min_distance=0.02) == 0.0
    np.testing.assert_allclose(np.asarray(world.robot_q), q, atol=1e-9)
    for bad in ([0.0, 0.0, 0.0], [np.nan, 0.0, 1.0], [1.0, 0.0]):  # never a NaN to the motors
        with pytest.raises(ValueError, match="direction"):
            driver.back_out(bad)
    with pytest.raises(ValueError, match="step"):
        driver.back_out([0.0, 0.0, 1.0], distance=0.01, step=0.02)
    np.testing.assert_allclose(np.asarray(world.robot_q), q, atol=1e-9)
