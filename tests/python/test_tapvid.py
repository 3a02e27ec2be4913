"""d2f.flow.tapvid (TAP-Vid metrics, survival, the annotation schema) and d2f.flow.dis.ChainedDIS."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest

from d2f.flow import tapvid
from d2f.flow.dis import ChainedDIS

DATA = Path(__file__).resolve().parents[1] / "data" / "real_videos"
REAL_VIDEOS = Path(__file__).resolve().parents[2].parent / "shared" / "fixtures" / "real_videos"
ANNOTATIONS = sorted(DATA.glob("*.json"))


def _annotation(T=5, n=4, frames=(0, 2, 4), W=100, H=50) -> tapvid.Annotation:
    """n points at (10 + 10 i, 20) moving +1 px in u per frame, all visible."""
    q = [[10.0 + 10 * i, 20.0] for i in range(n)]
    d = {"format": tapvid.FORMAT, "version": 1, "clip": "synthetic", "video": "synthetic/generated.mp4", "size": [W, H],
         "num_frames": T, "frames": list(frames), "object": "a bar", "object_in_view_at_end": True, "leaves_view": False,
         "method": "constructed", "accuracy_px": 0.1,
         "points": [{"id": i, "where": "", "query": q[i], "track": [[q[i][0] + t, q[i][1]] for t in frames]} for i in range(n)]}
    return tapvid.Annotation.from_dict(d)


def _perfect(ann: tapvid.Annotation) -> tuple[np.ndarray, np.ndarray]:
    T, n = ann.num_frames, ann.num_points
    t = np.arange(T)[:, None]
    tracks = np.stack([ann.queries[None, :, 0] + t, np.broadcast_to(ann.queries[None, :, 1], (T, n))], axis=2)
    return tracks, np.ones((T, n), bool)


def test_perfect_tracks_score_one():
    ann = _annotation()
    tr, vis = _perfect(ann)
    for res in (None, (256, 256)):
        m = tapvid.tapvid_metrics(tr, vis, ann, resolution=res)
        assert m["delta_avg"] == 1.0 and m["average_jaccard"] == 1.0 and m["occlusion_accuracy"] == 1.0
        assert m["num_evaluated"] == 2 * 4 and m["num_gt_visible"] == 8  # frame 0 is not evaluated
    assert tapvid.tapvid_metrics(tr, vis, ann, resolution=None)["resolution"] == "native 100x50"
    assert tapvid.tapvid_metrics(tr, vis, ann)["resolution"] == "256x256"
    s = tapvid.survival(tr, vis, ann)
    assert s["survival"] == 1.0 and s["on_object"] == 1.0 and s["num_visible_last"] == 4


def test_known_offset_gives_known_delta():
    ann = _annotation()
    tr, vis = _perfect(ann)
    tr = tr + np.array([3.0, 0.0])  # 3 px off in u everywhere after the query frame
    tr[0] = ann.queries
    m = tapvid.tapvid_metrics(tr, vis, ann, resolution=None)
    # within x means d < x: 3 px passes 4, 8, 16, fails 1, 2
    assert m["delta"] == {1: 0.0, 2: 0.0, 4: 1.0, 8: 1.0, 16: 1.0}
    assert m["delta_avg"] == pytest.approx(0.6)
    # every prediction visible: at 1 and 2 px each is a false positive and a miss, J = 0 / (8 + 8)
    assert m["jaccard"][1] == 0.0 and m["jaccard"][4] == 1.0
    assert m["average_jaccard"] == pytest.approx(0.6)
    # at 256x256 the 3 px in u of a 100 px wide image are 7.68 px: passes 8 and 16 only
    m = tapvid.tapvid_metrics(tr, vis, ann, resolution=(256, 256))
    assert m["delta"] == {1: 0.0, 2: 0.0, 4: 0.0, 8: 1.0, 16: 1.0}
    assert m["delta_avg"] == pytest.approx(0.4)
    # survival: 3 px is within the default 8 px radius, not within 2
    assert tapvid.survival(tr, vis, ann)["on_object"] == 1.0
    assert tapvid.survival(tr, vis, ann, radius_px=2.0)["on_object"] == 0.0


def test_occlusion_flips():
    ann = _annotation()
    tr, vis = _perfect(ann)
    vis[4, 0] = False   # a truly visible point called occluded at the last frame (a miss)
    m = tapvid.tapvid_metrics(tr, vis, ann, resolution=None)
    assert m["occlusion_accuracy"] == pytest.approx(7 / 8)
    assert m["delta_avg"] == 1.0  # δ ignores the predicted visibility
    assert m["average_jaccard"] == pytest.approx(7 / 8)  # TP 7 / (GT-visible 8 + FP 0)
    s = tapvid.survival(tr, vis, ann)
    assert s["survival"] == pytest.approx(3 / 4) and s["on_object"] == 1.0

    # the truth says point 1 is occluded at frame 2, the tracker calls it visible there (a false positive)
    d = ann.to_dict()
    d["points"][1]["track"][1] = None
    ann2 = tapvid.Annotation.from_dict(d)
    tr, vis = _perfect(ann2)
    m = tapvid.tapvid_metrics(tr, vis, ann2, resolution=None)
    assert m["num_gt_visible"] == 7 and m["delta_avg"] == 1.0
    assert m["occlusion_accuracy"] == pytest.approx(7 / 8)
    assert m["average_jaccard"] == pytest.approx(7 / 8)  # TP 7 / (7 + FP 1)


def test_visible_where_the_truth_is_occluded_is_not_on_object():
    d = _annotation().to_dict()
    d["points"][2]["track"][-1] = None  # out of view at the end
    ann = tapvid.Annotation.from_dict(d)
    tr, vis = _perfect(ann)
    s = tapvid.survival(tr, vis, ann)
    assert s["survival"] == 1.0 and s["num_on_object"] == 3 and s["on_object"] == pytest.approx(3 / 4)
    assert s["gt_visible_last"] == 3


def test_kept_counts_only_what_the_truth_sees_and_in_object_reads_the_outline():
    d = _annotation().to_dict()
    d["points"][2]["track"][-1] = None  # self-occluded at the end: a right tracker hides it
    d["object_polygon_last"] = [[0.0, 10.0], [30.0, 10.0], [30.0, 30.0], [0.0, 30.0]]  # around points 0 and 1
    ann = tapvid.Annotation.from_dict(d)
    tr, vis = _perfect(ann)
    vis[-1, 2] = False
    vis[-1, 3] = False  # point 3 lost at the end
    s = tapvid.survival(tr, vis, ann)
    assert s["gt_visible_last"] == 3 and s["num_kept"] == 2 and s["kept"] == pytest.approx(2 / 3)
    assert s["survival"] == pytest.approx(2 / 4)  # the strict share counts the hidden point 2 against it
    assert s["num_in_object"] == 2 and s["in_object"] == 1.0
    tr[-1, 1] = (60.0, 20.0)  # point 1 left on the background, outside the outline
    s = tapvid.survival(tr, vis, ann)
    assert s["num_in_object"] == 1 and s["in_object"] == pytest.approx(1 / 2)
    assert np.isnan(tapvid.survival(*_perfect(_annotation()), _annotation())["in_object"])  # no outline
    assert tapvid.Annotation.from_dict(ann.to_dict()).object_polygon_last.tolist() == d["object_polygon_last"]
    bad = copy.deepcopy(d); bad["object_polygon_last"] = [[0.0, 10.0], [30.0, 10.0]]
    with pytest.raises(ValueError, match="object_polygon_last as at least 3"):
        tapvid.Annotation.from_dict(bad)


def test_lost_points_and_empty_denominators():
    ann = _annotation()
    tr, vis = _perfect(ann)
    tr[1:, 0] = np.nan  # point 0 lost after frame 0: no position is a wrong position
    vis[1:, 0] = False
    m = tapvid.tapvid_metrics(tr, vis, ann, resolution=None)
    assert m["delta_avg"] == pytest.approx(3 / 4)
    assert tapvid.survival(tr, vis, ann)["survival"] == pytest.approx(3 / 4)
    # nothing visible in the truth after frame 0: δ and AJ undefined (NaN), occlusion accuracy defined
    d = ann.to_dict()
    for p in d["points"]:
        p["track"][1] = p["track"][2] = None
    ann0 = tapvid.Annotation.from_dict(d)
    m = tapvid.tapvid_metrics(tr, np.zeros_like(vis), ann0, resolution=None)
    assert np.isnan(m["delta_avg"]) and np.isnan(m["average_jaccard"]) and m["occlusion_accuracy"] == 1.0
    s = tapvid.survival(tr, np.zeros_like(vis), ann0)
    assert s["survival"] == 0.0 and np.isnan(s["on_object"])


def test_bad_input_is_a_value_error():
    ann = _annotation()
    tr, vis = _perfect(ann)
    with pytest.raises(ValueError, match="expected tracks over the clip's 5 frames"):
        tapvid.tapvid_metrics(tr[:3], vis[:3], ann)
    with pytest.raises(ValueError, match="expected tracks of the annotation's 4 points"):
        tapvid.tapvid_metrics(tr[:, :2], vis[:, :2], ann)
    with pytest.raises(ValueError, match="as bool"):
        tapvid.tapvid_metrics(tr, vis.astype(int), ann)
    d = ann.to_dict()
    bad = copy.deepcopy(d); bad["frames"] = [0, 2]
    with pytest.raises(ValueError, match="from 0 to the last frame 4"):
        tapvid.Annotation.from_dict(bad)
    bad = copy.deepcopy(d); bad["points"][0]["track"][0] = [11.0, 20.0]
    with pytest.raises(ValueError, match="must equal its query"):
        tapvid.Annotation.from_dict(bad)
    bad = copy.deepcopy(d); bad["points"][1]["track"][2] = [500.0, 20.0]
    with pytest.raises(ValueError, match="inside the 100x50 image"):
        tapvid.Annotation.from_dict(bad)
    bad = copy.deepcopy(d); del bad["accuracy_px"]
    with pytest.raises(ValueError, match="missing field 'accuracy_px'"):
        tapvid.Annotation.from_dict(bad)


@pytest.mark.parametrize("path", ANNOTATIONS, ids=[p.stem for p in ANNOTATIONS])
def test_annotation_files_follow_the_schema(path):
    raw = json.loads(path.read_text())
    ann = tapvid.Annotation.load(path)
    assert ann.clip == path.stem and ann.video == f"{path.stem}/generated.mp4"
    assert ann.num_points >= 10, "TAP-Vid style: at least 10 points on the object"
    assert len(ann.frames) >= 8 and ann.frames[-1] == ann.num_frames - 1
    assert ann.size == (1280, 720)
    assert raw["method"] and raw["object"] and ann.accuracy_px > 0
    if ann.object_in_view_at_end and ann.identifiable_at_end:
        assert ann.visible[-1].any(), "the object is said to be in view at the end but no point is"
    if not ann.identifiable_at_end:  # only for an object in view whose frame-0 points cannot be placed
        assert ann.object_in_view_at_end and not ann.visible[-1].any() and "identif" in ann.notes
    assert tapvid.Annotation.from_dict(ann.to_dict()).to_dict() == ann.to_dict()


def test_annotations_exist():
    assert len(ANNOTATIONS) >= 3, f"expected the real-video annotations in {DATA}"


@pytest.mark.parametrize("path", ANNOTATIONS, ids=[p.stem for p in ANNOTATIONS])
def test_annotation_matches_its_video(path):
    ann = tapvid.Annotation.load(path)
    video = REAL_VIDEOS / ann.video
    if not video.is_file():
        pytest.skip(f"../shared is absent ({video}): the annotation's video is not here")
    import av

    with av.open(str(video)) as box:
        s = box.streams.video[0]
        assert (s.width, s.height) == ann.size
        assert s.frames == ann.num_frames


def test_chained_dis_follows_a_translation_and_loses_points_leaving():
    rng = np.random.default_rng(0)
    tex = (rng.random((90, 130)) * 255).astype(np.uint8)
    import cv2

    tex = cv2.GaussianBlur(tex, (0, 0), 1.5)
    T, H, W = 6, 60, 80
    frames = np.stack([np.repeat(tex[10:10 + H, 20 - 3 * t:20 - 3 * t + W, None], 3, axis=2) for t in range(T)])
    q = np.array([[30.0, 30.0], [45.0, 25.0], [76.0, 30.0]])  # the last one leaves the image at t = 2
    tr, vis = ChainedDIS(long_side=0).track(frames, q)
    assert tr.shape == (T, 3, 2) and vis.shape == (T, 3) and vis.dtype == bool
    np.testing.assert_allclose(tr[:, :2, 0], q[None, :2, 0] + 3 * np.arange(T)[:, None], atol=0.5)
    assert not vis[-1, 2] and np.isnan(tr[-1, 2]).all()
    assert not vis[vis[:, 2].argmin():, 2].any()  # lost stays lost
    assert ChainedDIS().params() == {"long_side": 640, "fb_threshold": 2.0, "preset": "medium"}
    with pytest.raises(ValueError, match="preset"):
        ChainedDIS(preset="slow")
    with pytest.raises(ValueError, match="T×H×W×3 uint8"):
        ChainedDIS().track(frames.astype(np.float32), q)
