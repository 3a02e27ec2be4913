"""The real-video tracker (d2f.flow.motion.MotionTracker, issue 13) on videos whose truth is known by
construction: a textured object sliding and turning over a textured table, a bar passing over it (the
points under the bar must be occluded while it is there and found again after, where the object is),
the object leaving the image (its points must be occluded, not left on the table), a panning camera
(the background homography), the synthetic box of the flow ground-truth test (as accurate as LK), and
one real generated clip against the hand-made annotation (skipped without ../shared)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from d2f.flow.motion import MotionTracker
from d2f.flow.track import LucasKanade

H, W = 240, 320


def _texture(h, w, seed, colour):
    rng = np.random.default_rng(seed)
    g = cv2.GaussianBlur(rng.uniform(0, 255, (h, w)).astype(np.float32), (0, 0), 1.5)
    g = cv2.normalize(g, None, 0, 1, cv2.NORM_MINMAX)
    return np.clip(np.asarray(colour, np.float32)[None, None] * (0.45 + 0.55 * g[..., None]), 0, 255).astype(np.uint8)


BG = _texture(H, W, 0, (120, 130, 140))      # grey-blue table
OBJ = _texture(80, 80, 1, (230, 90, 40))     # an orange object


def _render(centre, angle_deg, bar_x=None, shift=(0.0, 0.0)):
    """The object (80×80 px) at ``centre`` turned by ``angle_deg`` over the table shifted by ``shift``
    (a camera pan moves both); a vertical dark bar of width 30 at ``bar_x`` in front of everything."""
    M = cv2.getRotationMatrix2D((40.0, 40.0), angle_deg, 1.0)
    M[:, 2] += np.asarray(centre) + np.asarray(shift) - 40.0
    img = cv2.warpAffine(BG, np.float32([[1, 0, shift[0]], [0, 1, shift[1]]]), (W, H), borderMode=cv2.BORDER_REFLECT)
    obj = cv2.warpAffine(OBJ, M, (W, H))
    m = cv2.warpAffine(np.ones((80, 80), np.uint8), M, (W, H)) > 0
    img[m] = obj[m]
    if bar_x is not None:
        x0, x1 = int(max(0, bar_x - 15)), int(min(W, bar_x + 15))
        img[:, x0:x1] = (40, 40, 45)
    return img, M


def _truth(Ms, local):
    """Positions (T, n, 2) of object points given in the object's own 80×80 frame."""
    return np.stack([local @ M[:, :2].T + M[:, 2] for M in Ms])


def _video(path_fn, T):
    frames, Ms = zip(*(path_fn(t) for t in range(T)))
    return np.stack(frames), list(Ms)


LOCAL = np.array([[x, y] for x in (16.0, 32.0, 48.0, 64.0) for y in (16.0, 32.0, 48.0, 64.0)])


def test_follows_a_sliding_turning_object_within_a_pixel():
    T = 40
    frames, Ms = _video(lambda t: _render((100 + 2.0 * t, 110 + 0.5 * t), 0.8 * t), T)
    gt = _truth(Ms, LOCAL)
    tracks, vis = MotionTracker().track(frames, gt[0])
    assert vis.all(), f"{(~vis).sum()} of {vis.size} point-frames lost on an unoccluded object"
    err = np.linalg.norm(tracks - gt, axis=2)
    assert np.median(err) < 0.5 and err.max() < 2.0, f"median {np.median(err):.2f} px, max {err.max():.2f} px"


def test_points_under_a_passing_bar_are_occluded_then_found_again():
    # the object rests; a bar sweeps across it from left to right (frames 10-40)
    T = 56
    frames, Ms = _video(lambda t: _render((150, 120), 0.0, bar_x=(60 + 8 * (t - 10)) if 10 <= t <= 40 else None), T)
    gt = _truth(Ms, LOCAL)
    tr = MotionTracker()
    tracks, vis = tr.track(frames, gt[0])
    covered = np.zeros_like(vis)
    for t in range(10, 41):
        bx = 60 + 8 * (t - 10)
        covered[t] = np.abs(gt[t, :, 0] - bx) <= 15
    assert covered.sum() > 40
    # hidden while the bar is over them (a frame's slack at its edges)
    inner = covered & np.roll(covered, 1, axis=0) & np.roll(covered, -1, axis=0)
    assert not (vis & inner).any(), f"{(vis & inner).sum()} point-frames visible under the bar"
    # found again at the end, where the object is
    assert vis[-1].mean() >= 0.9, f"only {vis[-1].sum()} of {vis.shape[1]} points found again"
    err = np.linalg.norm(tracks[-1] - gt[-1], axis=1)
    assert np.all(err[vis[-1]] < 1.5), f"re-found points off by up to {err[vis[-1]].max():.1f} px"
    assert max(tr.diagnostics["counts"]["reacquired"]) > 0


def test_an_object_that_leaves_the_image_is_occluded_not_left_behind():
    T = 50
    frames, Ms = _video(lambda t: _render((160 + 9.0 * t, 120), 0.0), T)  # out on the right by frame ~25
    gt = _truth(Ms, LOCAL)
    tracks, vis = MotionTracker().track(frames, gt[0])
    inside = (gt[..., 0] >= 0) & (gt[..., 0] <= W - 1)
    assert not (vis & ~inside).any(), "points reported visible after the object left the image"
    seen_inside = vis[inside].mean()
    assert seen_inside > 0.8, f"only {100 * seen_inside:.0f} % of the in-view point-frames visible"
    lk_tracks, lk_vis = LucasKanade().track(frames, gt[0])
    assert not (lk_vis & ~inside).any()


def test_background_homography_measures_a_camera_pan():
    T = 30
    frames, _ = _video(lambda t: _render((150, 120), 0.0, shift=(1.5 * t, -0.5 * t)), T)
    tr = MotionTracker()
    tr.track(frames, np.array([[150.0, 120.0], [140.0, 110.0], [160.0, 130.0]]))
    Hs = tr.diagnostics["camera_homographies"]
    assert Hs.shape == (T, 3, 3)
    np.testing.assert_allclose(Hs[-1][:2, 2], [1.5 * (T - 1), -0.5 * (T - 1)], atol=1.5)
    np.testing.assert_allclose(Hs[-1][:2, :2], np.eye(2), atol=0.02)


BIG = _texture(120, 160, 5, (230, 90, 40))  # an object that fills the middle of the view (an oven)


@pytest.mark.parametrize("colour", [(200, 160, 120), (90, 170, 90)], ids=["skin", "green"])
def test_something_sweeping_through_the_background_is_not_the_camera(colour):
    # a still camera; a big object leaves only the image's edges as background, and a tall patch
    # sweeps into one of them and stays (a dreamed hand reaching for an oven): it carries most of the
    # background grid with it. A skin-coloured one is left out of the grid; any other is undone by
    # the frame-0 anchor (the still camera explains the textured background better than the chain)
    T, thing = 30, _texture(240, 120, 2, colour)
    frames = []
    for t in range(T):
        img = BG.copy()
        img[60:180, 80:240] = BIG
        x = min(-120 + 12 * t, 0)  # in from the left, 12 px per frame, then at rest
        if x + 120 > 0:
            img[:, 0:x + 120] = thing[:, -x:]
        frames.append(img)
    frames = np.stack(frames)
    q = np.array([[u, v] for u in (90.0, 130.0, 170.0, 210.0, 230.0) for v in (70.0, 110.0, 150.0, 170.0)])
    tr = MotionTracker()
    tracks, vis = tr.track(frames, q)
    Hc = tr.diagnostics["camera_homographies"]
    corners = np.array([[0, 0, 1], [W, 0, 1], [0, H, 1], [W, H, 1]], float)
    moved = corners @ Hc[-1].T
    drift = np.abs(moved[:, :2] / moved[:, 2:3] - corners[:, :2]).max()
    assert drift < 1.0, f"the still camera moved {drift:.1f} px by frame {T - 1}"
    from d2f.flow.health import assess

    mask0 = np.zeros((H, W), bool)
    mask0[60:180, 80:240] = True
    rep = assess(frames, tracks, vis, mask0, camera_homographies=Hc)
    assert rep.checks["camera_motion"].severity == "ok", rep.checks["camera_motion"].reason


def test_mask_gives_the_support_points():
    frames, Ms = _video(lambda t: _render((120 + t, 120), 0.0), 6)
    mask = np.zeros((H, W), bool)
    mask[85:155, 85:155] = True
    tr = MotionTracker(support=200)
    tracks, vis = tr.track(frames, np.array([[120.0, 120.0]]), mask=mask)
    assert 100 <= tr.diagnostics["num_support"] <= 300
    assert vis.all() and np.allclose(tracks[-1, 0], [125.0, 120.0], atol=0.5)
    with pytest.raises(ValueError, match="mask"):
        tr.track(frames, np.array([[120.0, 120.0]]), mask=np.ones((10, 10), bool))


def test_no_query_to_follow():
    frames, _ = _video(lambda t: _render((150, 120), 0.0), 3)
    for q in (np.zeros((0, 2)), np.array([[-5.0, 3.0], [np.inf, 1.0]])):
        tracks, vis = MotionTracker().track(frames, q)
        assert tracks.shape == (3, len(q), 2) and not vis.any() and np.isnan(tracks).all()


def test_queries_outside_the_image_never_start():
    frames, _ = _video(lambda t: _render((150, 120), 0.0), 4)
    tracks, vis = MotionTracker().track(frames, np.array([[150.0, 120.0], [-5.0, 10.0], [np.nan, 3.0]]))
    assert vis[:, 0].all() and not vis[:, 1:].any() and np.isnan(tracks[:, 1:]).all()


@pytest.mark.parametrize("kw", [{"preset": "slow"}, {"long_side": 8}, {"patch": 4}, {"fb_px": 0.0},
                                {"neighbours": 2}, {"flow": "farneback"}, {"consistency_px": float("nan")}])
def test_bad_parameters_are_refused(kw):
    with pytest.raises(ValueError):
        MotionTracker(**kw)


def test_bad_frames_are_refused():
    with pytest.raises(ValueError, match="uint8"):
        MotionTracker().track(np.zeros((3, 10, 10, 3), np.float32), np.zeros((1, 2)))


def test_as_accurate_as_lk_on_the_synthetic_box():
    # the flow ground-truth scene (a textured box sliding and turning 45°, 48 frames), provided depth
    from d2f.flow import synthetic
    from d2f.flow.depth import ProvidedDepth
    from d2f.flow.inputs import make_inputs
    from d2f.flow.localize import GivenMask
    from d2f.flow.pipeline import FlowOptions, FlowStages, extract_flow

    box = synthetic.box_scene(num_frames=48, seed=0)
    inputs = make_inputs(box.frames, box.rgb0, box.depth0, box.camera, depth_video=box.depth_video)
    res = {}
    for name, tracker in (("lk", LucasKanade()), ("motion", MotionTracker())):
        flow = extract_flow(inputs, FlowStages(GivenMask(box.mask0()), tracker=tracker, depth=ProvidedDepth(inputs.depth_video)),
                            FlowOptions(n=200, seed=0))
        gt, gt_vis, _ = box.ground_truth(flow.query_px)
        err = np.linalg.norm(flow.points - gt, axis=2)
        v = flow.visible
        res[name] = (float(np.median(err[v])), float((v & gt_vis).sum() / gt_vis.sum()), float((v & ~gt_vis).sum() / v.sum()))
    (e_lk, r_lk, _), (e, r, fv) = res["lk"], res["motion"]
    assert e <= max(1.15 * e_lk, 0.0025), res
    assert r >= r_lk - 0.03 and fv <= 0.02, res


FIXTURES = Path(__file__).resolve().parents[2].parent / "shared" / "fixtures" / "real_videos"
DATA = Path(__file__).resolve().parents[1] / "data" / "real_videos"


def test_on_a_real_generated_clip_better_than_lk_and_nothing_left_behind():
    clip = "recycle_can"
    if not (FIXTURES / clip / "generated.mp4").is_file():
        pytest.skip(f"{FIXTURES} is absent (../shared/fixtures/real_videos): real-video check skipped")
    from d2f.flow.inputs import read_video
    from d2f.flow.tapvid import Annotation, survival, tapvid_metrics

    ann = Annotation.load(DATA / f"{clip}.json")
    frames, _ = read_video(FIXTURES / ann.video)
    tracks, vis = MotionTracker().track(frames, ann.queries)
    lk_tracks, lk_vis = LucasKanade().track(frames, ann.queries)
    m, m_lk = tapvid_metrics(tracks, vis, ann), tapvid_metrics(lk_tracks, lk_vis, ann)
    # positions better than LK's; occlusion a floor below LK's (which drops points early and so calls
    # the hidden ones right)
    assert m["delta_avg"] >= m_lk["delta_avg"] and m["occlusion_accuracy"] >= 0.8, (m, m_lk)
    # the can ends inside the bin: none of its points may be left visible on the background
    s = survival(tracks, vis, ann)
    assert s["gt_visible_last"] == 0 and s["num_visible_last"] == 0, s


def test_real_clips_keep_what_stays_in_view_and_leave_nothing_on_the_background():
    """Issue 13's end-of-clip measure where it can be met (see tapvid's module): the drawer keeps half
    of what the annotation still sees at its last frame, every visible point inside the drawer's
    outline; on the Sora microwave the door's dense points (its inner face turns to the cavity as it
    shuts) are not brought back on the counter or the wall: what is visible at the end is on the door."""
    if not (FIXTURES / "open_drawer" / "generated.mp4").is_file():
        pytest.skip(f"{FIXTURES} is absent (../shared/fixtures/real_videos): real-video check skipped")
    import cv2

    from d2f.flow.inputs import read_video
    from d2f.flow.tapvid import Annotation, survival

    ann = Annotation.load(DATA / "open_drawer.json")
    frames, _ = read_video(FIXTURES / ann.video)
    s = survival(*MotionTracker().track(frames, ann.queries), ann, radius_px=16.0)
    assert s["kept"] >= 0.5 and s["in_object"] >= 0.9 and s["on_object"] >= 0.9, s
    ann = Annotation.load(DATA / "close_microwave_sora.json")
    frames, _ = read_video(FIXTURES / ann.video)
    mask = np.zeros(frames.shape[1:3], np.uint8)
    cv2.fillConvexPoly(mask, cv2.convexHull(ann.queries.astype(np.float32)).astype(np.int32), 1)
    v, u = np.nonzero(mask)
    pick = np.random.default_rng(0).choice(len(u), 200, replace=False)
    tracks, vis = MotionTracker().track(frames, np.stack([u[pick], v[pick]], axis=1).astype(float), mask=mask.astype(bool))
    poly = ann.object_polygon_last.astype(np.float32).reshape(-1, 1, 2)
    end = np.nonzero(vis[-1])[0]
    inside = [cv2.pointPolygonTest(poly, (float(tracks[-1, i, 0]), float(tracks[-1, i, 1])), False) >= 0 for i in end]
    assert vis[0].sum() == 200 and len(end) <= 40 and all(inside), (len(end), sum(inside))


def test_the_same_video_tracks_the_same():
    frames, Ms = _video(lambda t: _render((150, 120), 0.0, bar_x=(60 + 8 * (t - 4)) if 4 <= t <= 30 else None), 36)
    q = _truth(Ms, LOCAL)[0]
    tr = MotionTracker(max_search=3)  # few searches per frame: the turn order matters
    a, va = tr.track(frames, q)
    b, vb = tr.track(frames, q)
    np.testing.assert_array_equal(va, vb)
    np.testing.assert_array_equal(np.nan_to_num(a), np.nan_to_num(b))
