"""``d2f flow`` on a real generated clip (issue 13): the fixture's video with the plain pinhole K and the
flat-plane D0 the issue prescribes where no depth was published, the object given as the box around the
hand annotation's queries. The offline default (the real-video tracker) writes the flow and its health
verdict; on this clean clip the verdict is usable and the flow lifts the object's points. Skipped
without ../shared."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from d2f import cli
from d2f.flow.camera import Camera
from d2f.flow.objectflow import ObjectFlow
from d2f.flow.tapvid import Annotation

FIXTURES = Path(__file__).resolve().parents[2].parent / "shared" / "fixtures" / "real_videos"
DATA = Path(__file__).resolve().parents[1] / "data" / "real_videos"


def test_flow_command_on_a_real_clip(tmp_path, capsys):
    clip = "recycle_can"
    video = FIXTURES / clip / "generated.mp4"
    if not video.is_file():
        pytest.skip(f"{FIXTURES} is absent (../shared/fixtures/real_videos): real-clip CLI check skipped")
    ann = Annotation.load(DATA / f"{clip}.json")
    W, H = ann.size
    # a plain pinhole (60° horizontal field of view) looking down at a table 1 m away
    f = 0.5 * W / np.tan(np.radians(30.0))
    Camera(W, H, np.array([[f, 0, W / 2], [0, f, H / 2], [0, 0, 1.0]]), np.eye(4)).save(tmp_path / "cam.json")
    np.save(tmp_path / "depth.npy", np.ones((H, W), np.float32))
    lo, hi = ann.queries.min(axis=0) - 10, ann.queries.max(axis=0) + 10
    out = tmp_path / "flow.npz"
    code = cli.main(["flow", "--video", str(video), "--depth", str(tmp_path / "depth.npy"), "--camera",
                     str(tmp_path / "cam.json"), "--box", *(f"{x:.0f}" for x in (*lo, *hi)), "-n", "150",
                     "--out", str(out), "--no-overlay", "--quiet"])
    assert code == 0, capsys.readouterr().err
    flow = ObjectFlow.load(out)
    health = json.loads((tmp_path / "flow.health.json").read_text())
    assert flow.provenance["backends"]["track"] == "d2f-motion"
    assert health == flow.provenance["health"] and health["usable"] is True, health
    assert set(health["checks"]) == {"camera_motion", "morphing", "hallucination", "track_survival", "motion", "joint_axis"}
    assert health["checks"]["camera_motion"]["severity"] == "ok" and health["checks"]["motion"]["severity"] == "ok"
    # the can rests for its first 50 frames: its lifted points stay on the table plane, 1 m away
    T = flow.points.shape[0]
    assert T == ann.num_frames and flow.visible[:40].mean() > 0.8
    z = flow.points[:40][flow.visible[:40]][:, 2]
    assert np.allclose(z, 1.0, atol=0.02)
    # and it ends inside the bin: no point of it visible at the last frame
    assert flow.track_visible[-1].sum() <= 0.02 * flow.track_visible.shape[1]
