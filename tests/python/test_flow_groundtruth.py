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


def test_relative_depth_video_aligned_to_d0(box):
    """A depth video known only up to scale and shift (as a video-depth model gives): aligned on frame 0
    to D0 (paper Sec. III-B), the flow is as accurate as with metric depth."""
    rel = np.where(box.depth_video > 0, (box.depth_video - 0.2) / 2.5, 0).astype(np.float32)
    inputs = make_inputs(box.frames, box.rgb0, box.depth0, box.camera, depth_video=rel)
    flow = extract_flow(inputs, FlowStages(GivenMask(box.mask0()), depth=ProvidedDepth(rel, align=True)), FlowOptions(n=200))
    al = flow.provenance["backends"]["depth"]["alignment"]
    assert al["scale"] == pytest.approx(2.5, rel=1e-3) and al["shift"] == pytest.approx(0.2, abs=1e-3)
    median_err, recall, _ = _score(box, flow)
    assert median_err <= 0.01 and recall >= 0.80
    # without the alignment the same video is 2.5 times too near: far off
    bad = extract_flow(inputs, FlowStages(GivenMask(box.mask0()), depth=ProvidedDepth(rel)), FlowOptions(n=200))
    assert _score(box, bad)[0] > 0.1


def test_rigid_mode_per_part_moves_the_door_and_keeps_the_frame():
    scene = synthetic.door_scene(seed=1)
    inputs = make_inputs(scene.frames, scene.rgb0, scene.depth0, scene.camera)
    parts = scene.render.ids[0]  # a label image on I0: 1 = frame, 2 = door
    flow = extract_flow(inputs, FlowStages(GivenMask(scene.mask0()), parts=parts), FlowOptions(n=120, seed=0))
    gt, _, qid = scene.ground_truth(flow.query_px)
    err = np.linalg.norm(flow.points - gt, axis=2)
    for part in (1, 2):
        sel = flow.visible & (qid == part)[None, :]
        assert sel.any() and np.median(err[sel]) <= 0.01, f"part {part}: {1000 * np.median(err[sel]):.1f} mm"
    moved = np.linalg.norm(flow.points[-1] - flow.points[0], axis=1)
    vis_end = flow.visible[-1]
    assert np.all(moved[vis_end & (qid == 1)] < 0.005) and np.median(moved[vis_end & (qid == 2)]) > 0.05
    with pytest.raises(ValueError, match="label image or 120 labels"):
        extract_flow(inputs, FlowStages(GivenMask(scene.mask0()), parts=np.zeros(7, int)), FlowOptions(n=120, seed=0))
