"""Ground truth (issue 5 acceptance): a textured box moving and rotating over 48 frames with known 3D
motion, rendered with a pinhole camera. The default pipeline (LK + provided depth) and rigid mode (LK +
PnP, no depth video) must reach median 3D error ≤ 1 cm on visible points and mark ≥ 80 % of the truly
visible points visible."""

from __future__ import annotations

import numpy as np
import pytest

from d2f.flow import synthetic
from d2f.flow.depth import ProvidedDepth
from d2f.flow.inputs import make_inputs
from d2f.flow.localize import BoxGrabCut, GivenMask
from d2f.flow.pipeline import FlowOptions, FlowStages, extract_flow


@pytest.fixture(scope="module")
def box():
    return synthetic.box_scene(num_frames=48, seed=0)


def _score(scene, flow):
    gt, gt_vis, _ = scene.ground_truth(flow.query_px)
    err = np.linalg.norm(flow.points - gt, axis=2)
    v = flow.visible
    assert v.any()
    median_err = float(np.median(err[v]))
    recall = float((v & gt_vis).sum() / gt_vis.sum())
    false_visible = float((v & ~gt_vis).sum() / v.sum())
    return median_err, recall, false_visible


def test_scene_is_what_the_test_claims(box):
    # 48 frames, the object really moves and turns 45°, and a face turns away: its points become hidden
    assert box.frames.shape == (48, 240, 320, 3) and box.frames.dtype == np.uint8
    P = box.quads[1].poses
    assert np.linalg.norm(P[-1, :3, 3] - P[0, :3, 3]) > 0.1
    angle = np.degrees(np.arccos((np.trace(P[-1, :3, :3] @ P[0, :3, :3].T) - 1) / 2))
    assert 40 < angle < 50
    q = np.argwhere(box.mask0())[::40][:, ::-1].astype(float)
    _, vis, _ = box.ground_truth(q)
    assert vis[0].all() and 0.5 < vis[-1].mean() < 0.9


@pytest.mark.parametrize("mode", ["provided-depth", "rigid"])
def test_accuracy_on_a_moving_rotating_box(box, mode):
    inputs = make_inputs(box.frames, box.rgb0, box.depth0, box.camera, depth_video=box.depth_video if mode != "rigid" else None)
    depth = ProvidedDepth(inputs.depth_video) if mode != "rigid" else "rigid"
    flow = extract_flow(inputs, FlowStages(GivenMask(box.mask0()), depth=depth), FlowOptions(n=200, seed=0))
    median_err, recall, false_visible = _score(box, flow)
    assert flow.points.shape == (48, 200, 3) and flow.visible.shape == (48, 200)
    assert median_err <= 0.01, f"{mode}: median 3D error {1000 * median_err:.1f} mm"
    assert recall >= 0.80, f"{mode}: {100 * recall:.1f}% of the truly visible points marked visible"
    assert false_visible <= 0.05, f"{mode}: {100 * false_visible:.1f}% of visible points are truly hidden"
    assert np.isnan(flow.points[~flow.visible]).all()


def test_box_prompt_with_grabcut_gives_the_same_accuracy(box):
    inputs = make_inputs(box.frames, box.rgb0, box.depth0, box.camera)
    flow = extract_flow(inputs, FlowStages(BoxGrabCut(box.box0())), FlowOptions(n=150))
    iou = (flow.mask & box.mask0()).sum() / (flow.mask | box.mask0()).sum()
    assert iou > 0.85, f"GrabCut mask IoU {iou:.2f}"
    median_err, recall, _ = _score(box, flow)
    assert median_err <= 0.01 and recall >= 0.80


def test_same_seed_same_flow_other_seed_other_queries(box):
    inputs = make_inputs(box.frames[:6], box.rgb0, box.depth0, box.camera)
    run = lambda seed: extract_flow(inputs, FlowStages(GivenMask(box.mask0())), FlowOptions(n=50, seed=seed))
    a, b, c = run(3), run(3), run(4)
    np.testing.assert_array_equal(a.query_px, b.query_px)
    np.testing.assert_array_equal(np.nan_to_num(a.points), np.nan_to_num(b.points))
    assert not np.array_equal(a.query_px, c.query_px)
