"""Ground truth from the simulator's renders (d2f.sim, Bullet): the T-block of Push-T moved along a known
path, and the toaster oven of Open Oven opening its door. The flow front end sees only the RGB(-D)
frames; the truth comes from the poses the test sets."""

from __future__ import annotations

import numpy as np
import pytest

sim = pytest.importorskip("d2f.sim", reason="the simulator module d2f.sim is not built")

from d2f.flow import filter as flt  # noqa: E402
from d2f.flow.camera import Camera  # noqa: E402
from d2f.flow.depth import ProvidedDepth  # noqa: E402
from d2f.flow.inputs import make_inputs  # noqa: E402
from d2f.flow.localize import GivenMask  # noqa: E402
from d2f.flow.pipeline import FlowOptions, FlowStages, extract_flow  # noqa: E402


def _camera(world, name="front") -> Camera:
    c = world.camera(name)
    return Camera(c.width, c.height, c.K, c.T_robot_cam)


def _truth(cam, poses, query_px, depth0):
    """Points that move rigidly with ``poses`` (T×4×4, robot frame), from their D0 positions."""
    qi = np.round(query_px).astype(int)
    p0 = cam.cam_to_robot(cam.backproject(query_px, depth0[qi[:, 1], qi[:, 0]]))
    local = np.linalg.solve(poses[0], np.c_[p0, np.ones(len(p0))].T)
    return np.einsum("tij,jn->tni", poses, local)[..., :3]


def _truly_visible(cam, gt, seg, depth, label):
    T, n = gt.shape[:2]
    pc = cam.robot_to_cam(gt)
    uv = np.round(cam.project(pc)).astype(int)
    vis = np.zeros((T, n), bool)
    for t in range(T):
        for i in range(n):
            u, v = uv[t, i]
            if 1 <= u < cam.width - 1 and 1 <= v < cam.height - 1:
                s, d = seg[t, v - 1:v + 2, u - 1:u + 2], depth[t, v - 1:v + 2, u - 1:u + 2]
                vis[t, i] = bool(np.any((s == label) & (np.abs(d - pc[t, i, 2]) < 0.005 + 0.01 * pc[t, i, 2])))
    return vis


@pytest.fixture(scope="module")
def tblock():
    world = sim.World.from_scene("push_t", seed=3)
    label = world.segmentation_id("tblock")
    P0 = np.array(world.body_pose("tblock"))
    T = 48
    poses, frames, depth, seg = [], [], [], []
    for t in range(T):
        a = t / (T - 1)
        c, s = np.cos(np.radians(45) * a), np.sin(np.radians(45) * a)
        P = P0.copy()
        P[:3, :3] = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ P0[:3, :3]  # turns 45° about z
        P[:3, 3] = P0[:3, 3] + a * np.array([-0.10, 0.08, 0.0])                  # slides 12.8 cm
        world.set_body_pose("tblock", P)
        view = world.render("front")
        poses.append(P), frames.append(view.rgb), depth.append(view.depth), seg.append(view.seg)
    return _camera(world), np.stack(poses), np.stack(frames), np.stack(depth), np.stack(seg), label


@pytest.mark.parametrize("mode", ["provided-depth", "rigid"])
def test_tblock_flow_matches_the_simulated_motion(tblock, mode):
    cam, poses, frames, depth, seg, label = tblock
    inputs = make_inputs(frames, frames[0], depth[0], cam, depth_video=depth if mode != "rigid" else None)
    stages = FlowStages(GivenMask(seg[0] == label), depth=ProvidedDepth(depth) if mode != "rigid" else "rigid")
    flow = extract_flow(inputs, stages, FlowOptions(n=200, seed=0))
    gt = _truth(cam, poses, flow.query_px, depth[0])
    gt_vis = _truly_visible(cam, gt, seg, depth, label)
    err = np.linalg.norm(flow.points - gt, axis=2)[flow.visible]
    recall = (flow.visible & gt_vis).sum() / gt_vis.sum()
    assert np.median(err) <= 0.01, f"{mode}: median 3D error {1000 * np.median(err):.1f} mm"
    assert recall >= 0.80, f"{mode}: {100 * recall:.1f}% of the truly visible points marked visible"
    assert (flow.visible & ~gt_vis).sum() <= 0.05 * flow.visible.sum()


def test_oven_door_is_movable_and_its_base_is_not():
    world = sim.World.from_scene("open_oven", seed=0)
    world.set_visible("robot", False)  # the paper's videos show no robot
    door, base = world.segmentation_id("oven/door"), world.segmentation_id("oven/base")
    T = 24
    frames, depth, seg, links = [], [], [], []
    for t in range(T):
        world.set_joint_positions("oven", np.array([1.0 * t / (T - 1)]))  # the door opens 57°
        view = world.render("front")
        frames.append(view.rgb), depth.append(view.depth), seg.append(view.seg)
        links.append(np.array(world.link_pose("oven", "door")))
    frames, depth, seg, links = map(np.stack, (frames, depth, seg, links))
    cam = _camera(world)
    inputs = make_inputs(frames, frames[0], depth[0], cam, depth_video=depth)
    flow = extract_flow(inputs, FlowStages(GivenMask(np.isin(seg[0], [door, base])), depth=ProvidedDepth(depth)),
                        FlowOptions(n=200, seed=0, movable_only=True))
    qi = np.round(flow.query_px).astype(int)
    part = seg[0][qi[:, 1], qi[:, 0]]
    on_door, on_base = part == door, part == base
    assert on_door.sum() > 30 and on_base.sum() > 30
    truth = _truth(cam, links, flow.query_px, depth[0])
    motion = flt.mean_motion_px(cam.project(cam.robot_to_cam(truth)), np.ones(truth.shape[:2], bool))
    # near the hinge the door truly moves < 1 px/frame (static by the paper's rule); and a track the
    # tracker loses at once has no motion to judge: the rule is checked on tracks followed ≥ 3 frames
    tracked = flow.track_visible.sum(axis=0) >= 3
    fast = on_door & (motion >= 1.5) & tracked
    assert fast.sum() > 0.5 * on_door.sum()
    assert flow.movable[fast].mean() >= 0.9, f"fast door points kept: {flow.movable[fast].mean():.2f}"
    assert flow.movable[on_door].mean() >= 0.6, f"door points kept: {flow.movable[on_door].mean():.2f}"
    assert flow.movable[on_base].mean() <= 0.05, f"oven base points kept: {flow.movable[on_base].mean():.2f}"
    assert not flow.visible[:, on_base & ~flow.movable].any()
