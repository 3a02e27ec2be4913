"""The Python face of d2f.RobotModel: shapes, dtypes, keywords, agreement with the fixture and SciPy."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import d2f


def test_public_names():
    for name in d2f.__all__:
        assert hasattr(d2f, name), name
    assert d2f.__version__ == "0.1.0"


def test_robot_resolver():
    p = d2f.robots.path("franka_panda")
    assert p.is_file() and p.suffix == ".urdf"
    assert "franka_panda" in d2f.robots.available()
    lim = d2f.robots.limits("franka_panda")
    assert len(lim["acceleration"]) == 7 and lim["acceleration"][1] == 7.5
    with pytest.raises(ValueError, match="unknown robot 'nope'; available robots: franka_panda"):
        d2f.robots.path("nope")


def test_description(panda):
    assert panda.dof == 7
    assert panda.joint_names == [f"panda_joint{i}" for i in range(1, 8)]
    assert panda.link_names[0] == "panda_link0" and panda.link_names[-1] == "panda_grasptarget"
    for arr in (panda.lower, panda.upper, panda.velocity_limits, panda.effort_limits):
        assert arr.shape == (7,) and arr.dtype == np.float64
    assert np.all(panda.lower < panda.upper)


def test_shapes_and_dtypes(panda):
    q = np.zeros(7)
    q[3] = -1.5
    assert panda.fk(q).shape == (4, 4) and panda.fk(q).dtype == np.float64
    assert panda.fk_link(q, "panda_hand").shape == (4, 4)
    assert panda.jacobian(q).shape == (6, 7)
    pose, jac = panda.fk_jacobian(q)
    np.testing.assert_array_equal(jac, panda.jacobian(q))
    np.testing.assert_allclose(pose, panda.fk(q), atol=1e-14)
    assert isinstance(panda.manipulability(q), float)
    # Lists and float32 arrays are accepted and converted.
    np.testing.assert_allclose(panda.fk(list(q)), panda.fk(q.astype(np.float32)), atol=1e-6)


def test_fixture_cases(fk_cases, fixture_urdf):
    ref = d2f.RobotModel.from_urdf(fixture_urdf, base="panda_link0", tip="panda_grasptarget")
    for case in fk_cases["cases"][::10]:
        q = np.array(case["q"])
        for link in ("panda_link8", "panda_hand", "panda_grasptarget"):
            np.testing.assert_allclose(ref.fk_link(q, link), case["poses"][link], atol=1e-6)
        np.testing.assert_allclose(ref.jacobian(q), case["jacobian_grasptarget_world_aligned"], atol=1e-6)
        assert ref.manipulability(q) == pytest.approx(case["manipulability_full"], rel=1e-6)
        assert ref.manipulability_translational(q) == pytest.approx(case["manipulability_translational"], rel=1e-6)


def test_pose_distance_matches_scipy():
    rng = np.random.default_rng(0)
    for _ in range(20):
        a, b = np.eye(4), np.eye(4)
        a[:3, :3] = Rotation.random(random_state=rng).as_matrix()
        b[:3, :3] = Rotation.random(random_state=rng).as_matrix()
        a[:3, 3], b[:3, 3] = rng.normal(size=3), rng.normal(size=3)
        dp, da = d2f.pose_distance(a, b)
        expected = (Rotation.from_matrix(a[:3, :3]) * Rotation.from_matrix(b[:3, :3]).inv()).magnitude()
        assert da == pytest.approx(expected, abs=1e-9)
        assert dp == pytest.approx(np.linalg.norm(a[:3, 3] - b[:3, 3]))


def test_ik_round_trip(panda):
    rng = np.random.default_rng(1)
    for _ in range(50):
        q = rng.uniform(panda.lower, panda.upper)
        target = panda.fk(q)
        result = panda.ik(target, q + rng.normal(0, 0.3, 7))
        assert result.success and result.status == d2f.IkStatus.converged
        assert result.q.shape == (7,)
        assert panda.within_limits(result.q)
        dp, da = d2f.pose_distance(panda.fk(result.q), target)
        assert dp <= 1e-4 and da <= 1e-3
        assert result.position_error == pytest.approx(dp, abs=1e-9)


def test_ik_options_and_failure_value(panda):
    far = np.eye(4)
    far[0, 3] = 2.0
    r = panda.ik(far, np.zeros(7))
    assert not r.success and r.status == d2f.IkStatus.unreachable
    opts = d2f.IkOptions(max_iterations=5, max_restarts=0, seed=3)
    assert opts.max_iterations == 5 and opts.seed == 3
    q = (panda.lower + panda.upper) / 2
    r = panda.ik(panda.fk(q), q, options=opts)
    assert r.success and r.iterations == 0
    assert "converged" in repr(r)


def test_copies_are_independent(panda):
    other = copy.deepcopy(panda)
    q = np.full(7, -0.4)
    np.testing.assert_array_equal(other.fk(q), panda.fk(q))
