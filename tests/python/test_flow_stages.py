"""Each stage of d2f.flow alone: inputs, sampling, tracking, depth alignment, lifting, filters, ObjectFlow."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from d2f.flow import filter as flt
from d2f.flow import synthetic
from d2f.flow.camera import Camera
from d2f.flow.depth import align_scale_shift
from d2f.flow.inputs import make_inputs, read_video, write_video
from d2f.flow.lift import lift_tracks, sample_depth
from d2f.flow.localize import GivenMask, PointsGrabCut
from d2f.flow.objectflow import ObjectFlow
from d2f.flow.pipeline import FlowOptions, FlowStages, extract_flow
from d2f.flow.sample import default_num_points, sample_queries
from d2f.flow.track import LucasKanade


@pytest.fixture(scope="module")
def cam():
    return synthetic.default_camera(80, 60)


# --- depth alignment -------------------------------------------------------------------------------
def test_scale_and_shift_recovered_within_1_percent_with_20_percent_holes():
    rng = np.random.default_rng(0)
    H, W = 120, 160
    yy, xx = np.mgrid[0:H, 0:W]
    rel = 0.3 + 0.5 * np.sin(xx / 17.0) * np.cos(yy / 23.0) + 0.2 * yy / H  # relative depth, not metric
    s_true, b_true = 1.7, 0.35
    d0 = (s_true * rel + b_true + rng.normal(0, 0.002, rel.shape)).astype(np.float32)
    holes = rng.random(rel.shape) < 0.2
    d0[holes] = 0.0  # 20 % holes: invalid, must not enter the fit
    rel_obs = rel.copy()
    rel_obs[rng.random(rel.shape) < 0.02] = np.nan  # the model's own holes
    al = align_scale_shift(rel_obs, d0)
    assert abs(al.scale - s_true) / s_true < 0.01 and abs(al.shift - b_true) / b_true < 0.01, al
    assert al.residual_m < 0.005 and al.num_pixels < 0.81 * H * W
    # a fit that let the holes in would be far off: prove the test can fail
    naive = np.polyfit(rel.ravel(), d0.ravel(), 1)
    assert abs(naive[0] - s_true) / s_true > 0.05


def test_alignment_is_robust_to_outliers_and_works_in_disparity():
    rng = np.random.default_rng(1)
    z = rng.uniform(0.4, 1.5, (60, 80))
    disp_rel = 1.0 / z * 0.5 - 0.1  # relative inverse depth: 1/z = 2 (d + 0.1) → s = 2, b = 0.2
    d0 = z.astype(np.float32)
    d0[rng.random(z.shape) < 0.1] *= 3.0  # 10 % gross outliers
    al = align_scale_shift(disp_rel, d0, space="disparity")
    assert abs(al.scale - 2.0) < 0.02 and abs(al.shift - 0.2) < 0.01
    np.testing.assert_allclose(al.apply(disp_rel), z, rtol=0.01)


def test_alignment_refuses_too_few_pixels():
    with pytest.raises(ValueError, match="valid in both"):
        align_scale_shift(np.ones((10, 10)), np.zeros((10, 10), np.float32))


# --- movable-part filter -----------------------------------------------------------------------------
def test_movable_filter_keeps_the_door_and_drops_the_frame():
    # a door swinging 60° open about its hinge between two static frame posts, 16 frames at 640×480
    scene = synthetic.door_scene(seed=2)
    inputs = make_inputs(scene.frames, scene.rgb0, scene.depth0, scene.camera, depth_video=scene.depth_video)
    from d2f.flow.depth import ProvidedDepth

    flow = extract_flow(inputs, FlowStages(GivenMask(scene.mask0()), depth=ProvidedDepth(inputs.depth_video)),
                        FlowOptions(n=150, movable_only=True, outlier_min_m=None))
    gt, _, qid = scene.ground_truth(flow.query_px)
    true_motion = flt.mean_motion_px(scene.camera.project(scene.camera.robot_to_cam(gt)), np.ones(gt.shape[:2], bool))
    door, frame = qid == 2, qid == 1
    assert door.sum() > 40 and frame.sum() > 40
    # points near the hinge truly move < 1 px/frame: the paper's heuristic calls them static
    fast = door & (true_motion >= 1.5)
    assert fast.sum() > 0.6 * door.sum()
    assert flow.movable[fast].mean() >= 0.95, f"fast door points kept: {flow.movable[fast].mean():.2f}"
    assert flow.movable[door].mean() >= 0.8, f"door points kept: {flow.movable[door].mean():.2f}"
    assert flow.movable[frame].mean() <= 0.08, f"frame points kept: {flow.movable[frame].mean():.2f}"
    assert not flow.visible[:, ~flow.movable].any()  # movable_only hides the static frame


def test_movable_threshold_is_the_papers_one_px_per_frame():
    T = 11
    tracks = np.zeros((T, 3, 2))
    tracks[:, 0, 0] = np.arange(T) * 1.05  # moves 1.05 px/frame
    tracks[:, 1, 0] = np.arange(T) * 0.95  # 0.95 px/frame
    tracks[:, 2] = np.random.default_rng(0).normal(0, 0.2, (T, 2))  # jitter only
    vis = np.ones((T, 3), bool)
    assert flt.movable_tracks(tracks, vis).tolist() == [True, False, False]


def test_part_masks_invalidate_points_outside_the_part():
    T, H, W = 3, 10, 10
    tracks = np.array([[[2, 2], [7, 7]]] * T, float)
    masks = np.zeros((T, H, W), bool)
    masks[:, :5, :5] = True
    masks[2] = False
    out = flt.apply_part_masks(tracks, np.ones((T, 2), bool), masks)
    assert out.tolist() == [[True, False], [True, False], [False, False]]


def test_outlier_rejection_drops_a_point_that_jumps_off_the_object():
    rng = np.random.default_rng(0)
    n, T = 50, 5
    p0 = rng.uniform(-0.05, 0.05, (n, 3))
    pts = np.stack([p0 + [0.01 * t, 0, 0] for t in range(T)])
    pts[3, 7] += [0, 0, 0.3]  # lifted onto the background in frame 3
    out = flt.reject_outliers_3d(pts, np.ones((T, n), bool))
    assert not out[3, 7] and out.sum() == T * n - 1


def test_a_point_that_jumps_off_its_surface_stays_hidden():
    T, n = 6, 20
    pts = np.zeros((T, n, 3))
    pts[:, :, 0] = np.arange(T)[:, None] * 0.005 + np.linspace(0, 0.1, n)[None]  # 5 mm/frame
    pts[3:, 4, 2] += 0.25  # point 4 slides onto the background at frame 3 and stays there
    vis = np.ones((T, n), bool)
    vis[1, 9] = False  # a gap is not a jump
    out = flt.reject_jumps(pts, vis)
    assert out[:3, 4].all() and not out[3:, 4].any()
    assert out[:, 9].tolist() == [True, False, True, True, True, True] and out.sum() == T * n - 4


def test_temporal_smoothing_averages_visible_frames_only():
    pts = np.zeros((5, 1, 3))
    pts[:, 0, 0] = [0, 1, 2, 100, 4]
    vis = np.array([[True], [True], [True], [False], [True]])
    sm = flt.smooth_temporal(pts, vis, 3)
    assert sm[1, 0, 0] == pytest.approx(1.0) and np.isnan(sm[3, 0, 0]) and sm[4, 0, 0] == pytest.approx(4.0)


# --- sampling ----------------------------------------------------------------------------------------
def test_sampling_keeps_valid_depth_inside_the_eroded_mask_and_is_seeded(cam):
    mask = np.zeros((60, 80), bool)
    mask[10:50, 10:70] = True
    depth = np.full((60, 80), 0.8, np.float32)
    depth[:, 40:] = 0.0  # half the object has no depth
    q = sample_queries(mask, depth, cam, 30, seed=1, erode_px=3)
    assert q.shape == (30, 2)
    u, v = q[:, 0].astype(int), q[:, 1].astype(int)
    assert (depth[v, u] > 0).all() and (u >= 13).all() and (v >= 13).all() and (v <= 46).all()
    np.testing.assert_array_equal(q, sample_queries(mask, depth, cam, 30, seed=1, erode_px=3))
    assert default_num_points(int(mask.sum())) == 24 and default_num_points(10**6) == 1024
    assert len(sample_queries(mask, np.full((60, 80), 0.8, np.float32), cam, seed=0)) == 24


def test_farthest_point_sampling_spreads_points():
    mask = np.ones((60, 80), bool)
    depth = np.full((60, 80), 1.0, np.float32)
    q = sample_queries(mask, depth, synthetic.default_camera(80, 60), 4, seed=0, erode_px=0)
    d = np.linalg.norm(q[:, None] - q[None], axis=2)
    assert d[d > 0].min() > 30  # four points, spread towards the corners


# --- tracking -----------------------------------------------------------------------------------------
def test_lk_follows_a_subpixel_translation_and_loses_occluded_points():
    tex = synthetic.texture(256, 0)
    frames = []
    for t in range(12):
        img = cv2.warpAffine(tex, np.float32([[1, 0, -60 + 1.3 * t], [0, 1, -60 + 0.4 * t]]), (120, 100))
        if t >= 6:
            img[:, 80:] = 128  # a flat occluder covers the right side from frame 6
        frames.append(img)
    frames = np.stack(frames)
    q = np.array([[30.0, 40.0], [50.0, 60.0], [75.0, 50.0]])
    tracks, vis = LucasKanade().track(frames, q)
    assert tracks.shape == (12, 3, 2) and vis.shape == (12, 3)
    np.testing.assert_allclose(tracks[-1, :2], q[:2] + [1.3 * 11, 0.4 * 11], atol=0.15)
    assert vis[:, :2].all()
    assert vis[:5, 2].all() and not vis[7:, 2].any()  # under the occluder: lost, and stays lost


# --- lifting ---------------------------------------------------------------------------------------------
def test_lift_reads_depth_and_refuses_discontinuities(cam):
    depth = np.full((60, 80), 0.5, np.float32)
    depth[:, 40:] = 1.0  # a step: 0.5 m → 1.0 m at u = 40
    depth[5, 5] = 0.0
    uv = np.array([[20.0, 30.0], [39.6, 30.0], [5.0, 5.0], [60.25, 10.5]])
    z, ok = sample_depth(depth, uv)
    assert ok.tolist() == [True, False, False, True] and z[0] == pytest.approx(0.5) and z[3] == pytest.approx(1.0)
    pts, vis = lift_tracks(uv[None], np.ones((1, 4), bool), depth[None], cam)
    p_cam = cam.robot_to_cam(pts[0, 0])
    np.testing.assert_allclose(cam.project(p_cam), uv[0], atol=1e-9)
    assert p_cam[2] == pytest.approx(0.5) and vis[0].tolist() == [True, False, False, True]


# --- inputs ------------------------------------------------------------------------------------------------
def test_a_video_of_another_size_is_resized_and_a_camera_scaled(cam):
    frames = np.zeros((3, 120, 160, 3), np.uint8)
    inp = make_inputs(frames, np.zeros((60, 80, 3), np.uint8), np.ones((60, 80), np.float32), cam)
    assert inp.frames.shape == (3, 60, 80, 3) and any("resized" in n for n in inp.notes)
    big = cam.scaled(160, 120)
    np.testing.assert_allclose(big.K[0, 0], 2 * cam.K[0, 0])
    inp = make_inputs(frames, None, np.ones((120, 160), np.float32), cam)
    assert inp.camera.width == 160 and np.allclose(inp.camera.K, big.K)
    # the pixel centre convention: a 3D point projects to the same place in both images
    p = np.array([0.01, -0.02, 0.7])
    np.testing.assert_allclose((cam.project(p) + 0.5) * 2 - 0.5, big.project(p), atol=1e-9)


def test_video_file_round_trip_is_rgb(tmp_path):
    frames = np.zeros((4, 32, 48, 3), np.uint8)
    frames[..., 0] = 200  # red
    write_video(tmp_path / "v.mp4", frames, 5)
    back, fps = read_video(tmp_path / "v.mp4")
    assert back.shape == frames.shape and fps == pytest.approx(5)
    assert back[..., 0].mean() > 150 and back[..., 2].mean() < 50
    for i, f in enumerate(frames[:2]):
        cv2.imwrite(str(tmp_path / f"f{i:03d}.png"), cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
    folder, _ = read_video(tmp_path)
    assert folder.shape == (2, 32, 48, 3) and folder[..., 0].mean() == 200


def test_points_prompt_grows_into_the_object():
    scene = synthetic.box_scene(num_frames=2)
    ys, xs = np.nonzero(scene.mask0())
    c = [float(xs.mean()), float(ys.mean())]
    m = PointsGrabCut([c]).localize(scene.rgb0)
    iou = (m & scene.mask0()).sum() / (m | scene.mask0()).sum()
    assert iou > 0.6, iou


# --- ObjectFlow --------------------------------------------------------------------------------------------
def _tiny_flow(cam, T=4, n=5):
    rng = np.random.default_rng(0)
    vis = rng.random((T, n)) > 0.2
    pts = rng.normal(size=(T, n, 3))
    pts[~vis] = np.nan
    return ObjectFlow(pts, vis, rng.uniform(0, 60, (T, n, 2)), vis, rng.uniform(0, 60, (n, 2)),
                      np.ones((cam.height, cam.width), bool), np.arange(n) % 2 == 0, cam, 12.0,
                      thumb=rng.normal(size=(T, 3)), thumb_2d=rng.normal(size=(T, 2)),
                      provenance={"seed": 3, "backends": {"track": "lucas-kanade"}})


def test_objectflow_round_trip(tmp_path, cam):
    f = _tiny_flow(cam)
    f.save(tmp_path / "f.npz")
    g = ObjectFlow.load(tmp_path / "f.npz")
    for k in ("points", "visible", "tracks_2d", "track_visible", "query_px", "mask", "movable", "thumb", "thumb_2d"):
        np.testing.assert_array_equal(getattr(f, k), getattr(g, k))
    assert g.fps == 12.0 and g.provenance == f.provenance and np.array_equal(g.camera.K, cam.K)
    assert [p.name for p in tmp_path.iterdir()] == ["f.npz"]  # no temp file left behind


def test_objectflow_checks_version_and_shapes(tmp_path, cam):
    f = _tiny_flow(cam)
    f.save(tmp_path / "f.npz")
    z = dict(np.load(tmp_path / "f.npz"))
    meta = json.loads(str(z["meta"]))
    meta["version"] = 99
    z["meta"] = np.array(json.dumps(meta))
    np.savez(tmp_path / "v99.npz", **z)
    with pytest.raises(ValueError, match="version 99"):
        ObjectFlow.load(tmp_path / "v99.npz")
    z["meta"] = np.array(json.dumps({**meta, "version": 1}))
    z["visible"] = z["visible"][:, :3]
    np.savez(tmp_path / "bad.npz", **z)
    with pytest.raises(ValueError, match=r"expected visible with shape \(4, 5\)"):
        ObjectFlow.load(tmp_path / "bad.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="not a d2f flow file"):
        ObjectFlow.load(tmp_path / "junk.npz")


def test_a_failed_save_leaves_nothing(tmp_path, cam):
    f = _tiny_flow(cam)
    f.provenance["bad"] = object()  # not JSON: the save fails
    with pytest.raises(TypeError):
        f.save(tmp_path / "f.npz")
    assert list(tmp_path.iterdir()) == []


def test_camera_json_round_trip(tmp_path, cam):
    cam.save(tmp_path / "cam.json")
    back = Camera.load(tmp_path / "cam.json")
    assert back.width == 80 and np.array_equal(back.T_robot_cam, cam.T_robot_cam)
    assert set(json.loads((tmp_path / "cam.json").read_text())) == {"width", "height", "K", "T_robot_cam"}


def test_thumb_lifted_from_depth_video_or_from_the_nearest_flow_point(cam):
    from d2f.flow.pipeline import lift_thumb

    T = 3
    thumb_2d = np.array([[20.0, 30.0], [np.nan, np.nan], [40.0, 30.0]])
    depth = np.full((T, 60, 80), 0.6, np.float32)
    out = lift_thumb(thumb_2d, depth, np.zeros((T, 1, 2)), np.zeros((T, 1), bool), np.zeros((T, 1, 3)), cam)
    assert np.isnan(out[1]).all()
    assert cam.robot_to_cam(out[0])[2] == pytest.approx(0.6) and np.allclose(cam.project(cam.robot_to_cam(out[2])), [40, 30])
    # rigid mode: no depth video; the depth of the nearest visible flow point within 40 px
    p = cam.cam_to_robot(cam.backproject(np.array([45.0, 30.0]), 0.8))
    out = lift_thumb(thumb_2d, None, np.array([[[45.0, 30.0]]] * T), np.ones((T, 1), bool), np.array([[p]] * T), cam)
    assert cam.robot_to_cam(out[2])[2] == pytest.approx(0.8) and np.allclose(cam.project(cam.robot_to_cam(out[2])), [40, 30])
