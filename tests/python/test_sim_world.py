"""The Python face of d2f.sim: building worlds, stepping, poses, joints, rendering, actions, state."""

from __future__ import annotations

import pickle
import threading

import numpy as np
import pytest

import d2f.sim as sim


@pytest.fixture(scope="module")
def push_t() -> sim.World:
    return sim.World.from_scene("push_t", seed=3)


def test_import_d2f_does_not_import_sim():
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", "import d2f, sys; print('d2f.sim' in sys.modules)"],
                         capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_shipped_scenes_build_and_have_tasks():
    assert set(sim.available_scenes()) >= {"push_t", "bread_in_bowl", "open_oven", "open_drawer", "open_door"}
    for name in sim.available_scenes():
        w = sim.World.from_scene(name, seed=1)
        assert isinstance(w, sim.World)
        assert w.scene_name == name
        r = w.success()
        assert isinstance(r, sim.TaskResult) and not r.success and r.message


def test_world_from_a_path_and_seed(tmp_path):
    path = sim.scene_path("push_t")
    a = sim.World.from_scene(path, seed=4)
    b = sim.World.from_scene(str(path), seed=4)
    c = sim.World.from_scene(path, seed=5)
    np.testing.assert_array_equal(a.body_pose("tblock"), b.body_pose("tblock"))
    assert not np.allclose(a.body_pose("tblock"), c.body_pose("tblock"))


def test_poses_and_stepping(push_t: sim.World):
    T = push_t.body_pose("tblock")
    assert T.shape == (4, 4) and T.dtype == np.float64
    np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-9)
    t0 = push_t.time
    push_t.step(10)
    assert push_t.time == pytest.approx(t0 + 10 * push_t.timestep)
    assert push_t.body_velocity("tblock").shape == (6,)


def test_render_shapes_dtypes_and_segmentation(push_t: sim.World):
    view = push_t.render("front")
    cam = push_t.camera("front")
    assert view.rgb.shape == (cam.height, cam.width, 3) and view.rgb.dtype == np.uint8
    assert view.depth.shape == (cam.height, cam.width) and view.depth.dtype == np.float32
    assert view.seg.shape == (cam.height, cam.width) and view.seg.dtype == np.int32
    tid = push_t.segmentation_id("tblock")
    assert push_t.segmentation_labels[tid] == "tblock"
    assert (view.seg == tid).sum() > 1000
    assert np.all(view.depth[view.seg == 0] == 0)
    # The same view through an explicit Camera object.
    again = push_t.render(cam)
    np.testing.assert_array_equal(again.rgb, view.rgb)


def test_backprojected_tblock_points_are_on_the_block(push_t: sim.World):
    cam = push_t.camera("top")
    view = push_t.render(cam)
    points, uv = sim.backproject(view.depth, cam)
    seg = view.seg[uv[:, 1], uv[:, 0]]
    T = push_t.body_pose("tblock")
    local = (points[seg == push_t.segmentation_id("tblock")] - T[:3, 3]) @ T[:3, :3]
    assert len(local) > 1000
    assert np.all(local[:, 2] > -1e-3) and np.all(local[:, 2] < 0.031)
    top = local[local[:, 2] > 0.029]
    assert len(top) > 0.8 * len(local)  # seen from above: mostly the top face at 3 cm


def test_fused_point_cloud_of_four_cameras(push_t: sim.World):
    cloud = sim.fused_point_cloud(push_t, stride=4, segmentation=True)
    n = len(cloud["points"])
    assert cloud["points"].shape == (n, 3) and cloud["colors"].shape == (n, 3) and cloud["seg"].shape == (n,)
    assert cloud["points"].flags.c_contiguous


def test_push_moves_the_tblock():
    w = sim.World.from_scene("push_t", seed=0)
    T = np.eye(4)
    T[:3, 3] = [0.55, 0.0, 0.02]
    w.set_body_pose("tblock", T)
    w.step(10)
    r = w.push(c_x=0.55 - 0.19, c_y=0.0, dir_x=1.0, dir_y=0.0, distance=0.1)
    assert r.status == sim.ActionStatus.completed
    w.step(60)
    dx = w.body_pose("tblock")[0, 3] - 0.55
    assert 0.05 < dx < 0.11
    blocked = w.push(c_x=w.body_pose("tblock")[0, 3], c_y=0.0, dir_x=1.0, dir_y=0.0, distance=0.1)
    assert blocked.status == sim.ActionStatus.blocked


def test_robot_trajectory_and_gripper():
    w = sim.World.from_scene("bread_in_bowl", seed=0)
    q0 = w.robot_q
    assert q0.shape == (7,)
    q1 = q0 + np.array([0.2, 0.1, 0.0, 0.1, 0.0, -0.1, 0.0])
    r = w.follow_trajectory(np.array([0.0, 0.5, 1.0]), np.stack([q0, (q0 + q1) / 2, q1]))
    assert r.status == sim.ActionStatus.completed
    assert r.final_tracking_error < 0.01
    np.testing.assert_allclose(w.robot_q, q1, atol=0.01)
    assert w.gripper_close(force=20.0).width < 0.005
    assert w.gripper_open(0.06).width == pytest.approx(0.06, abs=2e-3)
    assert w.robot_link_pose("panda_grasptarget").shape == (4, 4)


def test_articulations_report_joints():
    w = sim.World.from_scene("open_door", seed=0)
    assert w.articulation_names == ["door"]
    assert w.joint_names("door") == ["hinge", "handle"]
    assert w.joint_positions("door").shape == (2,)
    w.set_joint_positions("door", np.array([0.3, 0.0]))
    assert w.success().success  # 0.3 rad = 17.2 deg >= 17 deg
    with pytest.raises(ValueError, match="outside"):
        w.set_joint_positions("door", np.array([3.0, 0.0]))


def test_save_restore_is_exact_and_picklable():
    w = sim.World.from_scene("push_t", seed=2)
    state = w.save_state()
    T = w.body_pose("tblock")
    w.push(c_x=T[0, 3] - 0.25, c_y=T[1, 3], dir_x=1.0, dir_y=0.0, distance=0.2)
    after = w.body_pose("tblock")
    w.restore_state(pickle.loads(pickle.dumps(state)))
    np.testing.assert_array_equal(w.body_pose("tblock"), T)
    w.push(c_x=T[0, 3] - 0.25, c_y=T[1, 3], dir_x=1.0, dir_y=0.0, distance=0.2)
    np.testing.assert_array_equal(w.body_pose("tblock"), after)
    assert pickle.loads(pickle.dumps(state)).layout == state.layout != 0
    forged = sim.WorldState(state.time, np.asarray(state.values).tolist(), state.layout ^ 1)
    with pytest.raises(ValueError, match="another structure"):
        w.restore_state(forged)


def test_long_calls_release_the_gil():
    import time

    w = sim.World.from_scene("push_t", seed=0)
    stamps: list[float] = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            stamps.append(time.perf_counter())

    t = threading.Thread(target=count)
    t.start()
    time.sleep(0.01)
    t0 = time.perf_counter()
    w.step(20000)  # ~0.1-0.3 s of C++
    t1 = time.perf_counter()
    stop.set()
    t.join()
    # With the GIL held, the other thread could not run at all in the middle of the call.
    middle = [s for s in stamps if t0 + 0.25 * (t1 - t0) < s < t0 + 0.75 * (t1 - t0)]
    assert len(middle) > 10



def test_execute_a_plan_with_the_planners_sampler():
    from d2f.plan import Plan

    w = sim.World.from_scene("bread_in_bowl", seed=0)
    q0 = w.robot_q
    q1 = q0 + np.array([-0.3, 0.2, 0.1, 0.2, 0.0, -0.2, 0.3])
    times = np.array([0.0, 0.8, 1.6])
    waypoints = np.stack([q0, (q0 + q1) / 2, q1])
    plan = Plan(times=times, waypoints=waypoints, tcp_poses=np.tile(np.eye(4), (3, 1, 1)),
                joint_names=[f"panda_joint{i}" for i in range(1, 8)])
    r = w.execute(plan)
    assert r.status == sim.ActionStatus.completed
    assert r.max_tracking_error < 0.05
    np.testing.assert_allclose(w.robot_q, q1, atol=5e-3)
    # The arrays overload follows the same spline: same result from the same start.
    w2 = sim.World.from_scene("bread_in_bowl", seed=0)
    w2.follow_trajectory(times, waypoints)
    np.testing.assert_array_equal(w2.robot_q, w.robot_q)
    failed = Plan(times=times, waypoints=waypoints, tcp_poses=np.tile(np.eye(4), (3, 1, 1)),
                  joint_names=[f"panda_joint{i}" for i in range(1, 8)], status="ik_failed", message="no IK")
    with pytest.raises(ValueError, match="ik_failed"):
        w.execute(failed)


def test_hiding_the_robot_changes_images_not_physics():
    w = sim.World.from_scene("bread_in_bowl", seed=0)
    seen = w.render("front")
    robot_ids = [i for i, label in enumerate(w.segmentation_labels) if label.startswith("robot/")]
    assert np.isin(seen.seg, robot_ids).sum() > 500
    state = w.save_state()
    w.set_visible("robot", False)
    hidden = w.render("front")
    assert not np.isin(hidden.seg, robot_ids).any()
    np.testing.assert_array_equal(w.save_state().values, state.values)
    w.set_visible("robot", True)
    np.testing.assert_array_equal(w.render("front").rgb, seen.rgb)
    with pytest.raises(ValueError, match="no object"):
        w.set_visible("unicorn", False)


def test_opencv_finds_at_least_50_corners_on_the_rendered_tblock():
    cv2 = pytest.importorskip("cv2")
    w = sim.World.from_scene("push_t", seed=5)
    for cam in ("front", "top"):
        view = w.render(cam)
        grey = cv2.cvtColor(np.ascontiguousarray(view.rgb), cv2.COLOR_RGB2GRAY)
        mask = (view.seg == w.segmentation_id("tblock")).astype(np.uint8) * 255
        corners = cv2.goodFeaturesToTrack(grey, maxCorners=1000, qualityLevel=0.01, minDistance=5, mask=mask)
        assert corners is not None and len(corners) >= 50, cam


def test_identical_worlds_render_bit_identical_images():
    a, b = sim.World.from_scene("open_drawer", seed=6), sim.World.from_scene("open_drawer", seed=6)
    for w in (a, b):
        w.step(50)
    va, vb = a.render("front"), b.render("front")
    assert va.rgb.tobytes() == vb.rgb.tobytes()
    assert va.depth.tobytes() == vb.depth.tobytes()
    assert va.seg.tobytes() == vb.seg.tobytes()


def test_cameras_are_placed_in_the_robot_frame(tmp_path):
    import d2f

    scene = f"""\
name: frames
robot: {{urdf: {d2f.robots.path("franka_panda")}, base_pose: {{xyz: [0.3, -0.2, 0.0], rpy: [0, 0, 0.7]}}}}
bodies:
  - name: table
    static: true
    shapes: [{{type: box, size: [3, 3, 0.05], pose: {{xyz: [0, 0, -0.025]}}}}]
  - name: box
    mass: 0.2
    shapes: [{{type: box, size: [0.1, 0.06, 0.04], pose: {{xyz: [0, 0, 0.02]}}}}]
    pose: {{xyz: [0.8, 0.3, 0.0]}}
cameras:
  - {{name: cam, width: 320, height: 240, fov_y: 0.8, look_at: {{eye: [0.9, -0.5, 0.6], target: [0.5, 0.05, 0.0]}}}}
"""
    path = tmp_path / "frames.yaml"
    path.write_text(scene)
    w = sim.World.from_scene(path)
    T_world_robot = w.robot_base_pose
    assert np.allclose(T_world_robot[:3, 3], [0.3, -0.2, 0.0])
    cam = w.camera("cam")
    view = w.render(cam)
    points, uv = sim.backproject(view.depth, cam)  # robot frame
    on_box = view.seg[uv[:, 1], uv[:, 0]] == w.segmentation_id("box")
    assert on_box.sum() > 200
    world_pts = points[on_box] @ T_world_robot[:3, :3].T + T_world_robot[:3, 3]
    B = w.body_pose("box")
    local = (world_pts - B[:3, 3]) @ B[:3, :3] - [0.0, 0.0, 0.02]
    half = np.array([0.05, 0.03, 0.02])
    assert np.all(np.abs(local) <= half + 2e-3)
    assert np.all(np.max(np.abs(local) / half, axis=1) > 1 - 0.1)  # on the surface, not inside


def test_robot_targets_are_held_by_step():
    w = sim.World.from_scene("open_door", seed=0)
    q = w.robot_q + np.array([0.3, 0.2, -0.2, 0.3, 0.1, -0.2, 0.4])
    w.set_robot_targets(q)
    w.step(int(1.5 / w.timestep))
    np.testing.assert_allclose(w.robot_q, q, atol=2e-3)
    np.testing.assert_allclose(w.robot_qd, 0.0, atol=1e-2)
    w.set_robot_targets(np.full(7, 10.0))  # clamped into the limits
    with pytest.raises(ValueError, match="7 values"):
        w.set_robot_targets(np.zeros(6))
    with pytest.raises(ValueError, match="finite"):
        w.set_robot_targets(np.full(7, np.nan))


_FORKED: dict = {}


def _render_in_child() -> int:
    return int(_FORKED["world"].render("front").rgb.astype(np.int64).sum())


def test_rendering_works_in_a_forked_child():
    import multiprocessing as mp

    w = sim.World.from_scene("push_t", seed=1)
    expected = int(w.render("front").rgb.astype(np.int64).sum())  # starts this process's render worker
    _FORKED["world"] = w
    try:
        with mp.get_context("fork").Pool(1) as pool:
            assert pool.apply(_render_in_child) == expected
    finally:
        _FORKED.clear()
