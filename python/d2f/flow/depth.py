"""Stage 5, depth: per-frame metric depth Z_t for lifting, or per-frame object poses (rigid mode).

- :func:`align_scale_shift` — the paper's global (s*, b*) that maps a relative depth of frame 1 to D0,
  Z_t = s* Z̃_t + b* (paper Sec. III-B "Video Depth Estimation"), fitted robustly on pixels valid in
  both maps only (holes never enter the fit — docs/design.rst, Pitfalls), with the residual reported.
- :class:`ProvidedDepth` — a depth video that comes with the frames (metric, or relative and aligned).
- :class:`DepthAnything` — Depth Anything V2 through ``transformers`` from local weights (relative
  inverse depth, aligned to D0 in disparity space).
- :func:`rigid_poses` — rigid mode, no depth model: the queries lifted with D0 and each frame's pose
  from the 2D tracks by PnP with RANSAC, per part where parts are known.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import cv2
import numpy as np

from d2f.flow.camera import Camera


@dataclass
class Alignment:
    """Z = scale · z̃ + shift (``space="depth"``), or 1/Z = scale · d̃ + shift (``space="disparity"``)."""

    scale: float
    shift: float
    space: str
    residual_m: float  # median |Z_fit − D0| over the inliers [m]
    inlier_fraction: float
    num_pixels: int

    def apply(self, rel: np.ndarray) -> np.ndarray:
        """Relative map(s) → metric depth [m] (float32, 0 where the result is invalid)."""
        rel = np.asarray(rel, dtype=np.float64)
        ok = np.isfinite(rel)
        v = np.where(ok, self.scale * np.where(ok, rel, 0) + self.shift, 0.0)
        if self.space == "disparity":
            z = np.where(v > 1e-6, 1.0 / np.where(v > 1e-6, v, 1.0), 0.0)
        else:
            z = np.where(v > 0, v, 0.0)
        return z.astype(np.float32)

    def to_dict(self) -> dict:
        return {"scale": self.scale, "shift": self.shift, "space": self.space, "residual_m": self.residual_m,
                "inlier_fraction": self.inlier_fraction, "num_pixels": self.num_pixels}


def align_scale_shift(relative: np.ndarray, depth0: np.ndarray, *, space: str = "depth", valid: np.ndarray | None = None,
                      iterations: int = 10, max_pixels: int = 200000, seed: int = 0) -> Alignment:
    """Robust least-squares (s, b) with ``s · relative + b ≈ target`` on pixels valid in both maps.

    ``space="depth"``: target D0; ``space="disparity"``: target 1/D0 (for inverse-depth models).
    Robust by iteratively reweighted least squares with Tukey's biweight on a MAD scale, from an
    ordinary least-squares start. ``valid`` (H×W bool) further restricts the pixels (e.g. the table).
    """
    rel = np.asarray(relative, dtype=np.float64)
    d0 = np.asarray(depth0, dtype=np.float64)
    if rel.shape != d0.shape:
        raise ValueError(f"expected the relative depth of D0's shape {d0.shape}, got {rel.shape}")
    if space not in ("depth", "disparity"):
        raise ValueError(f"expected space 'depth' or 'disparity', got {space!r}")
    ok = np.isfinite(rel) & np.isfinite(d0) & (d0 > 0)
    if space == "depth":
        ok &= rel != 0
    if valid is not None:
        ok &= np.asarray(valid, bool)
    idx = np.flatnonzero(ok)
    if idx.size < 10:
        raise ValueError(f"only {idx.size} pixels are valid in both the relative depth and D0: cannot align (need ≥ 10)")
    if idx.size > max_pixels:
        idx = np.sort(np.random.default_rng(seed).choice(idx, max_pixels, replace=False))
    x = rel.ravel()[idx]
    y = d0.ravel()[idx]
    if space == "disparity":
        y = 1.0 / y
    A = np.stack([x, np.ones_like(x)], axis=1)
    if np.ptp(x) <= 1e-12 * max(1.0, np.abs(x).max()):
        raise ValueError("the relative depth is constant on the pixels valid in both maps: scale is not observable")
    w = np.ones_like(x)
    coef = np.linalg.lstsq(A, y, rcond=None)[0]
    for _ in range(iterations):
        r = y - A @ coef
        sigma = 1.4826 * np.median(np.abs(r - np.median(r)))
        if sigma <= 1e-12:
            w = (np.abs(r) <= 1e-9 * max(1.0, np.abs(y).max())).astype(np.float64)
        else:
            u = r / (4.685 * sigma)
            w = np.where(np.abs(u) < 1, (1 - u**2) ** 2, 0.0)
        if w.sum() < 2:
            break
        sw = np.sqrt(w)
        new = np.linalg.lstsq(A * sw[:, None], y * sw, rcond=None)[0]
        if np.allclose(new, coef, rtol=1e-10, atol=1e-12):
            coef = new
            break
        coef = new
    s, b = float(coef[0]), float(coef[1])
    al = Alignment(s, b, space, 0.0, float(np.mean(w > 0)), int(idx.size))
    zfit = al.apply(x.reshape(-1))
    inl = w > 0
    d_true = d0.ravel()[idx]
    al.residual_m = float(np.median(np.abs(zfit[inl] - d_true[inl]))) if inl.any() else float("inf")
    return al


class DepthSource(Protocol):
    """Per-frame metric depth (T×H×W float32 [m], 0 = invalid) for frames T×H×W×3 uint8 RGB."""

    name: str

    def depth(self, frames: np.ndarray, depth0: np.ndarray, progress: bool = False) -> tuple[np.ndarray, dict]: ...


class ProvidedDepth:
    """A depth video given with the frames. ``align``: treat it as relative and fit (s, b) on frame 0 to D0."""

    name = "provided"

    def __init__(self, depth_video: np.ndarray, align: bool = False, space: str = "depth"):
        self.depth_video = np.asarray(depth_video, dtype=np.float32)
        self.align, self.space = bool(align), space

    def depth(self, frames: np.ndarray, depth0: np.ndarray, progress: bool = False) -> tuple[np.ndarray, dict]:
        dv = self.depth_video
        if dv.shape != frames.shape[:3]:
            raise ValueError(f"expected a depth video of shape {frames.shape[:3]} (T×H×W), got {dv.shape}")
        if not self.align:
            if not np.any(dv > 0):
                raise ValueError("the depth video has no valid pixel (all 0, NaN or negative)")
            return dv, {"aligned": False}
        al = align_scale_shift(dv[0], depth0, space=self.space)
        return al.apply(dv), {"aligned": True, "alignment": al.to_dict()}


class DepthAnything:
    """Depth Anything V2 (``DepthAnythingForDepthEstimation``) from a local folder (config + weights).

    The model predicts relative inverse depth; frame 0's prediction is aligned to D0 in disparity
    space (scale and shift, paper Sec. III-B) and the same (s*, b*) applied to every frame. Frames go in
    as RGB, resized so both sides are multiples of 14 near ``input_size``, ImageNet-normalised — the
    preprocessing the model was trained with; the prediction is resized back to the frame.
    """

    name = "depth-anything-v2"
    MEAN = np.array([0.485, 0.456, 0.406])
    STD = np.array([0.229, 0.224, 0.225])

    def __init__(self, model_dir: str | Path, input_size: int = 518, batch: int = 4, device: str = "cpu"):
        from d2f.flow.models import require_model_dir

        from d2f._extras import require

        require("torch", "learned", "Depth Anything V2")
        require("transformers", "learned", "Depth Anything V2")
        self.model_dir = require_model_dir(model_dir, "Depth Anything V2",
                                           "e.g. depth-anything/Depth-Anything-V2-Small-hf: config.json + model.safetensors")
        self.input_size, self.batch, self.device = int(input_size), int(batch), device
        self._model = None

    def params(self) -> dict:
        return {"model_dir": str(self.model_dir), "input_size": self.input_size}

    def _load(self):
        if self._model is None:
            from transformers import DepthAnythingForDepthEstimation

            self._model = DepthAnythingForDepthEstimation.from_pretrained(str(self.model_dir), local_files_only=True).to(self.device).eval()
        return self._model

    def _input_hw(self, h: int, w: int) -> tuple[int, int]:
        s = self.input_size / min(h, w)
        return max(14, int(round(h * s / 14)) * 14), max(14, int(round(w * s / 14)) * 14)

    def preprocess(self, frames: np.ndarray) -> np.ndarray:
        """T×H×W×3 uint8 RGB → T×3×h×w float32 normalised, h, w multiples of 14."""
        h, w = self._input_hw(*frames.shape[1:3])
        out = np.empty((len(frames), 3, h, w), np.float32)
        for i, f in enumerate(frames):
            x = cv2.resize(f, (w, h), interpolation=cv2.INTER_CUBIC).astype(np.float64) / 255.0
            out[i] = ((x - self.MEAN) / self.STD).transpose(2, 0, 1)
        return out

    def predict_relative(self, frames: np.ndarray, progress: bool = False) -> np.ndarray:
        """T×H×W float32 relative inverse depth (larger = nearer)."""
        import torch

        model = self._load()
        T, H, W = frames.shape[:3]
        rel = np.empty((T, H, W), np.float32)
        rng = range(0, T, self.batch)
        if progress:
            from tqdm import tqdm

            rng = tqdm(rng, desc="depth (Depth Anything V2)", leave=False)
        for s in rng:
            x = torch.from_numpy(self.preprocess(frames[s:s + self.batch])).to(self.device)
            with torch.no_grad():
                pred = model(pixel_values=x).predicted_depth  # (B, h, w)
            pred = pred.float().cpu().numpy()
            for j, p in enumerate(pred):
                rel[s + j] = cv2.resize(p, (W, H), interpolation=cv2.INTER_LINEAR)
        return rel

    def depth(self, frames: np.ndarray, depth0: np.ndarray, progress: bool = False) -> tuple[np.ndarray, dict]:
        rel = self.predict_relative(frames, progress)
        al = align_scale_shift(rel[0], depth0, space="disparity")
        return al.apply(rel), {"aligned": True, "alignment": al.to_dict()}


def surface_normals(depth0: np.ndarray, uv: np.ndarray, camera: Camera, radius: int = 3) -> np.ndarray:
    """Unit normals (n×3), camera frame, facing the camera, of the D0 surface at integer pixels ``uv``.

    A plane fitted (least squares, SVD) to the valid D0 points of the (2r+1)² neighbourhood; NaN where
    fewer than 6 are valid.
    """
    H, W = depth0.shape
    u = np.round(uv[:, 0]).astype(int)
    v = np.round(uv[:, 1]).astype(int)
    off = np.arange(-radius, radius + 1)
    du, dv = np.meshgrid(off, off)
    uu = np.clip(u[:, None] + du.ravel()[None], 0, W - 1)
    vv = np.clip(v[:, None] + dv.ravel()[None], 0, H - 1)
    z = depth0[vv, uu].astype(np.float64)  # (n, k)
    ok = z > 0
    z0 = depth0[v, u].astype(np.float64)
    ok &= np.abs(z - z0[:, None]) < 0.02 + 0.03 * z0[:, None]  # same surface as the centre
    pts = camera.backproject(np.stack([uu, vv], -1).astype(np.float64), z)  # (n, k, 3)
    w = ok.astype(np.float64)
    cnt = w.sum(axis=1)
    mean = np.einsum("nk,nki->ni", w, pts) / np.maximum(cnt, 1)[:, None]
    d = (pts - mean[:, None, :]) * w[..., None]
    cov = np.einsum("nki,nkj->nij", d, d)
    _, vec = np.linalg.eigh(cov)  # ascending eigenvalues: the first eigenvector is the plane normal
    normals = vec[:, :, 0]
    flip = np.einsum("ni,ni->n", normals, mean) > 0
    normals[flip] *= -1
    normals[cnt < 6] = np.nan
    return normals


@dataclass
class RigidPoses:
    """Per-frame poses of each part: ``poses[t, k]`` (4×4) maps a camera-frame point at t = 0 to frame t."""

    poses: np.ndarray      # (T, K, 4, 4)
    ok: np.ndarray         # (T, K) bool: a pose was found
    inliers: np.ndarray    # (T, n) bool: the track agreed with its part's pose
    reproj_px: np.ndarray  # (T,) median reprojection error of the inliers [px]


def rigid_poses(tracks: np.ndarray, visible: np.ndarray, points0_cam: np.ndarray, camera: Camera, *,
                parts: np.ndarray | None = None, reproj_threshold: float = 2.0, visible_threshold: float | None = None,
                min_points: int = 6, seed: int = 0) -> RigidPoses:
    """Object (or part) poses from 2D tracks and their frame-0 3D points, by PnP with RANSAC.

    ``tracks`` (T×n×2) [px], ``visible`` (T×n), ``points0_cam`` (n×3) [m] camera frame at t = 0 (the
    queries lifted with D0), ``parts`` (n,) int labels (default: one rigid part). Each frame starts from
    the previous frame's pose and is refined (Levenberg–Marquardt) on the RANSAC inliers
    (``reproj_threshold`` [px]); a track counts as an inlier of the frame (``inliers``) when the refined
    pose reprojects its point within ``visible_threshold`` [px] — looser, since the pose, not the
    track, gives the point its position (default max(4 px, 0.6 % of the image diagonal): LK drift in
    pixels grows with the resolution).
    """
    T, n = visible.shape
    parts = np.zeros(n, int) if parts is None else np.asarray(parts, int)
    if parts.shape != (n,):
        raise ValueError(f"expected parts with shape ({n},), got {parts.shape}")
    labels = np.unique(parts)
    poses = np.tile(np.eye(4), (T, len(labels), 1, 1))
    ok = np.zeros((T, len(labels)), bool)
    ok[0] = True
    inliers = np.zeros((T, n), bool)
    inliers[0] = visible[0]
    reproj = np.zeros(T)
    K = camera.K
    if visible_threshold is None:
        visible_threshold = max(4.0, 0.006 * float(np.hypot(camera.width, camera.height)))
    cv2.setRNGSeed(seed)
    for k, lab in enumerate(labels):
        sel = np.nonzero(parts == lab)[0]
        rvec, tvec = np.zeros((3, 1)), np.zeros((3, 1))
        for t in range(1, T):
            idx = sel[visible[t, sel]]
            if idx.size < min_points:
                continue
            obj = points0_cam[idx].astype(np.float64)
            img = tracks[t, idx].astype(np.float64)
            found, r, tv, inl = cv2.solvePnPRansac(obj, img, K, None, rvec.copy(), tvec.copy(), useExtrinsicGuess=True,
                                                   iterationsCount=200, reprojectionError=reproj_threshold,
                                                   confidence=0.999, flags=cv2.SOLVEPNP_ITERATIVE)
            if not found or inl is None or len(inl) < min_points:
                continue
            inl = inl.ravel()
            r, tv = cv2.solvePnPRefineLM(obj[inl], img[inl], K, None, r, tv)
            proj, _ = cv2.projectPoints(obj, r, tv, K, None)
            err = np.linalg.norm(proj.reshape(-1, 2) - img, axis=1)
            good = err <= visible_threshold
            R, _ = cv2.Rodrigues(r)
            P = np.eye(4)
            P[:3, :3], P[:3, 3] = R, tv.ravel()
            poses[t, k] = P
            ok[t, k] = True
            inliers[t, idx[good]] = True
            rvec, tvec = r, tv
    for t in range(1, T):
        # median reprojection error of the inliers, over all parts
        errs = []
        for k, lab in enumerate(labels):
            idx = np.nonzero((parts == lab) & inliers[t])[0]
            if idx.size and ok[t, k]:
                R, tv = poses[t, k, :3, :3], poses[t, k, :3, 3]
                errs.append(np.linalg.norm(camera.project(points0_cam[idx] @ R.T + tv) - tracks[t, idx], axis=1))
        reproj[t] = float(np.median(np.concatenate(errs))) if errs else np.nan
    return RigidPoses(poses, ok, inliers, reproj)
