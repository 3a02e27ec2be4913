"""Bad input to d2f.flow is a clear error (issue 5): empty mask, all-invalid depth, a one-frame video,
mismatched sizes, NaN in K or the extrinsics, a corrupt video file — and nothing half-written."""

from __future__ import annotations

import numpy as np
import pytest

from d2f import cli
from d2f.flow import synthetic
from d2f.flow.camera import Camera
from d2f.flow.inputs import make_inputs, read_video
from d2f.flow.localize import BoxGrabCut, GivenMask
from d2f.flow.pipeline import FlowStages, extract_flow


@pytest.fixture(scope="module")
def scene():
    return synthetic.box_scene(num_frames=4, width=96, height=72)


def test_empty_mask(scene):
    inputs = make_inputs(scene.frames, scene.rgb0, scene.depth0, scene.camera)
    with pytest.raises(ValueError, match="given mask is empty"):
        extract_flow(inputs, FlowStages(GivenMask(np.zeros((72, 96), bool))))


def test_mask_of_the_wrong_size(scene):
    inputs = make_inputs(scene.frames, scene.rgb0, scene.depth0, scene.camera)
    with pytest.raises(ValueError, match=r"expected the given mask of I0's size 72x96 \(H×W\), got \(70, 96\)"):
        extract_flow(inputs, FlowStages(GivenMask(np.ones((70, 96), bool))))


def test_all_invalid_depth(scene):
    for bad in (np.zeros((72, 96), np.float32), np.full((72, 96), np.nan, np.float32), -np.ones((72, 96), np.float32)):
        with pytest.raises(ValueError, match="D0 has no valid pixel"):
            make_inputs(scene.frames, scene.rgb0, bad, scene.camera)


def test_no_valid_depth_on_the_object(scene):
    d0 = scene.depth0.copy()
    d0[scene.mask0()] = 0.0
    inputs = make_inputs(scene.frames, scene.rgb0, d0, scene.camera)
    with pytest.raises(ValueError, match="no pixel of the object mask .* has valid depth"):
        extract_flow(inputs, FlowStages(GivenMask(scene.mask0())))


def test_one_frame_video(scene):
    with pytest.raises(ValueError, match="at least 2 frames.*got 1"):
        make_inputs(scene.frames[:1], scene.rgb0, scene.depth0, scene.camera)


def test_mismatched_sizes(scene):
    with pytest.raises(ValueError, match=r"expected D0 of I0's size 72x96 \(H×W\), got 60x96"):
        make_inputs(scene.frames, scene.rgb0, scene.depth0[:60], scene.camera)
    with pytest.raises(ValueError, match="sizes do not match: the video is 96x96"):
        make_inputs(np.zeros((3, 96, 96, 3), np.uint8), scene.rgb0, scene.depth0, scene.camera)
    with pytest.raises(ValueError, match="sizes do not match: the camera calibration is 100x100"):
        make_inputs(scene.frames, scene.rgb0, scene.depth0, Camera(100, 100, scene.camera.K, scene.camera.T_robot_cam))
    with pytest.raises(ValueError, match="expected a depth video of 4 frames"):
        make_inputs(scene.frames, scene.rgb0, scene.depth0, scene.camera, depth_video=np.ones((3, 72, 96), np.float32))


def test_nan_in_K_or_extrinsics(scene):
    K = scene.camera.K.copy()
    K[0, 2] = np.nan
    with pytest.raises(ValueError, match="expected K with finite entries"):
        Camera(96, 72, K, scene.camera.T_robot_cam)
    T = scene.camera.T_robot_cam.copy()
    T[1, 3] = np.inf
    with pytest.raises(ValueError, match="expected T_robot_cam with finite entries"):
        Camera(96, 72, scene.camera.K, T)
    bad = scene.camera.to_dict()
    bad["T_robot_cam"][0][0] = 2.0  # not a rotation
    with pytest.raises(ValueError, match="rigid transform"):
        make_inputs(scene.frames, scene.rgb0, scene.depth0, bad)
    with pytest.raises(ValueError, match="lacks K"):
        Camera.from_dict({"width": 96, "height": 72, "T_robot_cam": np.eye(4).tolist()})


def test_corrupt_video_file(tmp_path):
    bad = tmp_path / "corrupt.mp4"
    bad.write_bytes(b"\x00\x00\x00\x18ftypmp42" + bytes(range(256)) * 8)
    with pytest.raises(ValueError, match="cannot decode video"):
        read_video(bad)
    with pytest.raises(FileNotFoundError, match="video not found"):
        read_video(tmp_path / "missing.mp4")
    with pytest.raises(ValueError, match="T×H×W×3"):
        read_video(np.zeros((4, 5, 6), np.uint8))
    with pytest.raises(ValueError, match="uint8"):
        read_video(np.zeros((4, 5, 6, 3), np.float32))


def test_box_outside_the_image(scene):
    with pytest.raises(ValueError, match="covers no part"):
        BoxGrabCut([200, 200, 300, 300]).localize(scene.rgb0)
    with pytest.raises(ValueError, match="4 numbers"):
        BoxGrabCut([1, 2, 3])


def test_cli_reports_a_message_and_writes_nothing(tmp_path, scene, capsys):
    np.save(tmp_path / "video.npy", scene.frames[:1])
    np.save(tmp_path / "d0.npy", scene.depth0)
    scene.camera.save(tmp_path / "cam.json")
    out = tmp_path / "flow.npz"
    code = cli.main(["flow", "--video", str(tmp_path / "video.npy"), "--depth", str(tmp_path / "d0.npy"),
                     "--camera", str(tmp_path / "cam.json"), "--box", "10", "10", "50", "50", "--out", str(out)])
    assert code == 2 and "at least 2 frames" in capsys.readouterr().err
    assert not out.exists() and not any(p.name.startswith(".flow") for p in tmp_path.iterdir())
