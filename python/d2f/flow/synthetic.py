"""Synthetic textured RGB-D videos with known 3D motion: the ground truth of the flow tests, the
example and the benchmark (until the simulator's renders replace them).

A scene is a list of textured planar quads, each with a pose per frame, rendered with a pinhole camera
(OpenCV convention) and a z-buffer: RGB frames (uint8 RGB), depth (float32 [m]) and a per-pixel quad id.
Every random choice (textures) takes a seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from d2f.flow.camera import Camera


def texture(size: int, seed: int, base: tuple[float, float, float] | None = None) -> np.ndarray:
    """A size×size×3 uint8 RGB multi-scale noise texture, well textured for point tracking."""
    rng = np.random.default_rng(seed)
    acc = np.zeros((size, size, 3))
    for cells, weight in ((4, 0.8), (8, 1.0), (16, 1.0), (32, 0.8), (64, 0.6)):
        g = rng.random((cells, cells, 3))
        acc += weight * cv2.resize(g, (size, size), interpolation=cv2.INTER_CUBIC)
    acc = (acc - acc.min()) / (np.ptp(acc) + 1e-9)
    if base is not None:
        acc = 0.5 * acc + 0.5 * np.asarray(base)[None, None, :]
    return np.clip(acc * 255, 0, 255).astype(np.uint8)


@dataclass
class Quad:
    """A textured planar rectangle: corners (4×3) [m] in its own frame, counter-clockwise seen from its front."""

    corners: np.ndarray
    texture: np.ndarray
    poses: np.ndarray  # (T, 4, 4): quad frame → camera frame at each frame
    shade: float = 1.0
    two_sided: bool = False

    def __post_init__(self) -> None:
        self.mips = [self.texture]
        while self.mips[-1].shape[0] >= 16:
            self.mips.append(cv2.pyrDown(self.mips[-1]))


def rot(axis, angle: float) -> np.ndarray:
    axis = np.asarray(axis, dtype=np.float64)
    R, _ = cv2.Rodrigues(axis / np.linalg.norm(axis) * angle)
    return R


def pose(R: np.ndarray, t) -> np.ndarray:
    P = np.eye(4)
    P[:3, :3], P[:3, 3] = R, t
    return P


@dataclass
class Render:
    frames: np.ndarray  # (T, H, W, 3) uint8 RGB
    depth: np.ndarray   # (T, H, W) float32 [m]
    ids: np.ndarray     # (T, H, W) int16, -1 = nothing


def render(quads: list[Quad], camera: Camera) -> Render:
    T = quads[0].poses.shape[0]
    H, W = camera.height, camera.width
    frames = np.zeros((T, H, W, 3), np.uint8)
    depth = np.zeros((T, H, W), np.float32)
    ids = np.full((T, H, W), -1, np.int16)
    Kinv = np.linalg.inv(camera.K)
    uu, vv = np.meshgrid(np.arange(W, dtype=np.float64), np.arange(H, dtype=np.float64))
    rays = np.stack([uu, vv, np.ones_like(uu)], axis=-1) @ Kinv.T  # (H, W, 3), z = 1
    for t in range(T):
        zbuf = np.full((H, W), np.inf)
        img = np.zeros((H, W, 3), np.float64)
        for qi, q in enumerate(quads):
            P = q.poses[t]
            c = q.corners @ P[:3, :3].T + P[:3, 3]
            nrm = np.cross(c[1] - c[0], c[3] - c[0])
            nrm /= np.linalg.norm(nrm)
            if nrm @ c.mean(axis=0) >= 0:
                if not q.two_sided:
                    continue
                nrm = -nrm
            if np.any(c[:, 2] <= 1e-3):
                continue
            px = camera.project(c)
            # mip-mapping: a texture level no finer than twice the quad's image size (no aliasing)
            edge = max(np.linalg.norm(px[(i + 1) % 4] - px[i]) for i in range(4))
            level = 0
            while level + 1 < len(q.mips) and q.mips[level + 1].shape[0] >= edge:
                level += 1
            tex_img = q.mips[level]
            s = tex_img.shape[0] - 1
            src = np.array([[0, 0], [s, 0], [s, s], [0, s]], np.float32)
            Hm = cv2.getPerspectiveTransform(src, px.astype(np.float32))
            tex = cv2.warpPerspective(tex_img, Hm, (W, H), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
            m = np.zeros((H, W), np.uint8)
            cv2.fillConvexPoly(m, np.round(px * 16).astype(np.int32), 1, lineType=cv2.LINE_8, shift=4)
            ys, xs = np.nonzero(m)
            if ys.size == 0:
                continue
            denom = rays[ys, xs] @ nrm
            z = (nrm @ c[0]) / np.where(np.abs(denom) > 1e-12, denom, 1e-12)
            near = (z > 0) & (z < zbuf[ys, xs])
            ys, xs, z = ys[near], xs[near], z[near]
            zbuf[ys, xs] = z
            img[ys, xs] = tex[ys, xs] * q.shade
            ids[t, ys, xs] = qi
        frames[t] = np.clip(img, 0, 255).astype(np.uint8)
        depth[t] = np.where(np.isfinite(zbuf), zbuf, 0).astype(np.float32)
    return Render(frames, depth, ids)


def default_camera(width: int = 320, height: int = 240, fov_deg: float = 60.0) -> Camera:
    """A pinhole camera looking forward-down at the scene, with a fixed, non-trivial T_robot_cam."""
    f = 0.5 * width / np.tan(np.radians(fov_deg) / 2)
    K = np.array([[f, 0, (width - 1) / 2], [0, f, (height - 1) / 2], [0, 0, 1.0]])
    # camera 0.8 m behind and 0.6 m above the robot origin, looking forward (+x robot) and 35° down
    R_cam = np.array([[0, 0, 1], [-1, 0, 0], [0, -1, 0]], dtype=np.float64)  # cam z → robot x, cam x → −robot y
    R = rot([0, 1, 0], np.radians(35)) @ R_cam
    return Camera(width, height, K, pose(R, [-0.8, 0.05, 0.6]))


@dataclass
class SyntheticScene:
    camera: Camera
    quads: list[Quad]
    render: Render
    object_ids: tuple[int, ...]
    fps: float = 10.0

    @property
    def frames(self) -> np.ndarray:
        return self.render.frames

    @property
    def depth_video(self) -> np.ndarray:
        return self.render.depth

    @property
    def rgb0(self) -> np.ndarray:
        return self.render.frames[0]

    @property
    def depth0(self) -> np.ndarray:
        return self.render.depth[0]

    def mask0(self, ids: tuple[int, ...] | None = None) -> np.ndarray:
        return np.isin(self.render.ids[0], self.object_ids if ids is None else ids)

    def box0(self, margin: int = 6) -> tuple[int, int, int, int]:
        ys, xs = np.nonzero(self.mask0())
        return (max(int(xs.min()) - margin, 0), max(int(ys.min()) - margin, 0),
                min(int(xs.max()) + 1 + margin, self.camera.width), min(int(ys.max()) + 1 + margin, self.camera.height))

    def ground_truth(self, query_px: np.ndarray, depth_tol: float = 0.005) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """True points (T×n×3) [m, robot], true visibility (T×n) and quad id (n,) of queries on frame 0."""
        q = np.asarray(query_px, dtype=np.float64)
        u = np.round(q[:, 0]).astype(int)
        v = np.round(q[:, 1]).astype(int)
        qid = self.render.ids[0, v, u].astype(int)
        T = self.render.frames.shape[0]
        n = len(q)
        pts = np.full((T, n, 3), np.nan)
        vis = np.zeros((T, n), bool)
        p0_cam = self.camera.backproject(q, self.render.depth[0, v, u])
        H, W = self.camera.height, self.camera.width
        for i in range(n):
            if qid[i] < 0:
                continue
            P0 = self.quads[qid[i]].poses[0]
            local = np.linalg.solve(P0, np.append(p0_cam[i], 1.0))
            for t in range(T):
                pc = (self.quads[qid[i]].poses[t] @ local)[:3]
                pts[t, i] = self.camera.cam_to_robot(pc)
                uv = self.camera.project(pc)
                uu, vv = int(round(uv[0])), int(round(uv[1]))
                if 1 <= uu < W - 1 and 1 <= vv < H - 1 and pc[2] > 0:
                    # visible: its quad is what the camera sees at the point, within a pixel (edges
                    # rasterise to one side or the other)
                    ids = self.render.ids[t, vv - 1:vv + 2, uu - 1:uu + 2]
                    dep = self.render.depth[t, vv - 1:vv + 2, uu - 1:uu + 2]
                    vis[t, i] = bool(np.any((ids == qid[i]) & (np.abs(dep - pc[2]) < depth_tol + 0.01 * pc[2])))
        return pts, vis, qid


def _background(camera: Camera, T: int, z: float, seed: int) -> Quad:
    hw = z * camera.width / (2 * camera.K[0, 0]) * 1.3
    hh = z * camera.height / (2 * camera.K[1, 1]) * 1.3
    corners = np.array([[-hw, -hh, 0], [hw, -hh, 0], [hw, hh, 0], [-hw, hh, 0]])
    # seen from the camera (looking along +z) the front normal must point to −z: corners clockwise in (x, y)
    corners = corners[[0, 3, 2, 1]]
    return Quad(corners, texture(512, seed, base=(0.55, 0.5, 0.45)), np.tile(pose(np.eye(3), [0, 0, z]), (T, 1, 1)), 0.9)


def box_scene(num_frames: int = 48, width: int = 320, height: int = 240, seed: int = 0,
              size=(0.12, 0.10, 0.08), translation=(0.10, -0.03, 0.06), rotation_deg: float = 45.0,
              texture_size: int = 256) -> SyntheticScene:
    """A textured box moving and rotating over ``num_frames`` in front of a textured wall.

    The box starts 0.6 m from the camera, turned so three faces show, and translates by
    ``translation`` [m] (camera frame) while rotating by ``rotation_deg`` about a tilted axis.
    """
    cam = default_camera(width, height)
    T = num_frames
    sx, sy, sz = np.asarray(size) / 2
    R0 = rot([0, 1, 0], np.radians(35)) @ rot([1, 0, 0], np.radians(-30))
    c0 = np.array([-0.03, 0.01, 0.60])
    axis = np.array([0.3, 1.0, 0.2])
    poses = np.empty((T, 4, 4))
    for t in range(T):
        a = t / (T - 1)
        poses[t] = pose(rot(axis, np.radians(rotation_deg) * a) @ R0, c0 + a * np.asarray(translation))
    # box vertices, faces counter-clockwise seen from outside
    Vx = np.array([[x, y, z] for x in (-sx, sx) for y in (-sy, sy) for z in (-sz, sz)])
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    quads = [_background(cam, T, 1.0, seed + 100)]
    shades = (1.0, 0.8, 0.9, 0.7, 0.85, 0.95)
    palette = ((0.8, 0.3, 0.2), (0.2, 0.6, 0.8), (0.3, 0.8, 0.3), (0.8, 0.8, 0.2), (0.7, 0.3, 0.8), (0.9, 0.5, 0.1))
    for k, f in enumerate(faces):
        quads.append(Quad(Vx[list(f)], texture(texture_size, seed + k + 1, palette[k]), poses, shades[k]))
    # check the winding: outward normals
    for q in quads[1:]:
        c = q.corners
        nrm = np.cross(c[1] - c[0], c[3] - c[0])
        if nrm @ c.mean(axis=0) < 0:
            q.corners = c[[0, 3, 2, 1]]
    r = render(quads, cam)
    return SyntheticScene(cam, quads, r, tuple(range(1, 7)))


def door_scene(num_frames: int = 16, width: int = 640, height: int = 480, seed: int = 0,
               open_deg: float = 60.0) -> SyntheticScene:
    """A textured door swinging open (toward the camera) about its left hinge inside a static frame.

    Quad 1 is the frame (static), quad 2 the door (movable); both are the "object" of the scene.
    """
    cam = default_camera(width, height)
    T = num_frames
    z = 0.6
    quads = [_background(cam, T, 1.0, seed + 100)]
    # frame: a wider panel just behind the door
    fw, fh = 0.36, 0.20  # side posts only: the swinging door never sweeps over the frame
    frame = np.array([[-fw / 2, -fh / 2, 0], [-fw / 2, fh / 2, 0], [fw / 2, fh / 2, 0], [fw / 2, -fh / 2, 0]])
    quads.append(Quad(frame, texture(256, seed + 1, (0.5, 0.35, 0.2)), np.tile(pose(np.eye(3), [0, 0, z + 0.01]), (T, 1, 1)), 0.9))
    dw, dh = 0.20, 0.20
    door = np.array([[0, -dh / 2, 0], [0, dh / 2, 0], [dw, dh / 2, 0], [dw, -dh / 2, 0]])  # hinge at x = 0
    poses = np.empty((T, 4, 4))
    for t in range(T):
        a = np.radians(open_deg) * t / (T - 1)
        poses[t] = pose(rot([0, 1, 0], a), [-dw / 2, 0, z])
    quads.append(Quad(door, texture(256, seed + 2, (0.3, 0.5, 0.7)), poses, 1.0, two_sided=True))
    r = render(quads, cam)
    return SyntheticScene(cam, quads, r, (1, 2))
