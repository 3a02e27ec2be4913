"""The C++-side reproducers of issue 14, each in a fresh interpreter (a crash or a hang must not take
pytest down): every one must end in ValueError / d2f.Error or a correct, finite result.

The C++ half of issue 14 has landed: a reproducer that fails again is a plain failure."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from targets import control_library  # noqa: E402

PRELUDE = r'''
import math, sys, ctypes
import numpy as np
import d2f
from d2f import _core, cloud

def refused_or(fn, ok=lambda r: True, what=""):
    """fn() must raise ValueError/d2f.Error, or return a result for which ok(result) holds."""
    try:
        r = fn()
    except (ValueError, d2f.Error) as e:
        print("refused:", str(e)[:200]); return
    except Exception as e:
        sys.exit(f"FOREIGN {type(e).__name__}: {e}")
    if not ok(r):
        sys.exit(f"VIOLATED {what}: returned {r!r}"[:500])
    print("ok:", repr(r)[:200])

def finite(*xs):
    return all(np.isfinite(np.asarray(x, dtype=float)).all() for x in xs)

def urdf(joints):
    links = sorted({l for p, c, _, _ in joints for l in (p, c)})
    body = "".join(f'<link name="{l}"/>' for l in links)
    for i, (p, c, axis, vel) in enumerate(joints):
        body += (f'<joint name="j{i}" type="revolute"><parent link="{p}"/><child link="{c}"/><axis xyz="{axis}"/>'
                 f'<limit lower="-1" upper="1" velocity="{vel}" effort="10"/></joint>')
    return f'<robot name="r">{body}</robot>'
'''

CTYPES = r'''
lib = ctypes.CDLL(sys.argv[1])
P = ctypes.POINTER(ctypes.c_double)
class Err(ctypes.Structure):
    _fields_ = [("status", ctypes.c_int), ("message", ctypes.c_char * 256)]
lib.d2f_trajectory_from_arrays.restype = ctypes.c_void_p
lib.d2f_trajectory_from_arrays.argtypes = [ctypes.c_size_t, ctypes.c_size_t, P, P, P, P, ctypes.POINTER(Err)]
lib.d2f_trajectory_sample.restype = ctypes.c_int
lib.d2f_trajectory_sample.argtypes = [ctypes.c_void_p, ctypes.c_double, P, P, P]
lib.d2f_trajectory_free.argtypes = [ctypes.c_void_p]
def ptr(a): return a.ctypes.data_as(P)
def traj_ok(times, positions, dof):
    times, positions = np.ascontiguousarray(times, float), np.ascontiguousarray(positions, float)
    err = Err()
    h = lib.d2f_trajectory_from_arrays(len(times), dof, ptr(times), ptr(positions), None, None, ctypes.byref(err))
    if not h:
        print("refused:", err.message.decode()); return
    for t in np.linspace(times[0] - 1, times[-1] + 1, 101):
        q, qd, qdd = (np.zeros(dof) for _ in range(3))
        s = lib.d2f_trajectory_sample(h, float(t), ptr(q), ptr(qd), ptr(qdd))
        if s in (0, 1) and not finite(q, qd, qdd):
            sys.exit(f"VIOLATED: status {s} with q={q}, qd={qd} at t={t}")
    lib.d2f_trajectory_free(h)
    print("ok")
'''

HUGE_CLOUD = "pts = np.array([[0.0, 0, 0], [1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0], [{x}, 0, 0]])\n"

REPRODUCERS = {
    # URDF
    "urdf-joint-own-parent": "refused_or(lambda: d2f.RobotModel.from_urdf_string(urdf([('a', 'b', '0 0 1', 1), ('b', 'b', '0 0 1', 1)]), "
                             "'a', 'b'), "
                             "lambda r: False, 'a self-parent joint loaded')",
    "urdf-three-link-loop": "refused_or(lambda: d2f.RobotModel.from_urdf_string(urdf([('r', 'a', '0 0 1', 1), ('a', 'b', '0 0 1', 1), "
                            "('b', 'a', '0 0 1', 1)]), 'r', 'b'), lambda r: False, 'a loop loaded')",
    "urdf-deep-xml": "refused_or(lambda: d2f.RobotModel.from_urdf_string('<robot name=\"r\">' + '<a>' * 100000 + '</a>' * 100000 "
                     "+ '</robot>', 'a', 'b'), lambda r: False)",
    "urdf-zero-axis": "refused_or(lambda: d2f.RobotModel.from_urdf_string(urdf([('a', 'b', '0 0 0', 1)]), 'a', 'b').fk(np.zeros(1)), "
                      "finite, 'FK of a zero axis')",
    "urdf-huge-origin": "u = urdf([('a', 'b', '0 0 1', 1), ('b', 'c', '0 0 1', 1)]).replace('<axis', '<origin xyz=\"1e308 0 0\"/><axis')\n"
                        "refused_or(lambda: d2f.RobotModel.from_urdf_string(u, 'a', 'c').fk(np.zeros(2)), finite, "
                        "'FK of two joint origins of 1e308')",
    "urdf-velocity-0": "refused_or(lambda: d2f.RobotModel.from_urdf_string(urdf([('a', 'b', '0 0 1', 0)]), 'a', 'b').velocity_limits, "
                       "lambda v: finite(v) and min(v) > 0, 'velocity limit 0')",
    "urdf-velocity-negative": "refused_or(lambda: d2f.RobotModel.from_urdf_string(urdf([('a', 'b', '0 0 1', -1)]), 'a', 'b')"
                              ".velocity_limits, lambda v: finite(v) and min(v) > 0, 'velocity limit -1')",
    # point clouds
    "knn-beyond-float32": HUGE_CLOUD.format(x="1e39") + "refused_or(lambda: cloud.knn(pts, pts[:1], 2), "
                          "lambda r: list(np.asarray(r[0])[0]) in ([0, 1], [0, 2], [0, 3]))",
    "knn-beyond-1e19": "pts = np.array([[1e20, 0, 0], [1e20 + 2**47, 0, 0], [-1e20, 0, 0]])\n"
                       "refused_or(lambda: cloud.knn(pts, np.array([[1e20 + 2**47 - 2**40, 0, 0]]), 1), "
                       "lambda r: int(np.asarray(r[0])[0, 0]) == 1, 'nearest neighbour')",
    "normals-beyond-float32": HUGE_CLOUD.format(x="1e39") + "refused_or(lambda: cloud.estimate_normals(pts, 3, np.zeros(3)), finite)",
    "outliers-beyond-float32": HUGE_CLOUD.format(x="1e39") + "refused_or(lambda: cloud.remove_outliers(pts, 2, 1.0))",
    "grasps-beyond-float32": HUGE_CLOUD.format(x="1e39") + "refused_or(lambda: cloud.grasp_candidates(pts, camera_position=[1, 1, 1]), "
                             "lambda gs: all(finite(g.pose, g.score) for g in gs))",
    "crop-box-nan": "refused_or(lambda: cloud.crop_box(np.zeros((3, 3)), np.array([np.nan] * 3), np.ones(3)), lambda r: False, "
                    "'a NaN box')",
    "crop-box-inverted": "refused_or(lambda: cloud.crop_box(np.zeros((3, 3)), np.ones(3), -np.ones(3)), lambda r: False, "
                         "'an inverted box')",
    "voxel-2^21-apart": "v = 0.01\nrefused_or(lambda: cloud.voxel_downsample(np.array([[0.0, 0, 0], [2**21 * v + v / 2, 0, 0]]), v), "
                        "lambda r: len(r) == 2, 'points 2^21 voxels apart merged')",
    "voxel-tiny": "refused_or(lambda: cloud.voxel_downsample(np.array([[0.0, 0, 0], [1.0, 0, 0]]), 1e-300), "
                  "lambda r: len(r) == 2)",
    "hand-size-0": "pts = np.random.default_rng(0).normal(0, 0.02, (200, 3)) + [0.5, 0, 0.1]\n"
                   "refused_or(lambda: cloud.grasp_candidates(pts, camera_position=[1, 0, 1], finger_length=0.0), "
                   "lambda gs: all(finite(g.pose, g.score) for g in gs), 'NaN grasp scores')",
    # bindings: non-real dtypes
    "fk-complex": "r = d2f.RobotModel.from_urdf(d2f.robots.path('franka_panda'), 'panda_link0', 'panda_grasptarget')\n"
                  "refused_or(lambda: r.fk(np.zeros(7, complex) + 1j), lambda x: False, 'complex q')",
    "fk-string": "r = d2f.RobotModel.from_urdf(d2f.robots.path('franka_panda'), 'panda_link0', 'panda_grasptarget')\n"
                 "refused_or(lambda: r.fk(np.array(['0'] * 7)), lambda x: False, 'string q')",
    "knn-complex": "refused_or(lambda: _core.knn(np.zeros((4, 3), complex), np.zeros((1, 3)), 1), lambda x: False, 'complex points')",
    # trajectories: the binding and the C API
    "joint-trajectory-tiny-step": "refused_or(lambda: _core.JointTrajectory(np.array([0.0, 1e-300]), np.array([[0.0], [1.0]]))"
                                  ".sample(np.linspace(-1, 1, 11)), lambda r: finite(*r))",
    "joint-trajectory-huge-waypoint": "refused_or(lambda: _core.JointTrajectory(np.array([0.0, 1.0, 2.0]), np.array([[0.0], [1e308], [0.0]]))"
                                      ".sample(np.linspace(-1, 3, 41)), lambda r: finite(*r))",
    "c-trajectory-tiny-step": CTYPES + "traj_ok([0.0, 1e-300, 1.0], [0.0, 1.0, 0.0], 1)",
    "c-trajectory-huge-waypoint": CTYPES + "traj_ok([0.0, 1.0, 2.0], [0.0, 1e308, 0.0], 1)",
    "c-torque-limit-inf": CTYPES + r'''
class Imp(ctypes.Structure):
    _fields_ = [("dof", ctypes.c_size_t)] + [(n, ctypes.c_double * 16) for n in ("stiffness", "damping", "torque_limit", "velocity_limit")]
lib.d2f_impedance_torque.restype = ctypes.c_int
g = Imp(); g.dof = 1; g.stiffness[0] = 1e308; g.damping[0] = 0; g.torque_limit[0] = math.inf; g.velocity_limit[0] = 1
q, qd, qd_d, tau = np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1)
q_d = np.array([1e10])
s = lib.d2f_impedance_torque(ctypes.byref(g), ptr(q), ptr(qd), ptr(q_d), ptr(qd_d), ptr(tau))
if s in (0, 1) and not finite(tau):
    sys.exit(f"VIOLATED: status {s} with tau {tau}")
print("status", s, tau)
''',
    # simulation
    "scene-1e308": r'''
import yaml, tempfile, d2f.sim
from pathlib import Path
doc = yaml.safe_load(Path(d2f.sim.__file__).resolve().parents[3].joinpath("scenes", "push_t.yaml").read_text())
doc["bodies"][2]["shapes"][0]["size"] = [1e308, 0.2, 0.03]
p = Path(tempfile.mkdtemp()) / "s.yaml"; p.write_text(yaml.safe_dump(doc))
def run():
    w = d2f.sim.World.from_scene(str(p)); w.step(50); return [w.body_pose(b) for b in w.body_names]
refused_or(run, lambda poses: finite(*poses), "body poses after stepping")
''',
    "render-singular-K": r'''
import d2f.sim
w = d2f.sim.World.from_scene("push_t")
cam = d2f.sim.Camera(width=8, height=6, K=np.zeros((3, 3)), T_robot_cam=d2f.sim.look_at(np.array([1.0, 0, 0.6]), np.zeros(3)))
refused_or(lambda: w.render(cam), lambda img: False, "a singular K rendered")
''',
    "restore-state-random": r'''
import d2f.sim
w = d2f.sim.World.from_scene("push_t")
s = w.save_state()
v = np.random.default_rng(0).normal(size=len(s.values)) * 10
v[0] = s.values[0]  # a valid step count: the rest random
bad = d2f.sim.WorldState(s.time, list(v), s.layout)
refused_or(lambda: (w.restore_state(bad), w.step(5), [w.body_pose(b) for b in w.body_names])[2], lambda p: False,
           "random state values restored")
''',
    "restore-state-huge-steps": r'''
import d2f.sim
w = d2f.sim.World.from_scene("push_t")
s = w.save_state()
v = list(s.values); v[0] = 1e300
refused_or(lambda: w.restore_state(d2f.sim.WorldState(s.time, v, s.layout)), lambda r: False, "a step count of 1e300")
''',
}


@pytest.mark.parametrize("name", sorted(REPRODUCERS))
def test_cpp_reproducer(name):
    code = PRELUDE + REPRODUCERS[name]
    args = []
    if name.startswith("c-"):
        lib = control_library()
        if lib is None:
            pytest.skip("the controller library (libd2f_control.so) is not built")
        args = [str(lib)]
    try:
        r = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=60,
                           env={**os.environ, "OMP_NUM_THREADS": "1"})
    except subprocess.TimeoutExpired:
        pytest.fail(f"{name} hangs (> 60 s)")
    if r.returncode != 0:
        lines = r.stderr.strip().splitlines() or [f"exit status {r.returncode}"]
        why = next((ln for ln in lines if ln.startswith(("VIOLATED", "FOREIGN"))), lines[-1])[:300]
        pytest.fail(f"{name}: exit {r.returncode}: {why}")
