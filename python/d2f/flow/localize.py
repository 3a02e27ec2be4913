"""Stage 2, localise: (I0, object name) → a binary mask M of the task object (paper Sec. III-B).

Backends (each a ``Localizer``: ``localize(rgb, object_name) -> H×W bool``):

- :class:`GivenMask` — a mask the caller already has;
- :class:`BoxGrabCut` — a box (x0, y0, x1, y1) [px], refined to the object with GrabCut;
- :class:`PointsGrabCut` — positive (and optional negative) point prompts, refined with GrabCut;
- :class:`GroundedSam` — Grounding DINO (the highest-scoring box) then SAM 2, through ``transformers``
  from local weights (``d2f.flow.models``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol, Sequence

import cv2
import numpy as np


class Localizer(Protocol):
    name: str

    def localize(self, rgb: np.ndarray, object_name: str = "") -> np.ndarray: ...


def check_mask(mask: np.ndarray, shape: tuple[int, int], what: str = "mask") -> np.ndarray:
    """H×W bool, non-empty; a clear ``ValueError`` otherwise."""
    m = np.asarray(mask)
    if m.ndim == 3 and m.shape[2] in (1, 3):
        m = m[..., 0]
    if m.shape != tuple(shape):
        raise ValueError(f"expected the {what} of I0's size {shape[0]}x{shape[1]} (H×W), got {m.shape}")
    m = m > 0 if m.dtype != bool else m
    if not m.any():
        raise ValueError(f"the {what} is empty: no pixel of the object is selected")
    return m


def read_mask(path: str | Path) -> np.ndarray:
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"mask not found: {path}")
    if path.suffix == ".npy":
        return np.load(path, allow_pickle=False) > 0
    m = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if m is None:
        raise ValueError(f"cannot decode mask image {path}")
    return m > 127


class GivenMask:
    """The caller's mask (H×W, nonzero = object)."""

    name = "mask"

    def __init__(self, mask: np.ndarray | str | Path):
        self.mask = read_mask(mask) if isinstance(mask, (str, Path)) else np.asarray(mask)

    def localize(self, rgb: np.ndarray, object_name: str = "") -> np.ndarray:
        return check_mask(self.mask, rgb.shape[:2], "given mask")


def _grabcut(rgb: np.ndarray, init: np.ndarray, iterations: int, rect=None) -> np.ndarray:
    # cv2.grabCut works on BGR: convert at this edge only.
    bgr = np.ascontiguousarray(rgb[..., ::-1])
    bg, fg = np.zeros((1, 65), np.float64), np.zeros((1, 65), np.float64)
    mode = cv2.GC_INIT_WITH_RECT if rect is not None else cv2.GC_INIT_WITH_MASK
    mask = init.copy()
    # GrabCut draws random samples inside OpenCV; its RNG is reset so the result is repeatable.
    cv2.setRNGSeed(0)
    cv2.grabCut(bgr, mask, rect, bg, fg, iterations, mode)
    return (mask == cv2.GC_FGD) | (mask == cv2.GC_PR_FGD)


def _largest_component(m: np.ndarray, seeds: np.ndarray | None = None) -> np.ndarray:
    n, labels, stats, _ = cv2.connectedComponentsWithStats(m.astype(np.uint8), connectivity=8)
    if n <= 2:
        return m
    if seeds is not None and seeds.any():
        keep = np.unique(labels[seeds & m])
        keep = keep[keep > 0]
        if keep.size:
            return np.isin(labels, keep)
    return labels == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))


class BoxGrabCut:
    """A box (x0, y0, x1, y1) [px, inclusive–exclusive] refined with GrabCut to the object inside it.

    GrabCut runs on the box plus a background margin, downscaled so its longer side is at most
    ``max_side`` px; the mask is scaled back and kept inside the box.
    """

    name = "box-grabcut"

    def __init__(self, box: Sequence[float], iterations: int = 5, max_side: int = 480):
        b = np.asarray(box, dtype=np.float64)
        if b.shape != (4,) or not np.all(np.isfinite(b)):
            raise ValueError(f"expected a box as 4 numbers x0 y0 x1 y1 [px], got {list(np.ravel(b))}")
        self.box = b
        self.iterations, self.max_side = int(iterations), int(max_side)

    def localize(self, rgb: np.ndarray, object_name: str = "") -> np.ndarray:
        h, w = rgb.shape[:2]
        x0, y0, x1, y1 = np.round(self.box).astype(int)
        x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, w), min(y1, h)
        if x1 - x0 < 2 or y1 - y0 < 2:
            raise ValueError(f"the box {self.box.tolist()} covers no part of the {w}x{h} image (or under 2 px)")
        if x0 == 0 and y0 == 0 and x1 == w and y1 == h:
            return np.ones((h, w), bool)  # GrabCut needs background to learn from
        # GrabCut on a crop: the box plus a margin of background to learn from (cost ∝ crop, not image)
        mx, my = max(16, (x1 - x0) // 3), max(16, (y1 - y0) // 3)
        cx0, cy0, cx1, cy1 = max(x0 - mx, 0), max(y0 - my, 0), min(x1 + mx, w), min(y1 + my, h)
        crop = np.ascontiguousarray(rgb[cy0:cy1, cx0:cx1])
        # and at most max_side px: GrabCut's cost grows with the pixels; the mask is scaled back
        f = min(1.0, self.max_side / max(crop.shape[:2]))
        small = crop if f == 1.0 else cv2.resize(crop, (max(2, round(crop.shape[1] * f)), max(2, round(crop.shape[0] * f))),
                                                 interpolation=cv2.INTER_AREA)
        sx, sy = small.shape[1] / crop.shape[1], small.shape[0] / crop.shape[0]
        rect = (int(round((x0 - cx0) * sx)), int(round((y0 - cy0) * sy)), max(1, int(round((x1 - x0) * sx))), max(1, int(round((y1 - y0) * sy))))
        ms = _grabcut(small, np.zeros(small.shape[:2], np.uint8), self.iterations, rect=rect)
        if not ms.any():
            raise ValueError(f"GrabCut found no object inside the box {self.box.tolist()}")
        mc = ms if f == 1.0 else cv2.resize(ms.astype(np.float32), (crop.shape[1], crop.shape[0]), interpolation=cv2.INTER_LINEAR) > 0.5
        # never outside the box
        inside = np.zeros_like(mc)
        inside[y0 - cy0:y1 - cy0, x0 - cx0:x1 - cx0] = True
        mc &= inside
        m = np.zeros((h, w), bool)
        m[cy0:cy1, cx0:cx1] = mc
        return _largest_component(m)


class PointsGrabCut:
    """Positive point prompts (u, v) [px] (and optional negatives) grown into a mask with GrabCut.

    Each positive point seeds a definite-foreground disk of ``seed_radius`` px; the region within
    ``reach`` px of the points is probable foreground, the rest probable background; negatives seed
    definite-background disks.
    """

    name = "points-grabcut"

    def __init__(self, positive: Sequence[Sequence[float]], negative: Sequence[Sequence[float]] = (),
                 reach: float | None = None, seed_radius: int = 4, iterations: int = 5):
        pos = np.asarray(positive, dtype=np.float64).reshape(-1, 2)
        neg = np.asarray(negative, dtype=np.float64).reshape(-1, 2)
        if len(pos) == 0 or not np.all(np.isfinite(pos)) or not np.all(np.isfinite(neg)):
            raise ValueError(f"expected at least one finite positive point (u, v), got {pos.tolist()}")
        self.positive, self.negative = pos, neg
        self.reach, self.seed_radius, self.iterations = reach, int(seed_radius), int(iterations)

    def localize(self, rgb: np.ndarray, object_name: str = "") -> np.ndarray:
        h, w = rgb.shape[:2]
        inside = (self.positive[:, 0] >= 0) & (self.positive[:, 0] < w) & (self.positive[:, 1] >= 0) & (self.positive[:, 1] < h)
        if not inside.all():
            raise ValueError(f"positive points {self.positive[~inside].tolist()} lie outside the {w}x{h} image")
        reach = self.reach
        if reach is None:
            spread = np.ptp(self.positive, axis=0).max() if len(self.positive) > 1 else 0.0
            reach = max(0.15 * min(h, w), 0.75 * spread)
        init = np.full((h, w), cv2.GC_BGD, np.uint8)
        seeds = np.zeros((h, w), np.uint8)
        for u, v in self.positive:
            cv2.circle(init, (int(round(u)), int(round(v))), int(round(reach)), int(cv2.GC_PR_FGD), -1)
        init[init == cv2.GC_BGD] = cv2.GC_PR_BGD
        for u, v in self.positive:
            cv2.circle(init, (int(round(u)), int(round(v))), self.seed_radius, int(cv2.GC_FGD), -1)
            cv2.circle(seeds, (int(round(u)), int(round(v))), self.seed_radius, 1, -1)
        for u, v in self.negative:
            cv2.circle(init, (int(round(u)), int(round(v))), self.seed_radius, int(cv2.GC_BGD), -1)
        m = _grabcut(rgb, init, self.iterations)
        return _largest_component(m, seeds.astype(bool))


# --- learned: Grounding DINO → SAM 2 (paper Sec. III-B) ------------------------------------------------
_IMAGENET_MEAN = np.array([0.485, 0.456, 0.406])
_IMAGENET_STD = np.array([0.229, 0.224, 0.225])


def _normalise(rgb: np.ndarray, width: int, height: int) -> np.ndarray:
    """H×W×3 uint8 RGB → 3×height×width float32, ImageNet mean/std (both models' training input)."""
    x = cv2.resize(rgb, (width, height), interpolation=cv2.INTER_LINEAR).astype(np.float64) / 255.0
    return ((x - _IMAGENET_MEAN) / _IMAGENET_STD).transpose(2, 0, 1).astype(np.float32)


class NoDetectionError(ValueError):
    """The detector found no box above its threshold."""


class GroundingDino:
    """Grounding DINO (``GroundingDinoForObjectDetection``) from a local folder: text → the best box.

    The prompt is the object name, lower-cased and ending in "." (the model's format). The image is
    resized so its short side is ``short_side`` (long side ≤ ``max_side``), ImageNet-normalised, RGB.
    The box with the highest score (max sigmoid over the prompt's tokens) wins — never the first one
    (docs/design.rst, Pitfalls); below ``box_threshold`` it is a :class:`NoDetectionError`.
    """

    name = "grounding-dino"

    def __init__(self, model_dir: str | Path, box_threshold: float = 0.35, short_side: int = 800, max_side: int = 1333,
                 device: str = "cpu"):
        from d2f.flow.models import LAYOUT, require_model_dir

        from d2f._extras import require

        require("torch", "learned", "Grounding DINO")
        require("transformers", "learned", "Grounding DINO")
        self.model_dir = require_model_dir(model_dir, "Grounding DINO", LAYOUT["grounding-dino"])
        self.box_threshold, self.short_side, self.max_side, self.device = float(box_threshold), int(short_side), int(max_side), device
        self._model = self._tokenizer = None

    def _load(self):
        if self._model is None:
            from transformers import AutoTokenizer, GroundingDinoForObjectDetection

            self._tokenizer = AutoTokenizer.from_pretrained(str(self.model_dir), local_files_only=True)
            self._model = GroundingDinoForObjectDetection.from_pretrained(str(self.model_dir), local_files_only=True).to(self.device).eval()
        return self._model, self._tokenizer

    def input_size(self, h: int, w: int) -> tuple[int, int]:
        s = min(self.short_side / min(h, w), self.max_side / max(h, w))
        return max(1, int(round(h * s))), max(1, int(round(w * s)))

    @staticmethod
    def prompt(object_name: str) -> str:
        p = object_name.strip().lower()
        if not p:
            raise ValueError("Grounding DINO needs the object's name as its text prompt (--object), got an empty string")
        return p if p.endswith(".") else p + "."

    def detect(self, rgb: np.ndarray, object_name: str) -> tuple[np.ndarray, float]:
        """The best box (x0, y0, x1, y1) [px, I0] and its score."""
        import torch

        model, tok = self._load()
        h, w = rgb.shape[:2]
        ih, iw = self.input_size(h, w)
        pixel_values = torch.from_numpy(_normalise(rgb, iw, ih))[None].to(self.device)
        text = tok([self.prompt(object_name)], return_tensors="pt")
        with torch.no_grad():
            out = model(pixel_values=pixel_values, pixel_mask=torch.ones((1, ih, iw), dtype=torch.long, device=self.device),
                        input_ids=text["input_ids"].to(self.device), attention_mask=text["attention_mask"].to(self.device),
                        token_type_ids=text.get("token_type_ids", torch.zeros_like(text["input_ids"])).to(self.device))
        n_tok = int(text["attention_mask"].sum())
        probs = torch.sigmoid(out.logits[0, :, :n_tok]).cpu().numpy()  # (queries, tokens)
        scores = probs.max(axis=1)
        best = int(np.argmax(scores))
        if scores[best] < self.box_threshold:
            raise NoDetectionError(f"Grounding DINO found no {object_name!r}: best score {scores[best]:.3f} is under the "
                                   f"threshold {self.box_threshold}; give a box (--box) or a mask (--mask), or lower the threshold")
        cx, cy, bw, bh = out.pred_boxes[0, best].cpu().numpy().astype(np.float64)  # normalised to the image
        box = np.array([(cx - bw / 2) * w, (cy - bh / 2) * h, (cx + bw / 2) * w, (cy + bh / 2) * h])
        return np.clip(box, 0, [w, h, w, h]), float(scores[best])


class Sam2:
    """SAM 2 (``Sam2Model``) from a local folder: a box (and/or points) → the mask with the best IoU score.

    Input: the image resized to the model's square input (its prompt encoder's ``image_size``), RGB,
    ImageNet-normalised; box and point coordinates scaled into that frame; the low-resolution mask
    logits are resized back to the image and thresholded at 0.
    """

    name = "sam2"

    def __init__(self, model_dir: str | Path, device: str = "cpu"):
        from d2f.flow.models import LAYOUT, require_model_dir

        from d2f._extras import require

        require("torch", "learned", "SAM 2")
        require("transformers", "learned", "SAM 2")
        self.model_dir = require_model_dir(model_dir, "SAM 2", LAYOUT["sam2"])
        self.device = device
        self._model = None

    def _load(self):
        if self._model is None:
            from transformers import Sam2Model

            self._model = Sam2Model.from_pretrained(str(self.model_dir), local_files_only=True).to(self.device).eval()
        return self._model

    def segment(self, rgb: np.ndarray, box: Sequence[float] | None = None, points: np.ndarray | None = None,
                labels: np.ndarray | None = None) -> np.ndarray:
        import torch

        model = self._load()
        h, w = rgb.shape[:2]
        S = int(model.config.prompt_encoder_config.image_size)
        scale = np.array([S / w, S / h])
        kw = {}
        if box is not None:
            b = (np.asarray(box, np.float64).reshape(2, 2) * scale).reshape(1, 1, 4)
            kw["input_boxes"] = torch.from_numpy(b).float().to(self.device)
        if points is not None:
            p = np.asarray(points, np.float64).reshape(-1, 2) * scale
            lab = np.ones(len(p), np.int64) if labels is None else np.asarray(labels, np.int64)
            kw["input_points"] = torch.from_numpy(p[None, None]).float().to(self.device)
            kw["input_labels"] = torch.from_numpy(lab[None, None]).to(self.device)
        if not kw:
            raise ValueError("SAM 2 needs a box or point prompts")
        x = torch.from_numpy(_normalise(rgb, S, S))[None].to(self.device)
        with torch.no_grad():
            out = model(pixel_values=x, multimask_output=True, **kw)
        logits = out.pred_masks[0, 0].float().cpu().numpy()  # (masks, h', w')
        best = int(torch.argmax(out.iou_scores[0, 0]).item())
        m = cv2.resize(logits[best], (w, h), interpolation=cv2.INTER_LINEAR)
        return m > 0.0


class GroundedSam:
    """Grounding DINO's best box for the object's name, refined to a mask by SAM 2 (paper Sec. III-B)."""

    name = "grounding-dino+sam2"

    def __init__(self, detector: GroundingDino, segmenter: Sam2):
        self.detector, self.segmenter = detector, segmenter
        self.last_box: np.ndarray | None = None
        self.last_score: float | None = None

    @classmethod
    def from_models_dir(cls, models_dir: str | Path | None = None, box_threshold: float = 0.35) -> "GroundedSam":
        from d2f.flow.models import model_path

        return cls(GroundingDino(model_path("grounding-dino", models_dir), box_threshold), Sam2(model_path("sam2", models_dir)))

    def localize(self, rgb: np.ndarray, object_name: str = "") -> np.ndarray:
        box, score = self.detector.detect(rgb, object_name)
        self.last_box, self.last_score = box, score
        m = self.segmenter.segment(rgb, box=box)
        if not m.any():
            raise ValueError(f"SAM 2 returned an empty mask for the box {np.round(box, 1).tolist()} of {object_name!r}")
        return m


# --- from what a person gives a robot: a click or a box, grown on D0 (issue 12) -----------------------
def support_plane(points: np.ndarray, *, up=(0.0, 0.0, 1.0), max_angle_deg: float = 20.0, threshold: float = 0.006,
                  seed: int = 0):
    """The supporting surface (table, floor, board) among D0's points (N, 3) [m, robot frame]: the
    largest RANSAC plane whose normal lies within ``max_angle_deg`` of ``up`` (PCL, `d2f.cloud.fit_plane`),
    its normal oriented up. None when no such plane has ≥ 3 inliers."""
    from d2f import cloud

    pts = np.ascontiguousarray(points, dtype=np.float64)
    if len(pts) < 3:
        return None
    fit = cloud.fit_plane(pts, distance_threshold=threshold, max_iterations=500, seed=seed, axis=np.asarray(up, float),
                          max_angle_deg=max_angle_deg)
    return fit if len(fit.inliers) >= 3 else None


class DepthRegion:
    """The object under a click (u, v) or inside a box, grown over I0's depth (issue 12).

    What a person gives a robot — one pixel on the object, or a box around it — becomes the object's
    mask by depth-aware region growing: D0 is back-projected (``camera``), the supporting plane (the
    table) found by RANSAC and removed (points within ``above_m`` of it), and the region grows from the
    click (from the box's most central object pixel) over 4-connected pixels whose depth steps by less
    than ``step_m`` (4 cm: a drawer standing out of its cabinet stays one object; objects apart on the
    table are parted by the plane). A box also bounds the region. Pixels without
    depth inside the grown region's outline are filled (holes), small specks removed. ``info`` says
    what was found (plane, area). ValueError for a click outside the image or without depth, on the
    supporting surface, or a box with no object pixel.
    """

    name = "depth-region"

    def __init__(self, depth: np.ndarray, camera, *, point: Sequence[float] | None = None, box: Sequence[float] | None = None,
                 above_m: float = 0.005, step_m: float = 0.04, up=(0.0, 0.0, 1.0)):
        if (point is None) == (box is None):
            raise ValueError("DepthRegion takes either a point (u, v) or a box (x0, y0, x1, y1)")
        self.depth = np.asarray(depth, dtype=np.float32)
        self.camera = camera
        self.point = None if point is None else np.asarray(point, dtype=np.float64).ravel()
        self.box = None if box is None else np.asarray(box, dtype=np.float64).ravel()
        if self.point is not None and (self.point.shape != (2,) or not np.isfinite(self.point).all()):
            raise ValueError(f"expected a point as 2 numbers u v [px], got {self.point.tolist()}")
        if self.box is not None and (self.box.shape != (4,) or not np.isfinite(self.box).all()):
            raise ValueError(f"expected a box as 4 numbers x0 y0 x1 y1 [px], got {self.box.tolist()}")
        self.above_m, self.step_m, self.up = float(above_m), float(step_m), np.asarray(up, float)
        self.info: dict = {}

    def _height(self):
        """Height of every pixel above the supporting plane [m] (NaN without depth), and the plane."""
        h, w = self.depth.shape
        v, u = np.mgrid[0:h, 0:w]
        ok = self.depth > 0
        pc = self.camera.backproject(np.stack([u[ok], v[ok]], axis=1).astype(np.float64), self.depth[ok])
        pr = self.camera.cam_to_robot(pc)
        sub = pr[:: max(1, len(pr) // 60000)]
        plane = support_plane(sub, up=self.up)
        height = np.full((h, w), np.nan)
        height[ok] = np.inf if plane is None else pr @ np.asarray(plane.normal) + float(plane.offset)
        return height, plane

    def localize(self, rgb: np.ndarray, object_name: str = "") -> np.ndarray:
        h, w = self.depth.shape
        if rgb.shape[:2] != (h, w):
            raise ValueError(f"expected I0 of D0's size {w}x{h}, got {rgb.shape[1]}x{rgb.shape[0]}")
        height, plane = self._height()
        above = np.isfinite(height) & (height > self.above_m)
        allowed = above.copy()
        if self.box is not None:
            x0, y0, x1, y1 = np.round(self.box).astype(int)
            x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, w), min(y1, h)
            if x1 - x0 < 2 or y1 - y0 < 2:
                raise ValueError(f"the box {self.box.tolist()} covers no part of the {w}x{h} image (or under 2 px)")
            inbox = np.zeros((h, w), bool)
            inbox[y0:y1, x0:x1] = True
            allowed &= inbox
            if not allowed.any():
                raise ValueError(f"the box {self.box.tolist()} holds no pixel above the supporting surface")
            dist = cv2.distanceTransform(np.pad(allowed, 1).astype(np.uint8), cv2.DIST_L2, 5)[1:-1, 1:-1]
            v0, u0 = np.unravel_index(int(np.argmax(dist)), dist.shape)
        else:
            u, v = self.point
            if not (0 <= u < w and 0 <= v < h):
                raise ValueError(f"the point ({u:g}, {v:g}) lies outside the {w}x{h} image")
            u0, v0 = int(u), int(v)
            if self.depth[v0, u0] <= 0:
                raise ValueError(f"the point ({u:g}, {v:g}) is on a pixel without depth in D0")
            if not above[v0, u0]:
                raise ValueError(f"the point ({u:g}, {v:g}) is on the supporting surface "
                                 f"({1000 * height[v0, u0]:.1f} mm above its plane), not on an object")
        # region growing over depth-continuous pixels, the table and the outside of the box walled off
        img = np.where(allowed, self.depth, 0.0).astype(np.float32)
        ff = np.zeros((h + 2, w + 2), np.uint8)
        ff[1:-1, 1:-1] = (~allowed).astype(np.uint8)
        flags = 4 | cv2.FLOODFILL_MASK_ONLY | (1 << 8)
        cv2.floodFill(img, ff, (int(u0), int(v0)), 0, self.step_m, self.step_m, flags)
        region = (ff[1:-1, 1:-1] == 1) & allowed
        # holes without depth inside the outline (specular spots, edges), specks off
        m = region.astype(np.uint8)
        m = cv2.morphologyEx(m, cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8))
        cnts, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        filled = np.zeros_like(m)
        cv2.drawContours(filled, cnts, -1, 1, -1)
        mask = _largest_component(filled.astype(bool), region)
        mask &= ~(np.isfinite(height) & (height <= self.above_m))  # never the table itself
        if mask.sum() < 20:
            raise ValueError(f"the object under {'the point' if self.point is not None else 'the box'} covers only "
                             f"{int(mask.sum())} pixels of D0: too small to track (need ≥ 20)")
        self.info = {"seed_px": [int(u0), int(v0)], "area_px": int(mask.sum()),
                     "support_plane": None if plane is None else {"normal": np.round(np.asarray(plane.normal), 5).tolist(),
                                                                  "offset": round(float(plane.offset), 5),
                                                                  "inliers": int(len(plane.inliers))}}
        return mask
