"""Bad input never crashes: every mistake raises ValueError with a message naming the problem."""

from __future__ import annotations

import numpy as np
import pytest

import d2f

PANDA = d2f.robots.path("franka_panda")


def test_wrong_q_length(panda):
    with pytest.raises(ValueError, match="expected q with 7 values, got 6"):
        panda.fk(np.zeros(6))
    with pytest.raises(ValueError, match="expected q with 7 values, got 8"):
        panda.jacobian(np.zeros(8))
    with pytest.raises(ValueError, match="expected q_seed with 7 values, got 3"):
        panda.ik(np.eye(4), np.zeros(3))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite(panda, bad):
    q = np.zeros(7)
    q[4] = bad
    with pytest.raises(ValueError, match="q must be finite, but entry 4 is"):
        panda.fk(q)
    with pytest.raises(ValueError, match="must be finite"):
        panda.manipulability(q)
    target = np.eye(4)
    target[0, 3] = bad
    with pytest.raises(ValueError, match="target must be finite"):
        panda.ik(target, np.zeros(7))


def test_target_shape(panda):
    with pytest.raises(ValueError, match=r"expected target of shape \(4, 4\), got \(3, 4\)"):
        panda.ik(np.eye(4)[:3], np.zeros(7))


def test_unknown_links(panda):
    with pytest.raises(ValueError, match="unknown link 'gripper'"):
        d2f.RobotModel.from_urdf(PANDA, "panda_link0", "gripper")
    with pytest.raises(ValueError, match="'panda_leftfinger' is not on the chain"):
        panda.fk_link(np.zeros(7), "panda_leftfinger")


def test_malformed_urdf_text():
    with pytest.raises(ValueError, match="malformed URDF"):
        d2f.RobotModel.from_urdf_string("<robot name='x'><link name='a'>", "a", "b")


def test_malformed_urdf_file(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot><joint/></robot>")
    with pytest.raises(ValueError, match=f"malformed URDF \\(file '{bad}'\\)"):
        d2f.RobotModel.from_urdf(bad, "a", "b")


def test_missing_file(tmp_path):
    missing = tmp_path / "missing.urdf"
    with pytest.raises(ValueError, match="cannot read URDF file .*missing.urdf"):
        d2f.RobotModel.from_urdf(missing, "panda_link0", "panda_hand")


def test_base_and_tip_not_connected():
    with pytest.raises(ValueError, match="not connected"):
        d2f.RobotModel.from_urdf(PANDA, "panda_leftfinger", "panda_rightfinger")
    with pytest.raises(ValueError, match="not an ancestor"):
        d2f.RobotModel.from_urdf(PANDA, "panda_hand", "panda_link0")


def test_error_class_is_exported():
    assert issubclass(d2f.Error, RuntimeError)
