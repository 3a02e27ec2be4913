"""``d2f flow`` end to end on files: a synthetic textured box, offline defaults."""

from __future__ import annotations

import cv2
import json

import numpy as np
import pytest

from d2f import cli
from d2f.flow import synthetic
from d2f.flow.inputs import write_video
from d2f.flow.objectflow import ObjectFlow


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("flowcli")
    s = synthetic.box_scene(num_frames=16, seed=1)
    (d / "frames").mkdir()
    for i, f in enumerate(s.frames):
        cv2.imwrite(str(d / "frames" / f"{i:04d}.png"), cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
    write_video(d / "video.mp4", s.frames, 10)
    cv2.imwrite(str(d / "rgb.png"), cv2.cvtColor(s.rgb0, cv2.COLOR_RGB2BGR))
    np.save(d / "depth.npy", s.depth0)
    cv2.imwrite(str(d / "depth.png"), np.round(s.depth0 * 1000).astype(np.uint16))  # 16-bit mm
    np.save(d / "depth_video.npy", s.depth_video)
    cv2.imwrite(str(d / "mask.png"), s.mask0().astype(np.uint8) * 255)
    s.camera.save(d / "cam.json")
    return d, s


def test_flow_command_with_a_depth_video(files, capsys):
    d, s = files
    out = d / "out" / "flow.npz"
    code = cli.main(["flow", "--video", str(d / "frames"), "--rgb", str(d / "rgb.png"), "--depth", str(d / "depth.npy"),
                     "--camera", str(d / "cam.json"), "--object", "box", "--box", *map(str, s.box0()),
                     "--depth-video", str(d / "depth_video.npy"), "-n", "64", "--hand", "--out", str(out), "--quiet"])
    assert code == 0, capsys.readouterr().err
    text = capsys.readouterr().out
    assert "16 frames × 64 points" in text and "track" in text
    flow = ObjectFlow.load(out)
    assert flow.points.shape == (16, 64, 3) and flow.provenance["backends"]["depth"]["backend"] == "provided"
    assert flow.provenance["backends"]["localize"] == "box-grabcut" and flow.provenance["seed"] == 0
    assert flow.thumb_2d.shape == (16, 2) and np.isnan(flow.thumb_2d).all()  # no hand in this video
    assert flow.provenance["hand"]["frames_with_hand"] == 0 and "mediapipe" in flow.provenance["versions"]
    gt, gv, _ = s.ground_truth(flow.query_px)
    assert np.median(np.linalg.norm(flow.points - gt, axis=2)[flow.visible]) < 0.01
    assert (d / "out" / "flow_tracks.mp4").stat().st_size > 1000
    health = json.loads((d / "out" / "flow.health.json").read_text())  # issue 13: the verdict beside the flow
    assert set(health["checks"]) == {"camera_motion", "morphing", "hallucination", "track_survival", "motion", "joint_axis"}
    assert health == flow.provenance["health"] and health["checks"]["camera_motion"]["severity"] == "ok"
    png = cv2.imread(str(d / "out" / "flow_3d.png"))
    assert png is not None and png.shape[0] > 100


def test_flow_command_rigid_mode_from_an_mp4_and_a_png_depth(files, capsys):
    d, s = files
    out = d / "rigid.npz"
    code = cli.main(["flow", "--video", str(d / "video.mp4"), "--depth", str(d / "depth.png"), "--camera", str(d / "cam.json"),
                     "--mask", str(d / "mask.png"), "-n", "64", "--out", str(out), "--quiet", "--no-overlay"])
    assert code == 0, capsys.readouterr().err
    flow = ObjectFlow.load(out)
    assert flow.provenance["backends"]["depth"]["backend"] == "rigid-pnp" and flow.fps == pytest.approx(10)
    gt, _, _ = s.ground_truth(flow.query_px)
    # through H.264, mm depth, 16 frames and 64 points: rigid mode is less exact here than in the 48-frame
    # ground-truth test (test_flow_groundtruth.py); this checks the command, not the accuracy
    assert np.median(np.linalg.norm(flow.points - gt, axis=2)[flow.visible]) < 0.025
    assert not (d / "rigid_tracks.mp4").exists()


def test_flow_command_without_a_prompt_or_models_says_what_is_missing(files, capsys, monkeypatch):
    d, _ = files
    monkeypatch.delenv("D2F_MODELS_DIR", raising=False)
    code = cli.main(["flow", "--video", str(d / "frames"), "--depth", str(d / "depth.npy"), "--camera", str(d / "cam.json"),
                     "--object", "box", "--out", str(d / "x.npz")])
    err = capsys.readouterr().err
    assert code == 2 and "--models-dir" in err and "grounding-dino" in err
    assert not (d / "x.npz").exists()


def test_flow_command_with_part_masks(files, capsys):
    d, s = files
    masks = np.ones(s.frames.shape[:3], bool)
    masks[8:] = False  # the part leaves its mask from frame 8: every point is invalid there
    np.save(d / "parts.npy", masks)
    out = d / "parts.npz"
    code = cli.main(["flow", "--video", str(d / "frames"), "--depth", str(d / "depth.npy"), "--camera", str(d / "cam.json"),
                     "--mask", str(d / "mask.png"), "--part-masks", str(d / "parts.npy"), "-n", "32", "--out", str(out),
                     "--quiet", "--no-overlay"])
    assert code == 0, capsys.readouterr().err
    flow = ObjectFlow.load(out)
    assert flow.visible[:8].any() and not flow.visible[8:].any()
    np.save(d / "bad_parts.npy", masks[:3])
    assert cli.main(["flow", "--video", str(d / "frames"), "--depth", str(d / "depth.npy"), "--camera", str(d / "cam.json"),
                     "--mask", str(d / "mask.png"), "--part-masks", str(d / "bad_parts.npy"), "--out", str(out)]) == 2
    assert "expected --part-masks of shape (16, 240, 320)" in capsys.readouterr().err
