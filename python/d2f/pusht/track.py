"""Tracking the T's points through a push (the ``tracked`` observation mode; paper appendix "Push-T
Planning Details": "While the T-block is being pushed, Dream2Flow uses the online version of CoTrackerV3
to track its motion, and once the push is completed, the tracked points are lifted into 3D").

The task camera is rendered every ``every`` simulation steps while the pusher moves (30 fps at the
default 8 steps of 1/240 s) and once after it is parked. The flow's points the camera sees before the
push (in the image, not occluded by more than ``occlusion_m``, on the T's mask — the T segmented from
the image's depth, `d2f.pusht.segment`, or the renderer's segmentation under ``--oracle``) are tracked by Lucas–Kanade (`d2f.flow.LucasKanade`, the offline
stand-in for CoTracker3) and lifted with the final depth where they still lie on the T. The T is
rigid, so the planar motion fitted to the tracked points (least squares, outliers beyond
``inlier_m`` dropped and refitted) carries all of them, the ones lost under the pusher included.
Unlike registration (`d2f.pusht.observe`) this needs no model of the T's shape; its errors add up
from push to push.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from d2f.pusht.dynamics import fit_pose2d

__all__ = ["PushTracker", "TrackResult"]


@dataclass
class TrackResult:
    """Points after the push (N,3), the planar motion (x, y, yaw) applied, how many points were
    queried, tracked and kept as inliers, and ``ok`` (False: too few to fit; the points are unchanged)."""

    xyz: np.ndarray
    motion: np.ndarray
    queried: int
    tracked: int
    inliers: int
    ok: bool


def _apply(motion, xyz) -> np.ndarray:
    c, s = np.cos(motion[2]), np.sin(motion[2])
    out = np.array(xyz, dtype=np.float64, copy=True)
    out[:, 0] = c * xyz[:, 0] - s * xyz[:, 1] + motion[0]
    out[:, 1] = s * xyz[:, 0] + c * xyz[:, 1] + motion[1]
    return out


class PushTracker:
    """Executes pushes in ``world`` while tracking points on the T in camera ``camera`` (see the module
    doc). ``min_points``: fewest inliers to accept a fit; ``perception``: a
    `d2f.pusht.perception.Perception` that finds the T's pixels (default: segmented from RGB-D)."""

    def __init__(self, world, *, camera: str = "front", every: int = 8, tracker=None, occlusion_m: float = 0.01,
                 inlier_m: float = 0.01, min_points: int = 6, perception=None):
        from d2f.flow import Camera, LucasKanade

        if every < 1 or occlusion_m <= 0 or inlier_m <= 0 or min_points < 3:
            raise ValueError(f"expected every >= 1, occlusion_m > 0, inlier_m > 0, min_points >= 3, got "
                             f"{every}, {occlusion_m}, {inlier_m}, {min_points}")
        self.world, self.every = world, int(every)
        self.cam = world.camera(camera)
        self.camera = Camera.of(self.cam)
        if perception is None:
            from d2f.pusht.perception import Perception
            from d2f.pusht.shape import TShape

            perception = Perception(TShape.from_scene(world.scene_name))
        self.perception = perception
        self.tracker = tracker or LucasKanade()
        self.occlusion_m, self.inlier_m, self.min_points = float(occlusion_m), float(inlier_m), int(min_points)

    def visible_pixels(self, xyz, view, mask=None) -> tuple[np.ndarray, np.ndarray]:
        """(uv (N,2) [px], seen (N,) bool) of points ``xyz`` in a rendered ``view`` of the camera;
        ``mask``: the T's pixels in it (default: perception's)."""
        mask = self.perception.mask(view, self.cam) if mask is None else mask
        pc = self.camera.robot_to_cam(np.asarray(xyz, dtype=np.float64))
        uv = self.camera.project(pc)
        H, W = view.depth.shape
        px = np.round(uv).astype(int)
        seen = (pc[:, 2] > 0) & (px[:, 0] >= 0) & (px[:, 0] < W) & (px[:, 1] >= 0) & (px[:, 1] < H)
        i = np.nonzero(seen)[0]
        d = view.depth[px[i, 1], px[i, 0]]
        seen[i] = (d > 0) & (np.abs(d - pc[i, 2]) < self.occlusion_m) & mask[px[i, 1], px[i, 0]]
        return uv, seen

    def push(self, push, xyz) -> TrackResult:
        """Executes ``push`` (a `d2f.pusht.Push`) and returns where the points ``xyz`` (N,3) went."""
        xyz = np.asarray(xyz, dtype=np.float64)
        world, cam = self.world, self.cam
        before = world.render(cam)
        uv, seen = self.visible_pixels(xyz, before)
        frames = [before.rgb.copy()]
        world.push(c_x=push.c_x, c_y=push.c_y, dir_x=push.dir_x, dir_y=push.dir_y, distance=push.distance,
                   on_step=lambda: frames.append(world.render(cam).rgb.copy()), every=self.every)
        after = world.render(cam)
        self.last_frames = frames  # what the camera saw during the push (at 240 / every Hz)
        idx = np.nonzero(seen)[0]
        if len(idx) < self.min_points:
            return TrackResult(xyz, np.zeros(3), len(idx), 0, 0, False)
        tracks, vis = self.tracker.track(np.stack(frames), uv[idx])
        end = tracks[-1]
        ok = vis[-1].copy()
        px = np.round(np.nan_to_num(end, nan=-1)).astype(int)
        H, W = after.depth.shape
        ok &= (px[:, 0] >= 0) & (px[:, 0] < W) & (px[:, 1] >= 0) & (px[:, 1] < H)
        k = np.nonzero(ok)[0]
        on_t = self.perception.mask(after, self.cam)
        ok[k] = on_t[px[k, 1], px[k, 0]] & (after.depth[px[k, 1], px[k, 0]] > 0)
        k = np.nonzero(ok)[0]
        if len(k) < self.min_points:
            return TrackResult(xyz, np.zeros(3), len(idx), len(k), 0, False)
        lifted = self.camera.cam_to_robot(self.camera.backproject(end[k], after.depth[px[k, 1], px[k, 0]]))
        src = xyz[idx[k]]
        keep = np.ones(len(k), bool)
        motion = np.zeros(3)
        for _ in range(4):  # fit, drop outliers (LK slips, points on a side face), refit
            if keep.sum() < self.min_points:
                return TrackResult(xyz, np.zeros(3), len(idx), len(k), int(keep.sum()), False)
            motion = fit_pose2d(src[keep], lifted[keep])
            res = np.linalg.norm(_apply(motion, src)[:, :2] - lifted[:, :2], axis=1)
            new = res < self.inlier_m
            if (new == keep).all():
                break
            keep = new
        return TrackResult(_apply(motion, xyz), motion, len(idx), len(k), int(keep.sum()), True)
