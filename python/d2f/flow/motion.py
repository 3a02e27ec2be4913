"""The real-video tracker (issue 13): point flow, an object motion model that carries what the flow
loses, appearance checks, re-acquisition, and the camera's motion from the background.

Generated videos defeat a plain frame-to-frame tracker in three ways: motion blur and the hand break
the forward–backward check (a chained tracker then drops the point for good), the flow of a point
under the hand follows the hand, and a point that lost the object is left on the background, looking
seen. :class:`MotionTracker` keeps every point alive and decides, frame by frame, whether it is *seen*:

1. **Flow.** Pyramidal Lucas–Kanade forward and backward between consecutive frames on grey images
   whose long side is ``long_side`` px (``flow="lk"``, the default), or OpenCV DIS dense flow
   (Kroeger et al., ECCV 2016) sampled at the points (``flow="dis"``). On the fixture clips LK's
   point flow was the more accurate of the two under this model (bench/real_videos.py).
2. **Support.** Besides the queries, a grid of about ``support`` points on the object (inside its
   frame-0 mask when one is given, else inside the queries' convex hull) gives every point
   neighbours; the neighbours are fixed at frame 0 (the ``neighbours`` nearest), as on a body's surface.
3. **Local motion model.** Per point, a weighted affine fit of its neighbours' flow (those seen and
   passing the forward–backward check, after a median pre-selection that drops neighbours moving
   unlike the rest; a ridge toward a pure translation when they are nearly collinear) predicts where
   the point goes. Without such neighbours: a RANSAC similarity of all seen object points when at
   least ``carry_share`` of them are seen (a few survivors on a hand must not drag the rest); else the
   background's homography (the object rests in the scene).
4. **Seen or carried.** A point is seen at frame t when its forward–backward error is below
   ``fb_px`` (+ ``fb_rel`` × its motion, for blur), its flow agrees with the model's prediction
   within ``consistency_px`` (+ ``consistency_rel`` × the predicted motion), it is inside the image,
   its colour (mean CIELAB of a 5×5 patch, lightness weighted by a half) is within ``colour_de`` of
   its last seen colour and within ``colour_drift`` × ``colour_de`` of its frame-0 colour (an object's
   colour changes slowly as it turns; a point that slid onto the background or a hand jumps), and, with ``hand_mask``, the patch is not skin (most of it)
   where the point's own frame-0 patch had none (Chai & Ngan's YCrCb rule). A point that was not seen the frame before must also match its reference patch
   (normalised cross-correlation ≥ ``ncc_reacquire``, a textured patch: a flat one matches any flat
   surface), have at least two neighbours seen with it (a point does not come back alone), and is
   reported only after ``confirm`` frames seen in a row. A seen point moves with the
   flow; any other is carried by the model and reported occluded (TAP-Vid's convention: an occluded
   point's position is the tracker's estimate). The reference patch is the last seen one.
5. **The body** (an option, off by default). With ``body_share`` (e.g. 0.6), a RANSAC homography
   from the frame-0 positions of the points seen at t to their positions at t: when at least that
   share of them (and 8) are its inliers, a carried point that was an inlier when last seen, and
   whose local model has no seen neighbours left, is put where it maps the point's frame-0 position
   (anchored at frame 0: no drift accumulates while a whole region is carried). On the fixture clips
   it helps a little (δ_avg 74.2 → 75.0, AJ 55.9 → 56.8, the drawer keeps 3 of its 4 end points
   instead of 2; bench/real_videos.py), but on the simulated bread it moves a few re-found points by
   5 px (1–2 cm in 3D) and a marginal oracle run (Bread in Bowl, seed 0) then loses the bread: a
   plane's homography misplaces points of a turning 3D body. Off until that is understood.
6. **Re-acquisition.** Every ``search_every`` frames each carried point searches its reference patch
   within ``search_px`` of the model's estimate (``cv2.matchTemplate``, normalised correlation); a
   match ≥ ``ncc_reacquire`` that the matches of its carried neighbours agree with (``agree_px``)
   moves it there, a candidate the checks of 4 must then confirm. Only a point the model still
   knows where to look for comes back (validated by the motion model, as the issue asks): one carried
   by seen neighbours, by the seen object's similarity or by the body — or, with none of those, one
   that was at rest when last seen (moving at most ``anchor_px`` px per frame against the camera:
   an object resting under a passing hand). A point lost while it moved with nothing left to follow
   stays occluded: on the microwave clips the door's free edge, lost as the door swings shut, came
   back on the counter's edge that then stood where it had been (``anchor_px=None``: the old rule).
7. **Camera motion.** The flow on a grid of about ``background`` pixels (outside the object's current
   region, dilated by half its size, and off a hand: skin now where there was none at frame 0) gives a
   RANSAC homography per step, taken when at least half of those pixels agree with it (else something
   moving through the background made it, and the camera stood); their product, frame 0 → t, is
   checked against frame 0 and restarts at the identity where the still camera explains frame t's
   textured background clearly better (`_background_explained`: a hand that carried the grid for a
   few steps leaves a product that explains nothing). It is in ``diagnostics["camera_homographies"]``
   (used by `d2f.flow.health`'s camera check) and carries points without object support. ``diagnostics["appearance_change"]`` (T,) is, per frame,
   the share of the points seen before and followed by the flow whose colour left their frame-0 colour
   there (no hand over them): an object that changes appearance in place (the morphing check's evidence,
   which the colour test otherwise hides by calling those points occluded).

Positions are full-resolution pixels throughout; ``diagnostics`` also holds per-frame counts (seen
queries, re-acquired, background points, corrected) and the time.
"""

from __future__ import annotations

import time

import cv2
import numpy as np

from d2f.flow.dis import _PRESETS, bilinear

__all__ = ["MotionTracker"]

LAB_WEIGHTS = np.array([0.5, 1.0, 1.0], np.float32)  # the colour test's weights on ΔL*, Δa*, Δb*


def point_patches(img: np.ndarray, pts: np.ndarray, r: int) -> np.ndarray:
    """(m, 2r+1, 2r+1[, c]) patches of ``img`` centred on the pixels nearest ``pts`` (m×2) (x, y),
    edges clamped (NaN points read pixel 0)."""
    h, w = img.shape[:2]
    off = np.arange(-r, r + 1)
    c = np.round(np.nan_to_num(pts)).astype(np.int64)
    ys = np.clip(c[:, 1, None] + off[None], 0, h - 1)
    xs = np.clip(c[:, 0, None] + off[None], 0, w - 1)
    return img[ys[:, :, None], xs[:, None, :]]


def to_lab(rgb: np.ndarray) -> np.ndarray:
    """uint8 RGB (any leading shape, last axis 3) → float32 CIELAB (L* 0–100, a*, b* centred on 0)."""
    return cv2.cvtColor(rgb, cv2.COLOR_RGB2LAB).astype(np.float32) * np.array([100 / 255, 1, 1], np.float32) - [0, 128, 128]


def _masked_median(d: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Per row, the median over axis 1 of ``d`` (N, K, c) where ``valid`` (N, K): NaN where none."""
    x = np.where(valid[..., None], d, np.inf)
    x = np.sort(x, axis=1)
    cnt = valid.sum(axis=1)
    lo = np.maximum((cnt - 1) // 2, 0)
    hi = np.maximum(cnt // 2, 0)
    rows = np.arange(len(d))
    m = 0.5 * (x[rows, lo] + x[rows, hi])
    m[cnt == 0] = np.nan
    return m


TEXTURE_GRADIENT = 40.0  # 3x3 Sobel magnitude [grey levels]: background texture that shows a camera's motion


def _background_explained(g0: np.ndarray, cur: np.ndarray, Hw: np.ndarray, region: np.ndarray, tex0: np.ndarray,
                          margin: float = 0.8, min_pixels: int = 50) -> bool:
    """Whether the camera motion ``Hw`` (3, 3; working px, frame 0 → now) may stand: False when the
    still camera explains the grey image ``cur`` clearly better — the median absolute grey difference
    to frame 0 ``g0`` over the textured background (``tex0`` at frame 0 or where ``Hw`` moves it,
    outside ``region``, inside the moved frame) under ``margin`` × that of frame 0 moved by ``Hw``.
    With fewer than ``min_pixels`` such pixels there is nothing to judge by and it stands."""
    h, w = g0.shape
    corners = np.array([[0, 0, 1], [w, 0, 1], [0, h, 1], [w, h, 1]], np.float64) @ np.asarray(Hw).T
    with np.errstate(all="ignore"):
        shift = np.abs(corners[:, :2] / corners[:, 2:3] - [[0, 0], [w, 0], [0, h], [w, h]]).max()
    if shift < 0.5:  # under half a pixel: nothing to tell apart
        return True
    pred = cv2.warpPerspective(g0, Hw, (w, h), flags=cv2.INTER_LINEAR)
    code = cv2.warpPerspective(tex0.astype(np.uint8) + 1, Hw, (w, h), flags=cv2.INTER_NEAREST)  # 0 outside, 2 textured
    m = (tex0 | (code == 2)) & (code > 0) & ~region
    m[1::2] = False  # every other pixel is plenty for a median
    m[:, 1::2] = False
    if int(m.sum()) < min_pixels:
        return True
    c = cur[m].astype(np.int16)
    moved = float(np.median(np.abs(pred[m].astype(np.int16) - c)))
    still = float(np.median(np.abs(g0[m].astype(np.int16) - c)))
    return not still < margin * moved


def _hull_mask(points: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    m = np.zeros(shape, np.uint8)
    if len(points) >= 3:
        hull = cv2.convexHull(np.round(points).astype(np.int32))
        cv2.fillConvexPoly(m, hull, 1)
    return m.astype(bool)


class MotionTracker:
    """Point flow + a local object motion model + appearance checks (a ``Tracker``; see the module).

    ``long_side`` [px]: the working resolution's long side; ``preset``: DIS preset (``"fast"``,
    ``"medium"``, ``"ultrafast"``); ``support``: about how many support points to add on the object;
    ``neighbours``: neighbours per point; ``patch``: reference patch side [working px, odd].
    ``max_search``: the most carried points that search for their patch at one frame (they take
    turns). ``body_share``: the inlier share of the body homography above which it carries the
    carried points (None: the local model only). ``anchor_px``: the motion [px/frame, against the
    camera] above which a point lost without a model may not come back (None: it may). Thresholds in full-resolution px. ``track(..., mask=M)`` takes the object's frame-0 mask
    (``takes_mask``) for the support points and the background. The same video and queries always
    give the same tracks.
    """

    name = "d2f-motion"
    takes_mask = True

    def __init__(self, long_side: int = 640, preset: str = "fast", *, fb_px: float = 2.0, fb_rel: float = 0.1,
                 consistency_px: float = 2.5, consistency_rel: float = 0.25, ncc_seen: float = 0.0,
                 ncc_reacquire: float = 0.75, patch: int = 9, support: int = 300, neighbours: int = 10,
                 search_every: int = 3, search_px: float = 40.0, agree_px: float = 4.0,
                 colour_de: float = 18.0, confirm: int = 3, hand_mask: bool = True, background: int = 150,
                 flow: str = "lk", lk_win: int = 15, carry_share: float = 0.2, ncc_renew: float = 0.0,
                 max_search: int = 256, colour_drift: float = 1.5,
                 body_share: float | None = None, anchor_px: float | None = 1.0):
        if flow not in ("lk", "dis"):
            raise ValueError(f"expected flow 'lk' or 'dis', got {flow!r}")
        self.flow, self.lk_win, self.carry_share, self.ncc_renew = flow, int(lk_win), float(carry_share), float(ncc_renew)
        self.max_search = max(1, int(max_search))
        self.colour_drift = float(colour_drift)
        if body_share is not None and not 0.0 < body_share <= 1.0:
            raise ValueError(f"expected body_share in (0, 1] or None (no body model), got {body_share}")
        self.body_share = None if body_share is None else float(body_share)
        if anchor_px is not None and not (np.isfinite(anchor_px) and anchor_px > 0):
            raise ValueError(f"expected anchor_px > 0 px or None, got {anchor_px}")
        self.anchor_px = None if anchor_px is None else float(anchor_px)
        if preset not in _PRESETS:
            raise ValueError(f"expected preset one of {sorted(_PRESETS)}, got {preset!r}")
        if long_side < 16:
            raise ValueError(f"expected long_side ≥ 16 px, got {long_side}")
        if patch < 3 or patch % 2 == 0:
            raise ValueError(f"expected an odd patch side ≥ 3, got {patch}")
        for k, v in {"fb_px": fb_px, "consistency_px": consistency_px, "search_px": search_px}.items():
            if not np.isfinite(v) or v <= 0:
                raise ValueError(f"expected {k} > 0 px, got {v}")
        if neighbours < 3:
            raise ValueError(f"expected neighbours ≥ 3, got {neighbours}")
        if lk_win < 3:
            raise ValueError(f"expected lk_win ≥ 3 px, got {lk_win}")
        if support < 0 or background < 0 or search_every < 0:
            raise ValueError(f"expected support, background and search_every ≥ 0, got {support}, {background}, {search_every}")
        for k, v in {"ncc_reacquire": ncc_reacquire, "ncc_seen": ncc_seen, "ncc_renew": ncc_renew}.items():
            if not -1.0 <= v <= 1.0:
                raise ValueError(f"expected {k} in [-1, 1], got {v}")
        if not np.isfinite(colour_de) or colour_de < 0 or not 0.0 <= carry_share <= 1.0:
            raise ValueError(f"expected colour_de ≥ 0 (0: off) and carry_share in [0, 1], got {colour_de}, {carry_share}")
        self.long_side, self.preset = int(long_side), preset
        self.fb_px, self.fb_rel = float(fb_px), float(fb_rel)
        self.consistency_px, self.consistency_rel = float(consistency_px), float(consistency_rel)
        self.ncc_seen, self.ncc_reacquire = float(ncc_seen), float(ncc_reacquire)
        self.patch, self.support, self.neighbours = int(patch), int(support), int(neighbours)
        self.search_every, self.search_px, self.background = int(search_every), float(search_px), int(background)
        self.agree_px = float(agree_px)
        self.colour_de, self.confirm, self.hand_mask = float(colour_de), max(1, int(confirm)), bool(hand_mask)
        self.diagnostics: dict = {}

    def params(self) -> dict:
        return {k: getattr(self, k) for k in ("long_side", "preset", "fb_px", "fb_rel", "consistency_px",
                                              "consistency_rel", "ncc_seen", "ncc_reacquire", "patch", "support",
                                              "neighbours", "search_every", "search_px", "agree_px", "colour_de", "confirm", "hand_mask", "background", "flow", "lk_win", "carry_share", "ncc_renew", "max_search", "colour_drift", "body_share", "anchor_px")}

    # ---- set-up -------------------------------------------------------------------------------------

    def _support_points(self, q: np.ndarray, ok: np.ndarray, mask: np.ndarray | None, H: int, W: int) -> np.ndarray:
        region = np.asarray(mask, bool) if mask is not None else _hull_mask(q[ok], (H, W))
        if region.sum() < 16:
            return np.zeros((0, 2))
        size = float(np.sqrt(region.sum()))
        r = max(1, int(0.03 * size))
        er = cv2.erode(region.astype(np.uint8), cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))).astype(bool)
        if er.sum() >= 16:
            region = er
        step = max(2.0, np.sqrt(region.sum() / max(self.support, 1)))
        vv, uu = np.mgrid[step / 2:H:step, step / 2:W:step]
        uu, vv = uu.ravel(), vv.ravel()
        keep = region[np.clip(np.round(vv).astype(int), 0, H - 1), np.clip(np.round(uu).astype(int), 0, W - 1)]
        return np.stack([uu[keep], vv[keep]], axis=1)

    def _neighbour_table(self, p0: np.ndarray, k: int) -> np.ndarray:
        """(N, k) indices of each point's k nearest others at frame 0 (−1 pads a short table)."""
        N = len(p0)
        k = min(k, N - 1)
        if k <= 0:
            return np.full((N, 1), -1)
        out = np.empty((N, k), np.int64)
        for s in range(0, N, 512):  # blocks bound the distance matrix's memory
            d = np.linalg.norm(p0[s:s + 512, None] - p0[None], axis=2)
            d[np.arange(d.shape[0]), np.arange(s, s + d.shape[0])] = np.inf
            idx = np.argpartition(d, k - 1, axis=1)[:, :k]
            out[s:s + 512] = np.take_along_axis(idx, np.argsort(np.take_along_axis(d, idx, axis=1), axis=1), axis=1)
        return out

    # ---- patches ------------------------------------------------------------------------------------

    def _patches(self, img: np.ndarray, pts_w: np.ndarray) -> np.ndarray:
        """(m, P, P) float32 patches of ``img`` around ``pts_w`` [working px] (edges clamped)."""
        return point_patches(img, pts_w, self.patch // 2).astype(np.float32)

    @staticmethod
    def _ncc(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Normalised cross-correlation of patch stacks; flat patches (σ < 3 grey levels) compare by
        their means instead (1 when within 12 grey levels, else 0)."""
        a = a.reshape(len(a), -1)
        b = b.reshape(len(b), -1)
        am, bm = a.mean(axis=1, keepdims=True), b.mean(axis=1, keepdims=True)
        ac, bc = a - am, b - bm
        sa, sb = np.sqrt((ac * ac).mean(axis=1)), np.sqrt((bc * bc).mean(axis=1))
        flat = (sa < 3.0) | (sb < 3.0)
        ncc = (ac * bc).mean(axis=1) / np.maximum(sa * sb, 1e-6)
        same_mean = np.abs(am - bm).ravel() < 12.0
        return np.where(flat, np.where((sa < 3.0) & (sb < 3.0) & same_mean, 1.0, 0.0), ncc)

    # ---- the motion model ---------------------------------------------------------------------------

    def _predict(self, p: np.ndarray, disp: np.ndarray, reliable: np.ndarray, nbr: np.ndarray,
                 fallback: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Predicted displacement (N, 2) of every point from its reliable neighbours' flow: a weighted
        affine fit (median pre-selection, ridge toward translation), else ``fallback`` (N, 2); and
        (N,) whether the fit had at least three neighbours."""
        N, K = nbr.shape
        valid = (nbr >= 0)
        j = np.where(valid, nbr, 0)
        valid &= reliable[j]
        d = np.where(valid[..., None], disp[j], np.nan)                       # (N, K, 2)
        cnt = valid.sum(axis=1)
        med = _masked_median(d, valid)                                        # (N, 2), NaN where none
        dev = np.linalg.norm(d - med[:, None], axis=2)
        tol = 1.0 + 0.3 * np.linalg.norm(np.nan_to_num(med), axis=1)
        w = (valid & (np.nan_to_num(dev, nan=np.inf) <= tol[:, None])).astype(np.float64)
        # the affine fit in coordinates relative to the point: disp ≈ t + L · (x_j − x_i)
        rel = p[j] - p[:, None]                                               # (N, K, 2)
        X = np.concatenate([np.ones((N, K, 1)), rel], axis=2)                # (N, K, 3)
        scale = np.maximum(np.sqrt((w[..., None] * rel ** 2).sum(axis=(1, 2)) / np.maximum(w.sum(axis=1), 1)), 1.0)
        lam = 0.5 * np.array([0.0, 1.0, 1.0])[None] * (scale ** 2)[:, None]   # ridge on the linear part only
        A = np.einsum("nk,nka,nkb->nab", w, X, X) + lam[:, :, None] * np.eye(3)[None] + 1e-9 * np.eye(3)[None]
        b = np.einsum("nk,nka,nkc->nac", w, X, np.nan_to_num(d))
        sol = np.linalg.solve(A, b)                                           # (N, 3, 2)
        pred = sol[:, 0, :]
        nw = w.sum(axis=1)
        pred = np.where((nw >= 3)[:, None], pred, np.where((cnt >= 1)[:, None], np.nan_to_num(med), fallback))
        return pred, nw >= 3

    # ---- tracking -----------------------------------------------------------------------------------

    def track(self, frames: np.ndarray, queries: np.ndarray, progress: bool = False,
              mask: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``frames`` (T×H×W×3 uint8 RGB), ``queries`` (n×2) (u, v) [px] on frame 0, optionally the
        object's frame-0 ``mask`` (H×W) → tracks (T×n×2) [px; the model's estimate where occluded, NaN
        for a query that never started] and visible (T×n) bool."""
        frames = np.asarray(frames)
        if frames.ndim != 4 or frames.shape[-1] != 3 or frames.dtype != np.uint8:
            raise ValueError(f"expected frames as T×H×W×3 uint8 RGB, got shape {frames.shape} and dtype {frames.dtype}")
        T, H, W = frames.shape[:3]
        q = np.asarray(queries, dtype=np.float64).reshape(-1, 2)
        n = len(q)
        if mask is not None:
            mask = np.asarray(mask, bool)
            if mask.shape != (H, W):
                raise ValueError(f"expected the object mask of the frames' size {H}x{W}, got {mask.shape}")
        ok0 = np.all(np.isfinite(q), axis=1) & (q[:, 0] >= 0) & (q[:, 0] <= W - 1) & (q[:, 1] >= 0) & (q[:, 1] <= H - 1)
        if not ok0.any():  # nothing to follow: every query invalid throughout
            self.diagnostics = {"camera_homographies": np.tile(np.eye(3), (T, 1, 1)), "appearance_change": np.zeros(T),
                                "num_support": 0, "counts": {}, "time_s": 0.0}
            return np.full((T, n, 2), np.nan), np.zeros((T, n), bool)
        t_start = time.perf_counter()
        self._turn = 0  # the re-acquisition's turn order restarts: the same video tracks the same
        sup = self._support_points(q, ok0, mask, H, W)
        P = np.concatenate([np.where(ok0[:, None], q, 0.0), sup])             # all tracked points
        N = len(P)
        started = np.concatenate([ok0, np.ones(len(sup), bool)])
        nbr = self._neighbour_table(P, self.neighbours)
        nbr = np.where(started[np.maximum(nbr, 0)] & (nbr >= 0), nbr, -1)

        s = min(1.0, self.long_side / max(H, W))
        size = (max(1, round(W * s)), max(1, round(H * s)))
        scale = np.array([size[0] / W, size[1] / H])
        dis = cv2.DISOpticalFlow_create(_PRESETS[self.preset])
        lk = dict(winSize=(self.lk_win, self.lk_win), maxLevel=3, minEigThreshold=1e-4, flags=cv2.OPTFLOW_LK_GET_MIN_EIGENVALS,
                  criteria=(cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 20, 0.03))

        def gray(rgb):
            g = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
            return g if size == (W, H) else cv2.resize(g, size, interpolation=cv2.INTER_AREA)

        region0 = mask if mask is not None else _hull_mask(P[started], (H, W))
        obj_size = float(np.sqrt(max(region0.sum(), 1)))
        # background grid (working px) and the dilation that keeps it off the object and the hand near it
        bg_step = max(4.0, np.sqrt(size[0] * size[1] / max(self.background, 1)))
        gv, gu = np.mgrid[bg_step / 2:size[1]:bg_step, bg_step / 2:size[0]:bg_step]
        bg_grid = np.stack([gu.ravel(), gv.ravel()], axis=1).astype(np.float32)
        dil = max(3, int(0.5 * obj_size * s))

        tracks = np.full((T, N, 2), np.nan)
        visible = np.zeros((T, N), bool)
        tracks[0] = P
        visible[0] = started
        cam_H = np.tile(np.eye(3), (T, 1, 1))
        S_work = np.diag([scale[0], scale[1], 1.0])                           # full-resolution → working px
        S_full = np.linalg.inv(S_work)
        counts = {"seen": [int(started[:n].sum())], "reacquired": [0], "background": [0]}

        shrunk: dict[int, np.ndarray] = {}  # frame index → its RGB at working size (the last two)

        def colour(t, pts_w, lab: bool = True):
            # mean CIELAB colour of a 5×5 working-px patch per point of frame t (the point's own
            # colour; None without ``lab``) and the share of the patch that is skin
            if t not in shrunk:
                if len(shrunk) >= 2:
                    shrunk.pop(min(shrunk))
                shrunk[t] = frames[t] if size == (W, H) else cv2.resize(frames[t], size, interpolation=cv2.INTER_AREA)
            patch = np.ascontiguousarray(point_patches(shrunk[t], pts_w, 2).reshape(-1, 25, 3))
            ycc = cv2.cvtColor(patch, cv2.COLOR_RGB2YCrCb)
            # skin: Chai & Ngan's YCrCb rule (Cr 133–173, Cb 77–127) on most of the patch
            skin = ((ycc[..., 1] >= 133) & (ycc[..., 1] <= 173) & (ycc[..., 2] >= 77) & (ycc[..., 2] <= 127)).mean(axis=1)
            return (to_lab(patch).mean(axis=1) if lab else None), skin

        prev = gray(frames[0])
        g0 = prev                                                              # frame 0, working px
        gx, gy = cv2.Sobel(g0, cv2.CV_32F, 1, 0, ksize=3), cv2.Sobel(g0, cv2.CV_32F, 0, 1, ksize=3)
        tex0 = np.hypot(gx, gy) >= TEXTURE_GRADIENT                           # where a camera's motion would show
        ref = self._patches(prev, P * scale)                                   # last seen patch per point
        colour0, skin0 = colour(0, P * scale)                                  # its colour at frame 0
        bg_skin0 = colour(0, bg_grid, lab=False)[1] >= 0.2 if self.hand_mask else None  # skin-like background at frame 0
        colour_last = colour0.copy()                                           # its last seen colour
        skin0 = skin0 >= 0.2  # a point with any skin-like colour at frame 0 is not judged by the hand test
        streak = started.astype(np.int64)                                      # frames seen in a row
        corrected = np.zeros(T, np.int64)
        change = np.zeros(T)                                                   # share recoloured in place
        n_started = int(started.sum())
        seen = started.copy()
        candidate = np.zeros(N, bool)                                         # re-found by search, to confirm
        member = started.copy()                                               # moved with the body when last seen
        moving = np.zeros(N, bool)                                            # moving (not with the camera) when last seen
        anchored = started.copy()
        body_used = np.zeros(T, bool)
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=T - 1, desc="track (d2f-motion)", unit="frame", leave=False)
        for t in range(1, T):
            cur = gray(frames[t])
            p = tracks[t - 1]
            pw = np.where(np.isfinite(p), p, 0.0) * scale
            if self.flow == "dis":
                fwd = dis.calc(prev, cur, None)
                bwd = dis.calc(cur, prev, None)
                disp = bilinear(fwd, pw) / scale
                p1 = p + disp
                back = bilinear(bwd, p1 * scale) / scale
                fb = np.linalg.norm(p1 + back - p, axis=1)
            else:  # pyramidal Lucas–Kanade on the points (and the background grid), forward and backward
                # the background grid goes forward only: its homography's RANSAC rejects what LK got wrong
                allp = np.concatenate([pw, bg_grid.astype(np.float64)]).astype(np.float32).reshape(-1, 1, 2)
                q1, st1, _ = cv2.calcOpticalFlowPyrLK(prev, cur, allp, None, **lk)
                qb, st2, _ = cv2.calcOpticalFlowPyrLK(cur, prev, q1[:N], None, **lk)
                q1, qb = q1.reshape(-1, 2).astype(np.float64), qb.reshape(-1, 2).astype(np.float64)
                okl = (st1.ravel()[:N] == 1) & (st2.ravel() == 1)
                fb = np.where(okl, np.linalg.norm(qb - pw, axis=1), np.inf) / scale.mean()
                disp = (q1[:N] - pw) / scale
                p1 = p + disp
                bg_disp = np.where((st1.ravel()[N:] == 1)[:, None], q1[N:] - bg_grid, np.nan)
            mag = np.linalg.norm(disp, axis=1)
            fb_ok = fb <= self.fb_px + self.fb_rel * mag
            inside = (p1[:, 0] >= 0) & (p1[:, 0] <= W - 1) & (p1[:, 1] >= 0) & (p1[:, 1] <= H - 1)

            # the camera: a homography of the background's flow, off the object's current region
            obj_now = np.zeros((size[1], size[0]), np.uint8)
            vis_pts = p[seen & started] if (seen & started).sum() >= 3 else p[started]
            if len(vis_pts) >= 3:
                cv2.fillConvexPoly(obj_now, cv2.convexHull(np.round(vis_pts * scale).astype(np.int32)), 1)
            obj_now = cv2.dilate(obj_now, np.ones((3, 3), np.uint8), iterations=dil).astype(bool)
            gi = np.round(bg_grid).astype(int)
            bgk = ~obj_now[np.clip(gi[:, 1], 0, size[1] - 1), np.clip(gi[:, 0], 0, size[0] - 1)]
            if bg_skin0 is not None:  # nor a hand that has come into the background (skin where there was none)
                bgk &= ~((colour(t - 1, bg_grid, lab=False)[1] >= 0.6) & ~bg_skin0)
            Hs = np.eye(3)
            if self.flow != "dis":
                bgk &= np.all(np.isfinite(bg_disp), axis=1)
            if bgk.sum() >= 12:
                src = bg_grid[bgk]
                dst = src + (bilinear(fwd, src.astype(np.float64)) if self.flow == "dis" else bg_disp[bgk]).astype(np.float32)
                Hm, inl = cv2.findHomography(src, dst, cv2.RANSAC, 1.0)
                # the camera moves the whole background: a homography that half of it does not agree
                # with is something moving through it (a hand, a swinging part), and the camera stood
                if Hm is not None and np.all(np.isfinite(Hm)) and int(inl.sum()) >= max(8, 0.5 * len(src)):
                    Hs = S_full @ Hm @ S_work                                  # full-resolution pixels
                counts["background"].append(int(bgk.sum()))
            else:
                counts["background"].append(0)
            cam_H[t] = Hs @ cam_H[t - 1]
            if not np.array_equal(cam_H[t], np.eye(3)):
                # the camera's chain, anchored at frame 0: of "moved by cam_H[t]" and "stood still", the
                # one that explains frame t's textured background better (a hand that swept through the
                # background grid for a few steps leaves a chain that explains nothing)
                if not _background_explained(g0, cur, S_work @ cam_H[t] @ S_full, obj_now, tex0):
                    Hs = np.linalg.inv(cam_H[t - 1])
                    cam_H[t] = np.eye(3)

            # fallbacks: a similarity of all seen object points, else the background's motion
            ph = np.concatenate([p, np.ones((N, 1))], axis=1) @ Hs.T
            fallback = ph[:, :2] / ph[:, 2:3] - p
            reliable = seen & fb_ok & started
            # (only with a fifth of the object behind it: a few survivors on the hand must not drag the rest)
            cam_fallback = fallback
            object_fallback = False
            if reliable.sum() >= max(6, self.carry_share * started.sum()):
                A, _ = cv2.estimateAffinePartial2D(p[reliable].astype(np.float32), p1[reliable].astype(np.float32),
                                                   method=cv2.RANSAC, ransacReprojThreshold=2.0)
                if A is not None:
                    fallback = p @ A[:, :2].T + A[:, 2] - p
                    object_fallback = True
            pred, local_ok = self._predict(p, disp, reliable, nbr, fallback)
            pmag = np.linalg.norm(pred, axis=1)
            consistent = np.linalg.norm(disp - pred, axis=1) <= self.consistency_px + self.consistency_rel * pmag

            flow_ok = fb_ok & consistent & inside & started
            flat_ref = ref.reshape(N, -1).std(axis=1) < 3.0
            ncc = np.zeros(N)
            if flow_ok.any():
                idx = np.nonzero(flow_ok)[0]
                ncc[idx] = self._ncc(self._patches(cur, p1[idx] * scale), ref[idx])
            thr = np.where(seen, self.ncc_seen, self.ncc_reacquire)
            now = flow_ok & (ncc >= thr)
            # a flat patch is no evidence that a point came back (it matches any flat surface)
            now &= seen | candidate | ~flat_ref
            # the object keeps its colour: a point that slid onto the background or the hand does not
            # and a hand over a point (skin where the point's own colour was not) hides it
            held = (seen & now).sum()  # seen before and followed by the flow now
            recoloured = 0
            if now.any() and (self.colour_de > 0 or self.hand_mask):
                idx = np.nonzero(now)[0]
                col, skin = colour(t, p1[idx] * scale)
                skin = skin >= 0.6
                hand = skin & ~skin0[idx] if self.hand_mask else np.zeros(len(idx), bool)
                if self.colour_de > 0:
                    # lightness counts half: shading changes as a surface turns, its chroma much less
                    # a sudden change from its last seen colour, or a large one from its frame-0 colour
                    off = ((np.linalg.norm((col - colour_last[idx]) * LAB_WEIGHTS, axis=1) > self.colour_de)
                           | (np.linalg.norm((col - colour0[idx]) * LAB_WEIGHTS, axis=1) > self.colour_drift * self.colour_de))
                    keep = ~off
                    colour_last[idx[keep]] = col[keep]
                    # what the flow follows but has changed colour in place, and is no hand: the
                    # object's appearance changed (the flow-health check's "morphing" evidence)
                    recoloured = int((off & ~hand & seen[idx]).sum())
                    now[idx[off]] = False
                now[idx[hand]] = False
            # of what it followed (at least a quarter of the object: a few survivors say little)
            change[t] = recoloured / max(int(held), 0.25 * n_started, 1)
            # nor does a point come back alone: at least two of its neighbours must be seen with it
            # where the model knows where a point is: seen, carried by seen neighbours or the seen
            # object, or — with none of those — it was at rest when last seen (the background's motion
            # then carries it: an object resting under a passing hand)
            if self.anchor_px is not None:
                followed = seen & now  # this frame's flow is the point's own (consistent, checked)
                moving = np.where(followed, np.linalg.norm(disp - cam_fallback, axis=1) > self.anchor_px, moving)
                anchored = seen | local_ok | object_fallback | ~moving
                # a point lost while it moved, with no model left to say where it went, may not come
                # back where it merely looks the same (the counter's edge where the door's edge was)
                now &= seen | anchored
            back = now & ~seen
            if back.any():
                jn = np.where(nbr >= 0, nbr, 0)
                company = (now[jn] & (nbr >= 0)).sum(axis=1)
                now &= ~back | (company >= 2)
            streak = np.where(now, streak + 1, 0)
            reacq = now & ~seen
            new = np.where(now[:, None], p1, p + pred)
            new[~started] = np.nan
            if self.body_share is not None:
                # the body: a RANSAC homography from frame 0 to now of the points seen now; when most
                # of them move with it, the carried points that moved with it when last seen are put
                # where it maps their frame-0 position (no drift accumulates while they are carried)
                S = now & started
                if S.sum() >= 8:
                    thr = 2.0 + 0.01 * obj_size
                    # 100 samples find a body of ≥ 60 % inliers with probability 1 − (1 − 0.6⁴)¹⁰⁰ > 0.9999;
                    # more only burn time on a deforming object (RANSAC's default is 2,000)
                    Hb, inl = cv2.findHomography(P[S].astype(np.float64), new[S], cv2.RANSAC, thr, maxIters=100)
                    if Hb is not None and np.all(np.isfinite(Hb)):
                        inl = inl.ravel().astype(bool)
                        member[np.nonzero(S)[0]] = inl
                        if inl.mean() >= self.body_share and inl.sum() >= 8:
                            # (where its local model has no seen neighbours: its chain has nothing to go on)
                            c = started & ~now & member & ~local_ok
                            if c.any():
                                ph = np.concatenate([P[c], np.ones((int(c.sum()), 1))], axis=1) @ Hb.T
                                new[c] = ph[:, :2] / ph[:, 2:3]
                                anchored |= c
                                body_used[t] = True
            tracks[t] = new
            # a point that comes back is reported once it has been seen ``confirm`` frames in a row
            visible[t] = now & (visible[t - 1] | (streak >= self.confirm))
            # the reference follows a slow change of appearance, not a sudden one (an occluder's edge)
            renew = now & (ncc >= self.ncc_renew)
            if renew.any():
                ref[renew] = self._patches(cur, new[renew] * scale)
            seen = now
            candidate[:] = False

            # re-acquisition: a carried point looks for its reference patch near the model's estimate; a
            # match that its carried neighbours agree with moves it there, a candidate the flow, the
            # patch and the colour must confirm from the next step on
            if self.search_every > 0 and t % self.search_every == 0:
                corr = self._corrections(cur, new, ref, started & ~seen & anchored, nbr, scale, W, H)
                moved = np.all(np.isfinite(corr), axis=1)
                tracks[t, moved] = new[moved] + corr[moved]
                candidate[moved] = True
                corrected[t] = int(moved[:n].sum())
            counts["seen"].append(int(now[:n].sum()))
            counts["reacquired"].append(int(reacq[:n].sum()))
            prev = cur
            if bar is not None:
                bar.update(1)
        if bar is not None:
            bar.close()
        counts["corrected"] = corrected.tolist()
        self.diagnostics = {"camera_homographies": cam_H, "appearance_change": change,
                            "num_support": int(len(sup)), "counts": counts, "body_frames": int(body_used.sum()),
                            "working_size": list(size), "time_s": time.perf_counter() - t_start}
        out_t, out_v = tracks[:, :n].copy(), visible[:, :n].copy()
        out_t[:, ~ok0] = np.nan
        out_v[:, ~ok0] = False
        return out_t, out_v

    def _corrections(self, img, pos, refs, which, nbr, scale, W, H) -> np.ndarray:
        """Re-acquisition moves (N, 2) [full px, NaN: none] of the points in ``which`` (the carried
        ones): each one's reference patch searched within ``search_px`` of ``pos``; a match
        (≥ ``ncc_reacquire``, the patch not flat) is kept unless the matches of its carried neighbours
        move elsewhere (more than ``agree_px`` from their median)."""
        N = len(pos)
        inside = which & (pos[:, 0] >= 0) & (pos[:, 0] <= W - 1) & (pos[:, 1] >= 0) & (pos[:, 1] <= H - 1)
        idx = np.nonzero(inside & (refs.reshape(N, -1).std(axis=1) >= 3.0))[0]  # a flat patch: no evidence
        if idx.size > self.max_search:  # bounded work per frame: the carried points take turns
            self._turn += 1
            idx = np.roll(idx, -(self._turn * self.max_search) % idx.size)[: self.max_search]
        raw = np.full((N, 2), np.nan)
        if idx.size:
            raw[idx] = self._search(img, pos[idx] * scale, refs[idx], self.search_px * scale.mean()) / scale - pos[idx]
        valid = (nbr >= 0)
        j = np.where(valid, nbr, 0)
        d = np.where(valid[..., None], raw[j], np.nan)
        ok_d = np.all(np.isfinite(d), axis=2)
        have = ok_d.sum(axis=1)
        med = _masked_median(d, ok_d)
        own = np.all(np.isfinite(raw), axis=1)
        ok = own & ((have < 2) | (np.linalg.norm(raw - med, axis=1) <= self.agree_px))
        out = np.full((N, 2), np.nan)
        out[ok] = raw[ok]
        return out

    def _search(self, img: np.ndarray, centres_w: np.ndarray, refs: np.ndarray, radius_w: float) -> np.ndarray:
        """Best match [working px] of each reference patch within ``radius_w`` of its centre (NaN where
        the best normalised correlation is below ``ncc_reacquire``)."""
        h, w = img.shape
        r = self.patch // 2
        R = int(np.ceil(radius_w))
        out = np.full((len(centres_w), 2), np.nan)
        img = img.astype(np.float32)
        for k, (c, tpl) in enumerate(zip(np.round(centres_w).astype(int), refs)):
            x0, y0 = max(0, c[0] - R - r), max(0, c[1] - R - r)
            x1, y1 = min(w, c[0] + R + r + 1), min(h, c[1] + R + r + 1)
            if x1 - x0 < self.patch or y1 - y0 < self.patch:
                continue
            res = cv2.matchTemplate(img[y0:y1, x0:x1], tpl, cv2.TM_CCOEFF_NORMED)
            _, best, _, loc = cv2.minMaxLoc(res)
            if best >= self.ncc_reacquire:
                # sub-pixel peak by a parabola through the neighbours
                lx, ly = loc
                dx = dy = 0.0
                if 0 < lx < res.shape[1] - 1:
                    a, b, c2 = res[ly, lx - 1], res[ly, lx], res[ly, lx + 1]
                    den = a - 2 * b + c2
                    dx = 0.5 * (a - c2) / den if den < 0 else 0.0
                if 0 < ly < res.shape[0] - 1:
                    a, b, c2 = res[ly - 1, lx], res[ly, lx], res[ly + 1, lx]
                    den = a - 2 * b + c2
                    dy = 0.5 * (a - c2) / den if den < 0 else 0.0
                out[k] = (x0 + lx + dx + r, y0 + ly + dy + r)
        return out
