"""Stage 4, track: query pixels at t = 0 → 2D tracks (T×n×2) [px] and visibility (T×n) bool.

Backends (each a ``Tracker``: ``track(frames, queries) -> (tracks, visible)``; frames T×H×W×3 uint8
RGB, queries n×2 (u, v) [px] on frame 0; one with ``takes_mask`` also gets the object's frame-0 mask),
by name through :func:`make_tracker`:

- ``motion`` — `d2f.flow.motion.MotionTracker` (the offline default): the real-video tracker (LK on
  the queries and support points, a local motion model that carries what the flow loses, appearance
  checks, re-acquisition, the background's homography).
- :class:`LucasKanade`: pyramidal Lucas–Kanade frame to frame with a
  forward–backward check; a point that fails the check, leaves the image or loses its texture is
  invisible from then on (LK does not re-find a point).
- ``dis`` — `d2f.flow.dis.ChainedDIS`, plain chained DIS dense flow (issue 13's baseline).
- :class:`CoTracker` — CoTracker3 (offline or online) from a local repository folder and checkpoint
  through ``torch.hub.load(..., source="local")``, frames given as RGB 0–255 (the paper's tracker).
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

import cv2
import numpy as np


TRACKERS = ("motion", "lk", "dis", "cotracker3", "cotracker3-online")
DEFAULT_TRACKER = "motion"


def make_tracker(name: str = DEFAULT_TRACKER, models_dir: str | Path | None = None) -> "Tracker":
    """The tracker called ``name``: ``"motion"`` (`d2f.flow.motion.MotionTracker`, the real-video
    tracker and the offline default), ``"lk"`` (:class:`LucasKanade`), ``"dis"`` (plain chained DIS,
    `d2f.flow.dis.ChainedDIS`), ``"cotracker3"`` / ``"cotracker3-online"`` (:class:`CoTracker` from
    ``models_dir``, see `d2f.flow.models`)."""
    if name == "motion":
        from d2f.flow.motion import MotionTracker

        return MotionTracker()
    if name == "lk":
        return LucasKanade()
    if name == "dis":
        from d2f.flow.dis import ChainedDIS

        return ChainedDIS()
    if name in ("cotracker3", "cotracker3-online"):
        from d2f.flow import models

        online = name.endswith("online")
        ckpt = models.model_path("cotracker3", models_dir) / ("scaled_online.pth" if online else "scaled_offline.pth")
        return CoTracker(models.model_path("co-tracker", models_dir), ckpt, online=online)
    raise ValueError(f"unknown tracker {name!r}; expected one of {', '.join(TRACKERS)}")


class Tracker(Protocol):
    name: str

    def track(self, frames: np.ndarray, queries: np.ndarray, progress: bool = False) -> tuple[np.ndarray, np.ndarray]: ...


def _bar(total: int, desc: str, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="frame", leave=False)


class LucasKanade:
    """Pyramidal LK (``cv2.calcOpticalFlowPyrLK``) with a forward–backward check.

    ``fb_threshold`` [px]: a point whose backward-tracked position misses its start by more is lost.
    """

    name = "lucas-kanade"

    def __init__(self, win_size: int = 15, max_level: int = 3, fb_threshold: float = 1.0,
                 min_eig: float = 1e-4, iterations: int = 30, epsilon: float = 0.01):
        self.win_size, self.max_level = int(win_size), int(max_level)
        self.fb_threshold, self.min_eig = float(fb_threshold), float(min_eig)
        self.criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, int(iterations), float(epsilon))

    def params(self) -> dict:
        return {"win_size": self.win_size, "max_level": self.max_level, "fb_threshold": self.fb_threshold,
                "min_eig": self.min_eig}

    @staticmethod
    def _gray(rgb: np.ndarray) -> np.ndarray:
        # OpenCV's Python binding takes no prebuilt pyramid: each call builds its own from the image.
        return cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)

    def track(self, frames: np.ndarray, queries: np.ndarray, progress: bool = False) -> tuple[np.ndarray, np.ndarray]:
        win = (self.win_size, self.win_size)
        flags = cv2.OPTFLOW_LK_GET_MIN_EIGENVALS

        def step(prev, cur, p0):
            p0 = p0.astype(np.float32).reshape(-1, 1, 2)
            p1, st1, _ = cv2.calcOpticalFlowPyrLK(prev, cur, p0, None, winSize=win, maxLevel=self.max_level,
                                                  criteria=self.criteria, flags=flags, minEigThreshold=self.min_eig)
            pb, st2, _ = cv2.calcOpticalFlowPyrLK(cur, prev, p1, None, winSize=win, maxLevel=self.max_level,
                                                  criteria=self.criteria, flags=flags, minEigThreshold=self.min_eig)
            p1, pb = p1.reshape(-1, 2).astype(np.float64), pb.reshape(-1, 2).astype(np.float64)
            fb = np.linalg.norm(pb - p0.reshape(-1, 2), axis=1)
            return p1, (st1.ravel() == 1) & (st2.ravel() == 1) & (fb <= self.fb_threshold)

        return chain_tracks(frames, queries, self._gray, step, "track (LK)", progress)


def chain_tracks(frames: np.ndarray, queries: np.ndarray, prepare, step, desc: str, progress: bool = False,
                 alive0: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Frame-to-frame tracking, the loop the chained trackers share: each frame ``prepare(rgb)``-ed once;
    ``step(prev, cur, p0)`` moves the points still alive, (k×2) [px] in the previous frame, to the next
    and says which it kept (k,) bool; a point not kept, non-finite or outside the image is lost and stays
    lost. ``alive0`` (n,): the queries that start (default: all, visible at frame 0). Returns tracks
    (T×n×2) [px, NaN where lost] and visible (T×n)."""
    T, H, W = frames.shape[:3]
    q = np.asarray(queries, dtype=np.float64).reshape(-1, 2)
    n = len(q)
    tracks = np.full((T, n, 2), np.nan)
    visible = np.zeros((T, n), bool)
    tracks[0] = q
    alive = np.ones(n, bool) if alive0 is None else np.asarray(alive0, bool).copy()
    visible[0] = alive
    prev = prepare(frames[0])
    bar = _bar(T - 1, desc, progress)
    for t in range(1, T):
        cur = prepare(frames[t])
        idx = np.nonzero(alive)[0]
        if idx.size:
            p1, ok = step(prev, cur, tracks[t - 1, idx])
            ok = ok & np.all(np.isfinite(p1), axis=1)
            ok &= (p1[:, 0] >= 0) & (p1[:, 0] <= W - 1) & (p1[:, 1] >= 0) & (p1[:, 1] <= H - 1)
            tracks[t, idx[ok]] = p1[ok]
            visible[t, idx[ok]] = True
            alive[idx[~ok]] = False
        prev = cur
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return tracks, visible


class CoTracker:
    """CoTracker3 through ``torch.hub.load(repo_dir, entry, source="local", pretrained=False)``.

    ``repo_dir``: a local clone of facebookresearch/co-tracker (its ``hubconf.py``); ``checkpoint``: the
    matching ``.pth`` (``scaled_offline.pth`` or ``scaled_online.pth``). Nothing is downloaded. Frames go
    in as float32 (1, T, 3, H, W) RGB in 0–255 — the model's convention — and queries as (t, u, v).
    """

    name = "cotracker3"

    def __init__(self, repo_dir: str | Path, checkpoint: str | Path, online: bool = False, device: str = "cpu"):
        from d2f._extras import require
        from d2f.flow.models import require_file

        require("torch", "learned", "the CoTracker3 tracker")

        self.repo_dir = require_file(repo_dir, "CoTracker3 repository (a clone of facebookresearch/co-tracker with hubconf.py)",
                                     must_contain="hubconf.py")
        self.checkpoint = require_file(checkpoint, f"CoTracker3 checkpoint ({'scaled_online.pth' if online else 'scaled_offline.pth'}"
                                       " from the facebook/cotracker3 model page)")
        self.online, self.device = bool(online), device
        self._model = None

    def params(self) -> dict:
        return {"repo_dir": str(self.repo_dir), "checkpoint": str(self.checkpoint), "online": self.online}

    def _load(self):
        if self._model is None:
            import torch

            entry = "cotracker3_online" if self.online else "cotracker3_offline"
            model = torch.hub.load(str(self.repo_dir), entry, source="local", pretrained=False)
            state = torch.load(str(self.checkpoint), map_location="cpu", weights_only=True)
            if isinstance(state, dict) and "model" in state and isinstance(state["model"], dict):
                state = state["model"]
            model.model.load_state_dict(state)
            self._model = model.to(self.device).eval()
        return self._model

    def track(self, frames: np.ndarray, queries: np.ndarray, progress: bool = False) -> tuple[np.ndarray, np.ndarray]:
        import torch

        model = self._load()
        T = frames.shape[0]
        q = np.asarray(queries, dtype=np.float64).reshape(-1, 2)
        # RGB 0–255 float, (B, T, 3, H, W): never [0, 1] (docs/design.rst, Pitfalls).
        video = torch.from_numpy(np.ascontiguousarray(frames)).to(self.device).permute(0, 3, 1, 2)[None].float()
        qt = torch.zeros((1, len(q), 3), dtype=torch.float32, device=self.device)
        qt[0, :, 1:] = torch.from_numpy(q).float()
        with torch.no_grad():
            if not self.online:
                tracks, vis = model(video, queries=qt)
            else:
                step = int(model.step)
                pad = (-(T - 2 * step)) % step if T > 2 * step else 2 * step - T
                if pad:
                    video = torch.cat([video, video[:, -1:].expand(-1, pad, -1, -1, -1)], dim=1)
                model(video_chunk=video, is_first_step=True, queries=qt)
                tracks = vis = None
                bar = _bar(video.shape[1], "track (CoTracker3 online)", progress)
                for start in range(0, video.shape[1] - step, step):
                    tracks, vis = model(video_chunk=video[:, start:start + 2 * step])
                    if bar is not None:
                        bar.update(step)
                if bar is not None:
                    bar.close()
        tracks = tracks[0, :T].detach().cpu().numpy().astype(np.float64)
        vis = vis[0, :T].detach().cpu().numpy().astype(bool)
        if tracks.shape != (T, len(q), 2) or vis.shape != (T, len(q)):
            raise ValueError(f"CoTracker3 returned tracks {tracks.shape} and visibility {vis.shape}; expected ({T}, {len(q)}, 2) and ({T}, {len(q)})")
        vis[0] = True
        tracks[0] = q
        return tracks, vis
