"""3D object flow from a video, offline: a synthetic textured box moves and turns in front of a wall;
a box prompt (refined with GrabCut) localises it, Lucas–Kanade tracks it, and rigid mode (PnP from the
2D tracks and D0, no depth video) lifts the tracks to 3D in the robot frame (paper Sec. III-B)."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from d2f import flow
from d2f.flow import synthetic

scene = synthetic.box_scene(num_frames=24, seed=0)  # frames, D0 and the camera, with ground truth
inputs = flow.make_inputs(scene.frames, scene.rgb0, scene.depth0, scene.camera, instruction="move the box",
                          object_name="box")
stages = flow.FlowStages(localizer=flow.BoxGrabCut(scene.box0()), tracker=flow.LucasKanade(), depth="rigid")
result = flow.extract_flow(inputs, stages, flow.FlowOptions(n=100, seed=0))

truth, _, _ = scene.ground_truth(result.query_px)
error = np.linalg.norm(result.points - truth, axis=2)[result.visible]
print(f"{result.num_frames} frames × {result.num_points} points, {100 * result.visible.mean():.0f}% visible")
print(f"median 3D error {1000 * np.median(error):.1f} mm; stages [s]:",
      {k: round(v, 3) for k, v in result.provenance["timings_s"].items()})
c0, c1 = (result.visible_points(t).mean(axis=0) for t in (0, -1))
print(f"object centre moved {100 * np.linalg.norm(c1 - c0):.1f} cm in the robot frame")

with tempfile.TemporaryDirectory() as d:
    path = Path(d) / "flow.npz"
    result.save(path)
    back = flow.ObjectFlow.load(path)
    assert np.array_equal(back.visible, result.visible)
assert np.median(error) < 0.01
