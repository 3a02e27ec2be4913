"""``d2f scene render``: the files it writes and what they contain."""

from __future__ import annotations

import json

import numpy as np

import d2f.sim as sim
from d2f.cli import main
from d2f.sim._png import read_png


def test_scene_list(capsys):
    assert main(["scene", "list"]) == 0
    assert "push_t" in capsys.readouterr().out.split()


def test_scene_render_writes_rgb_depth_seg_and_camera(tmp_path):
    out = tmp_path / "view"
    assert main(["scene", "render", "push_t", "--seed", "3", "--out", str(out)]) == 0
    meta = json.loads((out / "camera.json").read_text())
    assert {"width", "height", "K", "T_robot_cam"} <= set(meta)
    rgb = read_png(out / "rgb.png")
    depth = np.load(out / "depth.npy")
    depth_mm = read_png(out / "depth_mm.png")
    seg = read_png(out / "seg.png")
    assert rgb.shape == (meta["height"], meta["width"], 3) and rgb.dtype == np.uint8
    assert depth.shape == (meta["height"], meta["width"]) and depth.dtype == np.float32
    assert depth_mm.dtype == np.uint16 and np.abs(depth_mm / 1000.0 - depth).max() <= 0.0005 + 1e-6
    # The same as rendering in Python.
    w = sim.World.from_scene("push_t", seed=3)
    view = w.render(meta["camera"])
    np.testing.assert_array_equal(rgb, view.rgb)
    np.testing.assert_array_equal(depth, view.depth)
    np.testing.assert_array_equal(seg, view.seg)
    np.testing.assert_allclose(np.array(meta["K"]), w.camera(meta["camera"]).K)
    assert meta["segmentation"][str(w.segmentation_id("tblock"))] == "tblock"


def test_scene_render_bad_scene_is_an_error(tmp_path, capsys):
    assert main(["scene", "render", "no_such_scene", "--out", str(tmp_path)]) == 2
    assert "no_such_scene" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())
