"""Issue 14, the C++ half seen from Python: the binding boundary's one conversion helper refuses
complex, string and object arrays and wrong ndim with ValueError (numpy used to drop the imaginary
part or parse the string), and the reproducers that hung or crashed the process now raise.

Cases that used to hang or crash run in a child process with a timeout, so a regression fails the
test instead of the session."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

import d2f
from d2f import _core

Q = np.zeros(7)


@pytest.fixture(scope="module")
def panda():
    return d2f.RobotModel.from_urdf(d2f.robots.path("franka_panda"), "panda_link0", "panda_grasptarget")


BAD_DTYPES = [
    pytest.param(np.zeros(7, dtype=complex) + 1j, "complex128", id="complex"),
    pytest.param(np.array(["0"] * 7), "<U1", id="str"),
    pytest.param(np.array([b"0"] * 7), "|S1", id="bytes"),
    pytest.param(np.array([0.0] * 6 + [object()], dtype=object), "object", id="object"),
    pytest.param(["0"] * 7, "<U1", id="list-of-str"),
    pytest.param([1j] * 7, "complex128", id="list-of-complex"),
]


@pytest.mark.parametrize("q, dtype", BAD_DTYPES)
def test_vector_arguments_refuse_non_real_dtypes(panda, q, dtype):
    with pytest.raises(ValueError, match=rf"real \(bool, integer or float\) dtype, got {dtype}"):
        panda.fk(q)
    with pytest.raises(ValueError, match="dtype"):
        panda.jacobian(q)
    with pytest.raises(ValueError, match="dtype"):
        _core.JointTrajectory.time_parameterize(np.zeros((2, 7)), q, np.ones(7))


def test_vector_arguments_refuse_wrong_ndim(panda):
    with pytest.raises(ValueError, match="with 1 dimension, got 2"):
        panda.fk(np.zeros((1, 7)))
    with pytest.raises(ValueError, match="with 1 dimension, got 0"):
        panda.fk(np.float64(0.0))
    with pytest.raises(ValueError, match="with 1 to 2 dimensions, got 3"):
        panda.ik(np.eye(4)[None], Q)
    # Real dtypes of any width still convert.
    np.testing.assert_allclose(panda.fk(np.zeros(7, dtype=np.float32)), panda.fk(Q))
    np.testing.assert_allclose(panda.fk(np.zeros(7, dtype=np.int64)), panda.fk(Q))
    np.testing.assert_allclose(panda.fk([0] * 7), panda.fk(Q))


def test_point_and_pose_arguments_refuse_non_real_dtypes():
    pts = np.random.default_rng(0).uniform(size=(30, 3))
    with pytest.raises(ValueError, match="complex128"):
        _core.knn(pts.astype(complex), pts, 2)
    with pytest.raises(ValueError, match="with 2 dimensions, got 3"):
        _core.knn(pts[None], pts, 2)
    with pytest.raises(ValueError, match="expected lower with a real"):
        _core.crop_box(pts, np.zeros(3, dtype=complex), np.ones(3))
    with pytest.raises(ValueError, match="expected viewpoint with a real"):
        _core.estimate_normals(pts, 5, ["a", "b", "c"])
    with pytest.raises(ValueError, match="expected poses with a real"):
        _core.PoseSpline(np.tile(np.eye(4), (3, 1, 1)).astype(complex))
    with pytest.raises(ValueError, match="expected visible with a bool or integer dtype, got float64"):
        _core.optimize_rigid_grasp(
            d2f.RobotModel.from_urdf(d2f.robots.path("franka_panda"), "panda_link0", "panda_grasptarget"),
            Q, pts[:4], np.zeros((3, 4, 3)), np.ones((3, 4)))
    opts = _core.RigidGraspOptions()
    with pytest.raises(ValueError, match="workspace_lower"):
        opts.workspace_lower = np.zeros(3, dtype=complex)
    with pytest.raises(ValueError, match="expected workspace_lower with 3 values, got 2"):
        opts.workspace_lower = [0.0, 0.0]
    cam = _core.sim.Camera(width=8, height=8, K=np.array([[8.0, 0, 4], [0, 8, 4], [0, 0, 1]]), T_robot_cam=np.eye(4))
    with pytest.raises(ValueError, match="dtype"):
        cam.K = np.eye(3, dtype=complex)
    with pytest.raises(ValueError, match=r"shape \(3, 3\)"):
        cam.K = np.eye(4)


def test_urdf_reproducers_raise_instead_of_hanging_or_crashing():
    # Each in a child process: before the fix two of them hung forever and one was a segfault.
    code = textwrap.dedent(
        r"""
        import d2f
        def joint(n, p, c, axis="0 0 1", vel="1"):
            return (f'<joint name="{n}" type="revolute"><parent link="{p}"/><child link="{c}"/>'
                    f'<axis xyz="{axis}"/><limit lower="-1" upper="1" effort="1" velocity="{vel}"/></joint>')
        links = lambda *ns: "".join(f'<link name="{n}"/>' for n in ns)
        cases = {
            "self": links("r", "a") + joint("j1", "r", "a") + joint("j2", "a", "a"),
            "loop": links("r", "a", "b") + joint("j1", "r", "a") + joint("j2", "a", "b") + joint("j3", "b", "a"),
            "axis": links("r", "a") + joint("j1", "r", "a", axis="0 0 0"),
            "vel0": links("r", "a") + joint("j1", "r", "a", vel="0"),
            "vel-1": links("r", "a") + joint("j1", "r", "a", vel="-1"),
        }
        for name, body in cases.items():
            try:
                d2f.RobotModel.from_urdf_string(f'<robot name="x">{body}</robot>', "r", "a")
                print(name, "LOADED")
            except ValueError as e:
                assert "\n" not in str(e)
                print(name, "ValueError")
        try:
            d2f.RobotModel.from_urdf_string('<robot name="x">' + "<a>" * 100000 + "</a>" * 100000 + "</robot>", "r", "a")
            print("deep LOADED")
        except ValueError as e:
            print("deep ValueError")
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.split()
    assert lines == ["self", "ValueError", "loop", "ValueError", "axis", "ValueError", "vel0", "ValueError",
                     "vel-1", "ValueError", "deep", "ValueError"], out.stdout


def test_cloud_reproducers_raise_instead_of_aborting():
    code = textwrap.dedent(
        """
        import numpy as np
        from d2f import _core
        pts = np.random.default_rng(0).uniform(size=(40, 3))
        pts[7, 1] = 1e39  # finite in float64, beyond float32: FLANN aborted the process
        for name, call in [("knn", lambda: _core.knn(pts, pts[:3], 2)),
                           ("normals", lambda: _core.estimate_normals(pts, 8, [0.0, 0.0, 1.0])),
                           ("outliers", lambda: _core.remove_outliers(pts, 8, 2.0))]:
            try:
                call()
                print(name, "OK")
            except ValueError as e:
                print(name, "ValueError" if "beyond the bound" in str(e) else str(e))
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["knn", "ValueError", "normals", "ValueError", "outliers", "ValueError"], out.stdout


def test_cloud_values_at_the_python_surface():
    pts = np.random.default_rng(1).uniform(size=(20, 3))
    with pytest.raises(ValueError, match="must not be NaN"):
        _core.crop_box(pts, [np.nan, 0, 0], [1, 1, 1])
    with pytest.raises(ValueError, match="inverted on axis 2"):
        _core.crop_box(pts, [0, 0, 0.6], [1, 1, 0.5])
    v = 0.01
    far = np.array([[0.005, 0.005, 0.005], [0.005 + v * 2**21, 0.005, 0.005]])
    assert len(_core.voxel_downsample(far, v, 0)) == 2  # merged into one before
    opts = _core.GraspOptions()
    opts.finger_breadth = 0.0
    with pytest.raises(ValueError, match="finger_breadth must be finite and > 0"):
        _core.grasp_candidates(pts, pts, [0, 0, 1], np.zeros((0, 3)), opts)


def test_joint_trajectory_refuses_degenerate_input():
    with pytest.raises(ValueError, match="below the minimum"):
        _core.JointTrajectory(np.array([0.0, 1e-300]), np.zeros((2, 7)))
    w = np.zeros((2, 7))
    w[1, 0] = 1e308
    with pytest.raises(ValueError, match="beyond the bound"):
        _core.JointTrajectory(np.array([0.0, 1.0]), w)
    traj = _core.JointTrajectory(np.array([0.0, 1.0]), np.zeros((2, 7)))
    with pytest.raises(ValueError, match="expected velocity_limits with 7 values, got 6"):
        traj.limit_ratios(np.ones(6), np.ones(7))


def test_sim_reproducers_raise():
    import d2f.sim as sim

    world = sim.World.from_scene("push_t")
    cam = world.cameras[0]
    singular = _core.sim.Camera(width=16, height=12, K=np.array([[10.0, 0, 8], [0, 10, 6], [0, 0, 0]]),
                                T_robot_cam=cam.T_robot_cam)
    with pytest.raises(ValueError, match="camera K must be"):
        world.render(singular)
    state = world.save_state()
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="restore_state: value"):
        world.restore_state(_core.sim.WorldState(0.0, list(rng.uniform(-1e3, 1e3, len(state.values))), 0))
    bad_steps = list(state.values)
    bad_steps[0] = 1e300
    with pytest.raises(ValueError, match="the step count"):
        world.restore_state(_core.sim.WorldState(state.time, bad_steps, 0))
    world.restore_state(state)


def test_world_state_values_refuse_complex_and_strings():
    with pytest.raises(ValueError, match="expected values with a real"):
        _core.sim.WorldState(0.0, np.ones(4, dtype=complex))
    with pytest.raises(ValueError, match="expected values with a real"):
        _core.sim.WorldState(0.0, ["1", "2"])
    with pytest.raises(ValueError, match="with 1 dimension, got 2"):
        _core.sim.WorldState(0.0, np.ones((2, 2)))
    s = _core.sim.WorldState(0.5, [1, 2.5], 7)
    np.testing.assert_array_equal(s.values, [1.0, 2.5])


def _write_d2ftraj(path, times, positions, lower, upper):
    """The controller's trajectory file (d2f/control.h, d2f_trajectory_save), written here by hand."""
    import struct
    import zlib

    times, positions = np.asarray(times, float), np.asarray(positions, float)
    count, dof = positions.shape
    body = b"D2FTRAJ\0" + struct.pack("<IIQ", 1, dof, count) + times.tobytes() + positions.tobytes()
    body += np.asarray(lower, float).tobytes() + np.asarray(upper, float).tobytes()
    path.write_bytes(body + struct.pack("<I", zlib.crc32(body)))


def test_the_controller_example_refuses_a_plan_that_starts_away_from_the_arm(tmp_path):
    from pathlib import Path

    exe = Path(__file__).resolve().parents[2] / "build" / "examples" / "example_controller_loop"
    if not exe.exists():
        pytest.skip(f"{exe} is not built")
    q_arm = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.7853981633974483])  # bread_in_bowl.yaml
    lower, upper = np.full(7, -4.0), np.full(7, 4.0)
    near = np.stack([q_arm, q_arm + 0.1])
    far = near.copy()
    far[0, 3] += 1.6  # the new user's plan: 1.6 rad away on joint 4
    _write_d2ftraj(tmp_path / "far.d2ftraj", [0.0, 2.0], far, lower, upper)
    out = subprocess.run([str(exe), str(tmp_path / "far.d2ftraj")], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2, (out.stdout, out.stderr)
    assert "plan refused: D2F_ERR_START, it starts 1.600 rad from the arm" in out.stderr
    _write_d2ftraj(tmp_path / "near.d2ftraj", [0.0, 2.0], near, lower, upper)
    out = subprocess.run([str(exe), str(tmp_path / "near.d2ftraj")], capture_output=True, text=True, timeout=120)
    assert "plan refused" not in out.stderr, out.stderr


def test_shape_mismatch_is_a_value_error():
    pts = np.random.default_rng(2).uniform(size=(10, 3))
    with pytest.raises(ValueError, match=r"expected an array of shape \(N, 3\), got shape \(10, 4\)"):
        _core.knn(np.zeros((10, 4)), pts, 2)


def test_camera_sizes_beyond_int_are_value_errors():
    K = np.array([[8.0, 0, 4], [0, 8, 3], [0, 0, 1]])
    for bad in (2**31, 2**40, -2**40):
        with pytest.raises(ValueError, match="within int's range"):
            _core.sim.Camera(width=bad, height=6, K=K, T_robot_cam=np.eye(4))
    with pytest.raises(ValueError, match="as an integer"):
        _core.sim.Camera(width=8.5, height=6, K=K, T_robot_cam=np.eye(4))
    cam = _core.sim.Camera(width=np.int64(8), height=6, K=K, T_robot_cam=np.eye(4))
    assert (cam.width, cam.height) == (8, 6)
    with pytest.raises(ValueError, match="within int's range"):
        cam.height = 2**40
