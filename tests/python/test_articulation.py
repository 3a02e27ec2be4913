"""The articulation estimator (`d2f.flow.articulation`) on flows whose truth is known by construction:
a door turning about a tilted hinge, a drawer sliding, a carried (free) object, and the refusals."""

from __future__ import annotations

import numpy as np
import pytest

from d2f.flow.articulation import Articulation, ArticulationError, axis_consistency, fit_articulation
from d2f.geometry import angle_about, axis_angle, kabsch


def _door(T=30, n=120, axis=(0.1, -1.0, 0.05), origin=(0.5, 0.1, 0.03), final_deg=70.0, noise=0.002, seed=0,
          lost_after=None):
    """A 0.4 × 0.22 m panel turning about ``axis`` through ``origin`` (min-jerk to ``final_deg``); the
    points' noise ``noise`` [m]; after frame ``lost_after`` only 3 points stay visible."""
    rng = np.random.default_rng(seed)
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    o = np.asarray(origin, float)
    u = np.cross(a, [0.0, 0.0, 1.0])
    u /= np.linalg.norm(u)
    up = np.cross(u, a)  # the panel spans the axis and "up" from it
    s, h = rng.uniform(-0.2, 0.2, n), rng.uniform(0.03, 0.22, n)
    p0 = o + s[:, None] * a + h[:, None] * up
    tau = np.linspace(0, 1, T)
    theta = np.radians(final_deg) * tau ** 3 * (10 - 15 * tau + 6 * tau ** 2)
    P = np.stack([(p0 - o) @ axis_angle(a, th).T + o for th in theta]) + noise * rng.standard_normal((T, n, 3))
    V = np.ones((T, n), bool)
    if lost_after is not None:
        V[lost_after:, 3:] = False
    P[~V] = np.nan
    return P, V, a, o, theta


def _axis_error_deg(a, b):
    return float(np.degrees(np.arccos(min(1.0, abs(float(a @ b))))))


def _line_distance(p, a, q):
    d = q - p
    return float(np.linalg.norm(d - (d @ a) * a))


def test_a_turning_door_gives_its_hinge_and_angle_profile():
    P, V, a, o, theta = _door()
    art = fit_articulation(P, V, np.ones(P.shape[1], bool))
    assert art.kind == "revolute", art.criterion
    assert _axis_error_deg(art.axis, a) < 1.0
    assert _line_distance(art.origin, a, o) < 0.005
    assert np.abs(art.q - theta).max() < np.radians(1.5)
    assert abs(art.q_final - theta[-1]) < np.radians(1.5)
    assert art.confidence > 0.5 and art.residual_m < 1.2 * art.residual_free_m + 0.001
    # q > 0 the way the video turns it: the model moves frame 0's points onto the last frame's
    moved = art.motion(P[0])[-1]
    assert np.nanmedian(np.linalg.norm(moved - P[-1], axis=1)) < 0.006


def test_the_opening_past_the_tracks_comes_from_the_few_points_left():
    # after frame 18 (about 45°) three points stay: too few for a trusted rigid fit, enough about the axis
    P, V, a, o, theta = _door(lost_after=18)
    art = fit_articulation(P, V, np.ones(P.shape[1], bool))
    assert art.kind == "revolute"
    assert not art.trusted[18:].any() and set(art.q_source[18:]) == {"points"}
    # each point's angle errs by about 2 mm / r, 0.6-1.3 deg at the three points' radii (9-21 cm; its
    # frame-0 position is averaged over the trusted frames), plus the axis's error: 3 deg for the final
    assert abs(art.q_final - theta[-1]) < np.radians(3.0)


def test_a_track_that_jumps_off_the_part_is_not_evidence():
    P, V, a, o, theta = _door(lost_after=18)
    P[18:, 0] += [0.0, 0.0, -0.08]  # one of the three slid onto the table
    art = fit_articulation(P, V, np.ones(P.shape[1], bool))
    assert abs(art.q_final - theta[-1]) < np.radians(3.0)  # the two left, as above


def test_a_drawer_slides():
    rng = np.random.default_rng(1)
    T, n = 25, 80
    d = np.array([-0.9, 0.3, 0.0])
    d /= np.linalg.norm(d)
    p0 = rng.uniform([0.4, -0.1, 0.05], [0.5, 0.1, 0.15], (n, 3))
    travel = 0.22 * np.linspace(0, 1, T) ** 2
    P = p0[None] + travel[:, None, None] * d + 0.0015 * rng.standard_normal((T, n, 3))
    art = fit_articulation(P, np.ones((T, n), bool), np.ones(n, bool))
    assert art.kind == "prismatic", art.criterion
    assert _axis_error_deg(art.axis, d) < 1.0
    assert np.abs(art.q - travel).max() < 0.004 and abs(art.q_final - travel[-1]) < 0.004
    with pytest.raises(ValueError, match="free part"):
        Articulation(**{**art.__dict__, "kind": "free"}).pose(0.1)


def test_a_carried_object_is_free():
    rng = np.random.default_rng(2)
    T, n = 20, 60
    p0 = rng.uniform(-0.04, 0.04, (n, 3)) + [0.5, 0.0, 0.05]
    P = np.empty((T, n, 3))
    for t in range(T):
        R = axis_angle([0.3, 0.2, 1.0], 0.6 * t / T)
        c = np.array([0.5 - 0.1 * t / T, 0.2 * np.sin(np.pi * t / T), 0.05 + 0.15 * (t / T) ** 2])
        P[t] = (p0 - p0.mean(axis=0)) @ R.T + c
    art = fit_articulation(P, np.ones((T, n), bool), np.ones(n, bool))
    assert art.kind == "free" and np.isnan(art.q_final)


def test_refusals_name_the_problem():
    P, V, *_ = _door(n=5)
    with pytest.raises(ArticulationError, match="too few points on the moving part"):
        fit_articulation(P, V, np.ones(5, bool))
    still = np.repeat(_door()[0][:1], 10, axis=0)
    with pytest.raises(ArticulationError, match="does not move"):
        fit_articulation(still, np.ones(still.shape[:2], bool), np.ones(still.shape[1], bool))
    with pytest.raises(ValueError, match="expected points"):
        fit_articulation(P[0], V, np.ones(5, bool))


def test_the_record_round_trips():
    P, V, *_ = _door()
    art = fit_articulation(P, V, np.ones(P.shape[1], bool))
    back = Articulation.from_dict(art.to_dict())
    np.testing.assert_allclose(back.axis, art.axis, atol=1e-6)
    np.testing.assert_allclose(back.q, art.q, atol=1e-6)
    assert back.kind == art.kind and back.q_source == art.q_source
    # the saved axis (6 decimals) comes back exactly unit: the poses it gives are rigid to the IK's
    # 1e-6 check (a 3-4e-6 error in a loaded axis once made a finishing push's IK refuse its target)
    d = art.to_dict()
    d["axis"] = [1.00001 * v for v in d["axis"]]
    back = Articulation.from_dict(d)
    assert abs(np.linalg.norm(back.axis) - 1.0) < 1e-12
    R = back.pose(1.2)[:3, :3]
    assert np.abs(R.T @ R - np.eye(3)).max() < 1e-12
    with pytest.raises(ValueError, match="unit axis"):
        Articulation.from_dict({**d, "axis": [0.0, 0.0, 0.0]})
    with pytest.raises(ValueError, match="d2f.Articulation"):
        Articulation.from_dict({"kind": "revolute"})


def test_geometry_kabsch_and_angles():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(10, 3))
    R = axis_angle([1, 2, 3], 0.7)
    Rk, t = kabsch(a, a @ R.T + [1, 2, 3])
    np.testing.assert_allclose(Rk, R, atol=1e-9)
    np.testing.assert_allclose(t, [1, 2, 3], atol=1e-9)
    assert abs(angle_about(R, np.array([1, 2, 3]) / np.sqrt(14)) - 0.7) < 1e-9


def test_a_part_that_turns_about_another_axis_partway_is_inconsistent():
    P, V, a, o, theta = _door(T=40, final_deg=70.0, noise=0.001)
    clean = fit_articulation(P, V, np.ones(P.shape[1], bool))
    r = axis_consistency(P, V, clean)
    assert r["consistent"] is True and r["angle_deg"] < 3.0 and r["offset_mm_per_deg"] < 0.1, r
    # from frame 20 on, the door turns about a hinge tilted 30 deg (the paper's "wrong axis" failure)
    b = axis_angle([0.0, 0.0, 1.0], np.radians(30.0)) @ a
    W = P.copy()
    for t in range(20, 40):
        W[t] = (P[20] - o) @ axis_angle(b, theta[t] - theta[20]).T + o
    art = fit_articulation(W, V, np.ones(P.shape[1], bool))
    if art.kind == "free":  # one revolute model cannot explain it at all: no joint to follow either way
        return
    r = axis_consistency(W, V, art)
    assert r["consistent"] is False and r["angle_deg"] > 20.0 and r["offset_mm_per_deg"] > 0.5, r
    assert "wrong axis" in r["reason"]


def test_a_poorly_placed_half_axis_is_not_a_wrong_axis():
    """A second half that turns little and noisily gets an axis of its own far from the first half's
    (a clean oven dream's split by 52.5°), while a turn about the first half's axis explains it as well:
    consistent, judged by the offset, not by the angle."""
    P, V, a, o, theta = _door(T=40, final_deg=40.0, noise=0.004, seed=1)
    # the second half: only a patch of 8 neighbouring points stays tracked (its own axis is then
    # poorly placed: 32° from the first half's here)
    near = np.argsort(np.linalg.norm(P[0] - P[0, 0], axis=1))[:8]
    lost = np.ones(P.shape[1], bool)
    lost[near] = False
    V[22:, lost] = False
    P[~V] = np.nan
    art = fit_articulation(P, V, np.ones(P.shape[1], bool))
    r = axis_consistency(P, V, art)
    assert r["angle_deg"] > 12.0, r  # the halves' angle alone would call it a wrong axis
    assert r["consistent"] is True and r["offset_mm_per_deg"] < 0.5, r


def _door_depth_video(theta, a, o, camera, *, width=0.36, height=0.22, thickness=0.012, wall=1.2):
    """Depth images (T, H, W) [m] of a thin flat door (a box ``width`` along the hinge, ``height`` up
    from it, ``thickness`` behind its front face) turning by ``theta`` about ``a`` through ``o``, before
    a wall ``wall`` m from the camera: by casting each pixel's ray on the door's six faces."""
    H, W = camera.height, camera.width
    vv, uu = np.mgrid[0:H, 0:W]
    rays_c = camera.backproject(np.c_[uu.ravel(), vv.ravel()].astype(float), np.ones(H * W))
    Rc, tc = camera.T_robot_cam[:3, :3], camera.T_robot_cam[:3, 3]
    rays = rays_c @ Rc.T  # robot frame, z_cam = 1 per unit of the parameter: the parameter is the depth
    u = np.cross(a, [0.0, 0.0, 1.0])
    u /= np.linalg.norm(u)
    up = np.cross(u, a)  # the door's face spans a (across) and up; its outward normal is -u
    out = []
    for th in theta:
        R = axis_angle(a, th)
        ex, ey, ez = R @ a, R @ up, R @ u  # the box's axes: along the hinge, up, inward (thickness)
        c = o + R @ (0.5 * height * up + 0.5 * thickness * u)
        half = np.array([width / 2, height / 2, thickness / 2])
        # slab test in the box frame
        d = np.stack([rays @ e for e in (ex, ey, ez)], axis=1)
        p = np.array([(tc - c) @ e for e in (ex, ey, ez)])
        with np.errstate(divide="ignore", invalid="ignore"):
            t1, t2 = (-half - p) / d, (half - p) / d
        tmin = np.nanmax(np.minimum(t1, t2), axis=1)
        tmax = np.nanmin(np.maximum(t1, t2), axis=1)
        hit = (tmax >= tmin) & (tmin > 0)
        depth = np.full(H * W, wall)
        depth[hit] = np.minimum(tmin[hit], wall)
        out.append(depth.reshape(H, W))
    return np.stack(out)


def test_the_doors_plane_in_the_depth_video_gives_its_angle_past_the_tracks():
    """Past the tracks the depth video decides the opening. With only the free edge's points tracked
    the fitted hinge line is off, and the posed frame-0 surface searched for in the depth video ends
    short (here 78.7° for 75°, failing the bounds below); the door's plane in the depth video needs
    the axis's direction only: θ(t) from it (``"plane"``)."""
    from d2f.flow.camera import Camera

    T = 30
    P, V, a, o, theta = _door(T=T, axis=(0.0, -1.0, 0.0), origin=(0.55, 0.0, 0.05), final_deg=75.0, lost_after=14,
                              noise=0.002, seed=3)
    eye, target = np.array([0.05, -0.5, 0.6]), np.array([0.6, 0.0, 0.12])
    z = (target - eye) / np.linalg.norm(target - eye)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T_rc = np.eye(4)
    T_rc[:3, :3], T_rc[:3, 3] = np.c_[x, y, z], eye
    cam = Camera(160, 120, np.array([[140.0, 0, 80.0], [0, 140.0, 60.0], [0, 0, 1]]), T_rc)
    depth = _door_depth_video(theta, a, o, cam)
    # the flow's points lie on the front face (the panel of `_door`); from frame 8 on only those near the
    # free edge stay tracked (as the oven's handle region): the rigid fits turn poorly about a line
    # along them, and the fitted hinge line is centimetres off
    u = np.cross(a, [0.0, 0.0, 1.0])
    u /= np.linalg.norm(u)
    h = (P[0] - o) @ np.cross(u, a)
    V[8:, h < 0.17] = False
    P[~V] = np.nan
    art = fit_articulation(P, V, np.ones(P.shape[1], bool), depth_video=depth, camera=cam)
    assert art.kind == "revolute"
    assert "plane" in art.q_source, art.q_source
    assert abs(art.q_final - theta[-1]) < np.radians(1.5), np.degrees([art.q_final, theta[-1]])
    moving = theta > np.radians(1.0)
    assert np.median(np.abs(art.q - theta)[moving]) < np.radians(1.5)


def test_the_axis_bench_compares_the_joint_value_from_frame_0():
    """bench/articulation_axis.py's θ(t)/d(t) error: the model's q is relative to frame 0, and so the
    dream's is taken. The drawer's dreams start partly open (5-10 cm): a drawer opened exactly as the
    dream, from 7 cm, has no error (against the absolute value it had 7 cm, the bench's 6.8 cm median)."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "bench" / "articulation_axis.py"
    spec = importlib.util.spec_from_file_location("articulation_axis_bench", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    rng = np.random.default_rng(4)
    T, n = 30, 80
    d = np.array([-1.0, 0.05, 0.0])
    d /= np.linalg.norm(d)
    tau = np.linspace(0, 1, T)
    dream = 0.07 + 0.18 * tau ** 3 * (10 - 15 * tau + 6 * tau ** 2)  # the dream's joint value, from 7 cm open
    p0 = rng.uniform([0.4, -0.1, 0.05], [0.5, 0.1, 0.15], (n, 3))
    P = p0[None] + (dream - dream[0])[:, None, None] * d + 0.0015 * rng.standard_normal((T, n, 3))
    art = fit_articulation(P, np.ones((T, n), bool), np.ones(n, bool))
    assert art.kind == "prismatic" and abs(art.q[0]) < 1e-12
    err, final_err = bench.q_errors(art.q, art.q_final, dream)
    assert err < 0.003 and final_err < 0.003, (err, final_err)
    # a revolute dream starting closed is compared as before
    assert bench.q_errors(np.array([0.0, 0.5, 1.0]), 1.0, np.array([0.0, 0.5, 1.2])) == pytest.approx((0.1, 0.2))
