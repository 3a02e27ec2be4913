"""The structured Levenberg–Marquardt planner (issue 19) from Python: the cost as residuals against the
cost itself and finite differences, LM against SciPy's least_squares on the same residuals (an
independent solver), LM as the default, and planning from two Python threads on one shared
RobotModel (the GIL is released in the solve) against the serial results."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from scipy.optimize import least_squares

from d2f import _core, plan
from d2f.plan.synthetic import rigid_flow


def _problem(robot, steps=8, n=30, seed=3, frames=24):
    f = rigid_flow(robot, frames=frames, n=n, hidden=0.3, seed=seed)
    target, vis = plan.time_align(f.points, f.visible, steps)
    return f.q[0], f.points_tcp, target, vis


def test_residuals_are_the_cost_and_their_jacobian_the_finite_differences(panda):
    p = _problem(panda, steps=4, n=12)
    opts = _core.RigidGraspOptions()
    opts.joint_limit_margin = 0.3  # so the joint hinge is active at random points
    obj = _core.RigidGraspObjective(panda, *p, opts)
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.uniform(panda.lower, panda.upper) for _ in range(obj.steps)])
    r, jac = obj.residuals(x, True)
    cost, grad = obj.evaluate(x)
    assert r.shape == (obj.residual_count,) and jac.shape == (obj.residual_count, obj.variables)
    assert r @ r == pytest.approx(cost, rel=1e-10)
    np.testing.assert_allclose(2 * jac.T @ r, grad, rtol=1e-8, atol=1e-10)
    eps = 1e-6
    fd = np.stack([(obj.residuals(x + eps * e) - obj.residuals(x - eps * e)) / (2 * eps) for e in np.eye(x.size)], 1)
    assert np.linalg.norm(jac - fd) <= 1e-6 * np.linalg.norm(fd)
    with pytest.raises(ValueError, match="H\\*N"):
        obj.residuals(x[:-1])


def test_lm_reaches_scipy_least_squares_on_the_same_residuals(panda):
    p = _problem(panda, steps=8, n=30, seed=5)
    obj = _core.RigidGraspObjective(panda, *p)
    lb, ub = np.tile(panda.lower, obj.steps), np.tile(panda.upper, obj.steps)
    x0 = np.clip(obj.initial_guess(), lb, ub)
    ref = least_squares(lambda x: obj.residuals(x), x0, jac=lambda x: obj.residuals(x, True)[1], bounds=(lb, ub),
                        method="trf", x_scale="jac", ftol=1e-12, xtol=1e-12, gtol=1e-12)
    lm = plan.optimize_rigid_grasp(panda, *p, algorithm="lm")
    assert lm.status == plan.RigidGraspStatus.converged, lm.message
    assert lm.cost.total <= (ref.fun @ ref.fun) * (1 + 1e-6)
    lbfgs = plan.optimize_rigid_grasp(panda, *p, algorithm="lbfgs")
    assert lm.cost.total <= lbfgs.cost.total * (1 + 1e-6)
    assert lm.iterations < lbfgs.iterations


def test_lm_is_the_default_and_its_options_are_checked(panda):
    assert _core.RigidGraspOptions().algorithm == _core.Algorithm.lm
    p = _problem(panda)
    with pytest.raises(ValueError, match="lm_initial_damping"):
        plan.optimize_rigid_grasp(panda, *p, lm_initial_damping=0.0)
    r = plan.optimize_rigid_grasp(panda, *p, max_evaluations=2)
    assert r.iterations == 2 and r.status == plan.RigidGraspStatus.iteration_limit


@pytest.mark.parametrize("algorithm", ["lm", "lbfgs"])
def test_two_threads_on_one_robot_model_plan_as_serial(panda, algorithm):
    problems = [_problem(panda, steps=32, n=80, seed=s, frames=64) for s in (11, 12)]
    serial = [plan.optimize_rigid_grasp(panda, *p, algorithm=algorithm).q for p in problems]
    out: list = [None, None]

    def work(k):
        for _ in range(3):
            out[k] = plan.optimize_rigid_grasp(panda, *problems[k], algorithm=algorithm).q

    threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for k in range(2):
        np.testing.assert_array_equal(out[k], serial[k])
