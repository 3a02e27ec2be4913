"""Flow health (issue 13): is a video's 3D object flow fit to plan from? A verdict before execution.

The paper's failure analysis (Sec. IV, "failure breakdown") finds most real-robot failures upstream of
planning: the video morphs the object, hallucinates a second one, the camera moves, or tracking drops
out — and the robot then executes garbage. :func:`assess` looks at the video and the tracks for each of
these and returns a :class:`HealthReport` (``usable`` and one check per cause, each ``ok`` / ``warn``
/ ``reject`` with its value, threshold, the frames concerned and a reason):

- ``camera_motion`` — background features (outside the object's dilated frame-0 mask) tracked through
  the video; the median displacement of the RANSAC-homography inliers from frame 0, relative to the
  image diagonal (the camera of a manipulation video should stand still).
- ``morphing`` — the object's own tracks stop moving like one body, or their appearance changes: a
  windowed (5-frame) RANSAC affine fit (full affine, on at least 6 points and 5 % of those queried)
  of the visible object tracks, its median residual relative to the object's size; a step rotation
  above 45° between frames (NovaPlan's switch rule); the median colour change (CIELAB ΔE, lightness
  at half weight) at the tracked points against their frame-0 colour; with the real-video tracker,
  the share of the points it followed whose colour changed in place within 3 frames (it calls them
  occluded, so the colour test alone would not see the swap). The geometric tests are relaxed for
  objects declared ``deformable``. The camera check uses the real-video tracker's background
  homographies when it has them.
- ``hallucination`` — a new, object-sized, still region away from the object (its frame-0 mask and its
  tracks' current hull, dilated by its size, and whatever new is attached to them: the hand holding
  it) that differs from I0, *appeared* (most of it unlike I0
  from one frame to the next: a hand or a carried object arrives by moving, a hallucinated one
  materialises) and persists (after Physics-IQ's motion masks: frame differences thresholded,
  opened and closed).
- ``track_survival`` — the share of the queried points still visible at the last frame (a warning
  only: the object may leave the view or end under the hand), and the longest run of frames with
  fewer than 6 visible (NovaPlan: under 6 points the object flow is unreliable; half the video or
  more rejects), not counting its frames where the scene is still (fewer pixels than a tenth of the
  object's frame-0 area change by 10 grey levels from the frame before: the object has come to rest
  — a door shut with its tracked face turned to the cavity — and its last visible state stands).
- ``motion`` — the object moves at all: some track moves ≥ 1 px per frame on average.

Everything runs at a reduced resolution (long side ``work_px``) for speed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from d2f.flow.motion import LAB_WEIGHTS, point_patches, to_lab

__all__ = ["HealthCheck", "HealthReport", "assess", "tracker_evidence", "THRESHOLDS"]

# value thresholds (warn, reject); see the module doc for each value's meaning
THRESHOLDS = {
    "camera_motion": (0.006, 0.02),       # median background displacement / image diagonal
    "morphing_residual": (0.04, 0.10),     # windowed affine residual / object size
    "morphing_colour": (18.0, 30.0),       # median CIELAB ΔE (lightness at half weight) of the tracked points from frame 0
    "morphing_step_deg": (30.0, 45.0),     # rotation between consecutive frames (NovaPlan: 45°)
    "morphing_change": (0.5, 0.75),        # share of the followed points recoloured in place within 3 frames
    #                                        (an object turning a printed side into view recolours some; a swap, all)
    "hallucination_area": (0.3, 0.5),      # a new still region's area / the object's area
    "survival_end": (0.3, 0.0),            # visible share at the last frame (warn below; never rejects alone:
    #                                        an object may leave the view or hide under the hand at the end)
    "survival_run": (0.25, 0.5),           # longest run with < 6 visible points / frames
    "motion_px": (1.0, 1.0),               # the largest mean motion of a track [px/frame] (below: reject)
}
MIN_POINTS = 6
HALLUCINATION_PERSIST = 4  # frames


@dataclass
class HealthCheck:
    severity: str            # "ok" | "warn" | "reject"
    value: float | None
    threshold: float | list | None
    frames: list = field(default_factory=list)
    reason: str = ""

    def to_dict(self) -> dict:
        return {"severity": self.severity, "value": None if self.value is None else round(float(self.value), 5),
                "threshold": self.threshold, "frames": [int(f) for f in self.frames], "reason": self.reason}


@dataclass
class HealthReport:
    checks: dict[str, HealthCheck]

    @property
    def usable(self) -> bool:
        return all(c.severity != "reject" for c in self.checks.values())

    def reasons(self) -> list[str]:
        return [f"{k}: {c.reason}" for k, c in self.checks.items() if c.severity == "reject"]

    def to_dict(self) -> dict:
        return {"usable": self.usable, "checks": {k: c.to_dict() for k, c in self.checks.items()}}

    def save(self, path: str | Path) -> None:
        from d2f._json import write_json_atomic

        write_json_atomic(path, self.to_dict())


def _grade(value: float, warn: float, reject: float, *, higher_is_worse: bool = True) -> str:
    if higher_is_worse:
        return "reject" if value >= reject else "warn" if value >= warn else "ok"
    return "reject" if value < reject else "warn" if value < warn else "ok"


def _runs(flags: np.ndarray) -> list[int]:
    """Frames of the longest run of True."""
    best, cur = [], []
    for t, f in enumerate(flags):
        cur = cur + [t] if f else []
        if len(cur) > len(best):
            best = cur
    return best


def assess(frames: np.ndarray, tracks: np.ndarray, visible: np.ndarray, mask0: np.ndarray, *,
           deformable: bool = False, work_px: int = 640, region_px: int = 640,
           camera_homographies: np.ndarray | None = None, appearance_change: np.ndarray | None = None) -> HealthReport:
    """The health of a flow from its video ``frames`` (T, H, W, 3) uint8 RGB, the 2D ``tracks``
    (T, n, 2) [px] and ``visible`` (T, n) of the object's queried points, and the object's frame-0
    ``mask0`` (H, W). ``camera_homographies`` (T, 3, 3), frame 0 → t in full-resolution pixels (the
    real-video tracker's background model, ``MotionTracker.diagnostics``), replace the check's own
    background tracking when given; ``appearance_change`` (T,) (the same tracker's share of followed
    points whose colour changed in place, per frame) adds to the morphing check's evidence: a tracker
    that hides recoloured points would otherwise hide a morph from the colour test. The point checks run at long side ``work_px``, the region checks
    (hallucination) at ``region_px``. ValueError for inconsistent shapes or fewer than 2 frames."""
    frames = np.asarray(frames)
    T = frames.shape[0]
    if frames.ndim != 4 or frames.shape[-1] != 3 or T < 2:
        raise ValueError(f"expected frames (T >= 2, H, W, 3), got {frames.shape}")
    tracks, visible = np.asarray(tracks, dtype=np.float64), np.asarray(visible, bool)
    if tracks.shape[:2] != visible.shape or tracks.shape[0] != T or tracks.shape[-1] != 2:
        raise ValueError(f"expected tracks (T, n, 2) and visible (T, n) for {T} frames, got {tracks.shape} and {visible.shape}")
    H, W = frames.shape[1:3]
    mask0 = np.asarray(mask0, bool)
    if mask0.shape != (H, W):
        raise ValueError(f"expected the frame-0 mask of the frames' size {H}x{W}, got {mask0.shape}")
    f = min(1.0, work_px / max(H, W))
    small = np.stack([cv2.resize(x, (max(1, round(W * f)), max(1, round(H * f))), interpolation=cv2.INTER_AREA) for x in frames]) \
        if f < 1.0 else frames
    m0 = cv2.resize(mask0.astype(np.uint8), (small.shape[2], small.shape[1]), interpolation=cv2.INTER_NEAREST).astype(bool) \
        if f < 1.0 else mask0
    tr = tracks * f
    diag = float(np.hypot(small.shape[1], small.shape[2]))
    area = max(float(m0.sum()), 1.0)
    size = float(np.sqrt(area))
    if camera_homographies is not None:
        Hc = np.asarray(camera_homographies, dtype=np.float64)
        if Hc.shape != (T, 3, 3):
            raise ValueError(f"expected camera_homographies ({T}, 3, 3), got {Hc.shape}")
        cam = _camera_from_homographies(Hc, mask0, H, W)
    else:
        cam = _camera_motion(small, m0, size, diag)
    # the region check on a coarser copy (object-sized regions need no detail)
    g = min(1.0, region_px / max(small.shape[1:3]))
    if g < 1.0:
        rs = (max(1, round(small.shape[2] * g)), max(1, round(small.shape[1] * g)))
        coarse = np.stack([cv2.resize(x, rs, interpolation=cv2.INTER_AREA) for x in small])
        mc = cv2.resize(m0.astype(np.uint8), rs, interpolation=cv2.INTER_NEAREST).astype(bool)
    else:
        coarse, mc, g = small, m0, 1.0
    area_c = max(float(mc.sum()), 1.0)
    checks = {"camera_motion": cam,
              "morphing": _morphing(small, tr, visible, size, deformable, _window_change(appearance_change, T)),
              "hallucination": _hallucination(coarse, tr * g, visible, mc, float(np.sqrt(area_c)), area_c,
                                              kernel=max(3, int(round(5 * g)) | 1)),
              "track_survival": _survival(visible, small, area),
              "motion": _motion(tracks, visible)}
    return HealthReport(checks)


def _camera_motion(small, m0, size, diag) -> HealthCheck:
    gray = [cv2.cvtColor(x, cv2.COLOR_RGB2GRAY) for x in small]
    keep = ~cv2.dilate(m0.astype(np.uint8), np.ones((3, 3), np.uint8), iterations=max(1, int(size / 3))).astype(bool)
    pts = cv2.goodFeaturesToTrack(gray[0], maxCorners=300, qualityLevel=0.01, minDistance=8, mask=keep.astype(np.uint8) * 255)
    warn, reject = THRESHOLDS["camera_motion"]
    if pts is None or len(pts) < 8:
        return HealthCheck("ok", 0.0, [warn, reject], [], "too little background texture to measure camera motion; assumed still")
    p0 = pts.reshape(-1, 2).astype(np.float32)
    cur, alive = p0.copy(), np.ones(len(p0), bool)
    drift = np.zeros(len(gray))
    lk = dict(winSize=(21, 21), maxLevel=3, criteria=(cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 30, 0.01))
    for t in range(1, len(gray)):
        nxt, st, _ = cv2.calcOpticalFlowPyrLK(gray[t - 1], gray[t], cur, None, **lk)
        back, st2, _ = cv2.calcOpticalFlowPyrLK(gray[t], gray[t - 1], nxt, None, **lk)
        ok = (st.ravel() == 1) & (st2.ravel() == 1) & (np.linalg.norm(back - cur, axis=1) < 1.0)
        alive &= ok
        cur = nxt
        if alive.sum() < 8:
            drift[t] = drift[t - 1]
            continue
        Hm, inl = cv2.findHomography(p0[alive], cur[alive], cv2.RANSAC, 2.0)
        if Hm is None:
            drift[t] = drift[t - 1]
            continue
        inl = inl.ravel().astype(bool)
        drift[t] = float(np.median(np.linalg.norm(cur[alive][inl] - p0[alive][inl], axis=1)))
    value = float(drift.max() / diag)
    sev = _grade(value, warn, reject)
    frames = [int(t) for t in np.nonzero(drift / diag >= (reject if sev == "reject" else warn))[0]] if sev != "ok" else []
    return HealthCheck(sev, value, [warn, reject], frames,
                       "the background moves: the camera is not still" if sev != "ok" else "the background stands still")


def tracker_evidence(tracker) -> dict:
    """What a tracker measured on its last video that `assess` takes: ``camera_homographies`` and
    ``appearance_change`` (the real-video tracker's ``diagnostics``); empty for other trackers."""
    d = getattr(tracker, "diagnostics", None) or {}
    return {k: d[k] for k in ("camera_homographies", "appearance_change") if k in d}


def _camera_from_homographies(Hc: np.ndarray, mask0: np.ndarray, H: int, W: int) -> HealthCheck:
    """The camera check from given frame-0 → t background homographies: the median displacement of a
    background grid (off the object's frame-0 mask) under each, relative to the image diagonal."""
    warn, reject = THRESHOLDS["camera_motion"]
    vv, uu = np.mgrid[H / 16:H:H / 8, W / 16:W:W / 8]
    g = np.stack([uu.ravel(), vv.ravel()], axis=1)
    keep = ~mask0[np.clip(g[:, 1].astype(int), 0, H - 1), np.clip(g[:, 0].astype(int), 0, W - 1)]
    g = g[keep] if keep.sum() >= 4 else g
    gh = np.concatenate([g, np.ones((len(g), 1))], axis=1)
    moved = np.einsum("tij,nj->tni", Hc, gh)
    with np.errstate(all="ignore"):
        moved = moved[..., :2] / moved[..., 2:3]
    drift = np.nan_to_num(np.median(np.linalg.norm(moved - g[None], axis=2), axis=1), nan=np.inf)
    diag = float(np.hypot(H, W))
    value = float(drift.max() / diag)
    sev = _grade(value, warn, reject)
    frames = [int(t) for t in np.nonzero(drift / diag >= (reject if sev == "reject" else warn))[0]] if sev != "ok" else []
    return HealthCheck(sev, value, [warn, reject], frames,
                       "the background moves: the camera is not still" if sev != "ok" else "the background stands still")


def _window_change(change, T: int) -> np.ndarray | None:
    """Per frame, the appearance change summed over the last 3 frames (a swap that takes a few)."""
    if change is None:
        return None
    c = np.asarray(change, dtype=np.float64)
    if c.shape != (T,):
        raise ValueError(f"expected appearance_change ({T},), got {c.shape}")
    c = np.nan_to_num(c, nan=0.0)
    return np.minimum(np.convolve(c, np.ones(3), mode="full")[:T], 1.0)


def _morphing(small, tr, visible, size, deformable, change=None) -> HealthCheck:
    T, n = visible.shape
    rw, rr = THRESHOLDS["morphing_residual"]
    cw, cr = THRESHOLDS["morphing_colour"]
    sw, sr = THRESHOLDS["morphing_step_deg"]
    resid, step, colour = np.zeros(T), np.zeros(T), np.zeros(T)
    # the body tests fit what is left of the object, not a handful of survivors (too few points is
    # the survival check's verdict): at least 6 points and 5 % of those queried
    min_fit = max(MIN_POINTS, int(np.ceil(0.05 * n)))

    def lab_at(img, uv):
        # mean CIELAB colour of the 5×5 patch at each point (what a 5×5 blur then a lookup gave,
        # computed only where the points are)
        return to_lab(np.ascontiguousarray(point_patches(img, uv, 2).reshape(-1, 25, 3))).mean(axis=1)

    c0 = lab_at(small[0], tr[0])
    for t in range(1, T):
        vis = visible[t] & visible[0]
        if vis.sum() >= MIN_POINTS:
            # lightness at half weight: shading changes as a surface turns or nears a lamp, colour much less
            colour[t] = float(np.median(np.linalg.norm((lab_at(small[t], tr[t][vis]) - c0[vis]) * LAB_WEIGHTS, axis=1)))
        k = max(0, t - 5)
        both = visible[t] & visible[k]
        if both.sum() >= min_fit:
            # a full affine: a part turning in depth foreshortens (a similarity would call that morphing)
            A, inl = cv2.estimateAffine2D(tr[k][both].astype(np.float32), tr[t][both].astype(np.float32),
                                                 method=cv2.RANSAC, ransacReprojThreshold=3.0)
            if A is not None:
                pred = tr[k][both] @ A[:, :2].T + A[:, 2]
                resid[t] = float(np.median(np.linalg.norm(pred - tr[t][both], axis=1))) / size
        prev = visible[t] & visible[t - 1]
        if prev.sum() >= min_fit:
            A, _ = cv2.estimateAffinePartial2D(tr[t - 1][prev].astype(np.float32), tr[t][prev].astype(np.float32),
                                               method=cv2.RANSAC, ransacReprojThreshold=3.0)
            if A is not None:
                step[t] = abs(float(np.degrees(np.arctan2(A[1, 0], A[0, 0]))))
    aw_, ar_ = THRESHOLDS["morphing_change"]
    ch = change if change is not None else np.zeros(T)
    sev_a = _grade(float(ch.max()), aw_, ar_)
    sev_c = max(_grade(colour.max(), cw, cr), sev_a, key=["ok", "warn", "reject"].index)
    sev_g = "ok" if deformable else max(_grade(resid.max(), rw, rr), _grade(step.max(), sw, sr),
                                        key=["ok", "warn", "reject"].index)
    sev = max(sev_c, sev_g, key=["ok", "warn", "reject"].index)
    why = []
    if sev_c != "ok":
        why.append(f"the tracked points change colour (median ΔE {colour.max():.1f} from frame 0"
                   + (f"; {100 * ch.max():.0f} % of the followed points recoloured in place within 3 frames" if sev_a != "ok" else "")
                   + ")")
    if sev_g != "ok":
        why.append(f"the object's tracks stop moving as one body (residual {100 * resid.max():.1f} % of its size, "
                   f"step rotation {step.max():.0f}°)")
    bad = ((colour >= (cr if sev_c == "reject" else cw)) | (ch >= (ar_ if sev_a == "reject" else aw_))
           | (~np.asarray(deformable, bool) & (resid >= rw)))
    return HealthCheck(sev, float(max(colour.max() / cr, ch.max() / ar_, 0.0 if deformable else resid.max() / rr)),
                       {"colour_dE": [cw, cr], "residual": [rw, rr], "step_deg": [sw, sr], "recoloured": [aw_, ar_]},
                       [int(t) for t in np.nonzero(bad)[0]] if sev != "ok" else [],
                       "; ".join(why) or ("the object keeps its appearance" + ("" if deformable else " and moves as one body")))


def _hallucination(small, tr, visible, m0, size, area, kernel: int = 5) -> HealthCheck:
    """New still regions away from the object that *appear* — most of their pixels unlike I0 in one
    frame while almost none were the frame before (a hand or a carried object arrives by moving in;
    a hallucinated object materialises) — and persist."""
    T = small.shape[0]
    aw, ar = THRESHOLDS["hallucination_area"]
    k = max(3, int(size))
    near0 = cv2.dilate(m0.astype(np.uint8), np.ones((3, 3), np.uint8), iterations=k).astype(bool)
    ker = np.ones((kernel, kernel), np.uint8)  # 5 px at 640 px, scaled with the resolution
    new = np.zeros((T,) + small.shape[1:3], bool)
    def absmax(a, b):  # per pixel, the largest channel difference (uint8 arithmetic in OpenCV)
        d = cv2.absdiff(a, b)
        return np.maximum(np.maximum(d[..., 0], d[..., 1]), d[..., 2])

    for t in range(1, T):
        d = (absmax(small[t], small[0]) > 30).astype(np.uint8)
        new[t] = cv2.morphologyEx(cv2.morphologyEx(d, cv2.MORPH_OPEN, ker), cv2.MORPH_CLOSE, ker).astype(bool)
    best, frames, prev, persist = 0.0, [], None, 0
    for t in range(1, T):
        still = absmax(small[t], small[max(0, t - 3)]) <= 10
        m = new[t] & still
        now = np.zeros(m.shape, bool)
        # where the object is now: its visible tracks, else the positions a tracker carries for the
        # hidden ones (the real-video tracker's estimates; NaN for trackers that drop them)
        h_, w_ = m.shape
        vis = visible[t]
        if vis.sum() < 3:
            vis = np.all(np.isfinite(tr[t]), axis=1)
            vis &= (tr[t][:, 0] >= 0) & (tr[t][:, 0] < w_) & (tr[t][:, 1] >= 0) & (tr[t][:, 1] < h_)
        if vis.sum() >= 3:
            hull = cv2.convexHull(tr[t][vis].astype(np.float32)).astype(np.int32)
            hm = np.zeros(m.shape, np.uint8)
            cv2.fillConvexPoly(hm, hull, 1)
            now = cv2.dilate(hm, np.ones((3, 3), np.uint8), iterations=k).astype(bool)
        m &= ~(near0 | now)
        # nor attached to where it is now: what is new and touches it (the hand holding it, its wrist)
        # is not a second object
        nn, nlab = cv2.connectedComponents(new[t].astype(np.uint8), connectivity=8)
        touching = np.unique(nlab[now & new[t]])
        m &= ~np.isin(nlab, touching[touching > 0])
        n, lab, stats, _ = cv2.connectedComponentsWithStats(m.astype(np.uint8), connectivity=8)
        big = []
        for i in range(1, n):
            if stats[i, cv2.CC_STAT_AREA] < aw * area:
                continue
            R = lab == i
            cover = new[: t + 1, R].mean(axis=1)  # share of the region unlike I0, per frame
            first = int(np.argmax(cover >= 0.5)) if (cover >= 0.5).any() else t
            if first >= 1 and cover[first - 1] < 0.2 and not _came_in(new, R, first):  # appeared, not arrived
                big.append(i)
        region = np.isin(lab, big) if big else None
        persist = persist + 1 if region is not None and (prev is None or (region & prev).sum() > 0.3 * region.sum()) else 0
        prev = region
        if region is not None and persist >= HALLUCINATION_PERSIST:
            best = max(best, float(max(stats[i, cv2.CC_STAT_AREA] for i in big)) / area)
            frames.append(t)
    sev = _grade(best, aw, ar)
    return HealthCheck(sev, best, [aw, ar], frames if sev != "ok" else [],
                       f"a new object-sized region ({best:.2f}× the object's area) appears away from the object and stays"
                       if sev != "ok" else "no new object appears")


def _came_in(new: np.ndarray, R: np.ndarray, first: int) -> bool:
    """Whether what fills region ``R`` at frame ``first`` came in: it touches the image's border, or a
    ring around it (half its size wide) was largely unlike I0 in the two frames before (a hand or arm
    reaching in crosses it; an object that materialises leaves it as it was)."""
    if R[0].any() or R[-1].any() or R[:, 0].any() or R[:, -1].any():
        return True  # at the image's border: it may have come in from outside the view
    r = max(3, int(0.5 * np.sqrt(R.sum())))
    ring = cv2.dilate(R.astype(np.uint8), np.ones((3, 3), np.uint8), iterations=r).astype(bool) & ~R
    if not ring.any():
        return False
    before = new[max(0, first - 2):first, ring]
    return bool(before.size and before.mean(axis=1).max() >= 0.3)


def _resting(small, frames_idx, area: float) -> np.ndarray:
    """Per frame of ``frames_idx``: whether the scene is still — fewer pixels than a tenth of the
    object's frame-0 area (``area``, working px) change by more than 10 grey levels from the frame
    before (Physics-IQ's motion-mask threshold). The whole image, not the object's region: a lost
    object that moves on leaves any region it was last seen in, and a hand still at work moves too;
    only a scene where nothing object-sized moves is at rest."""
    out = np.zeros(len(frames_idx), bool)
    prev = None  # the run's frames are consecutive: each is converted once
    for i, t in enumerate(frames_idx):
        cur = cv2.cvtColor(small[t], cv2.COLOR_RGB2GRAY)
        if t > 0:
            if prev is None:
                prev = cv2.cvtColor(small[t - 1], cv2.COLOR_RGB2GRAY)
            out[i] = int(np.count_nonzero(cv2.absdiff(cur, prev) > 10)) < 0.1 * area
        prev = cur
    return out


def _survival(visible, small=None, area: float = 0.0) -> HealthCheck:
    T, n = visible.shape
    ew, er = THRESHOLDS["survival_end"]
    rw, rr = THRESHOLDS["survival_run"]
    end = float(visible[-1].mean()) if n else 0.0
    run = _runs(visible.sum(axis=1) < MIN_POINTS)
    # NovaPlan's rule is about an object being moved: frames of the run where nothing in the scene
    # moves (the object has come to rest: a door shut with its tracked face turned away) do not count
    rest = _resting(small, run, area) if small is not None else np.zeros(len(run), bool)
    run = [t for t, r in zip(run, rest) if not r]
    share = len(run) / T
    sev_end = "warn" if end < ew else "ok"
    sev = max(sev_end, _grade(share, rw, rr), key=["ok", "warn", "reject"].index)
    return HealthCheck(sev, end, {"end_share": [ew, er], "run_share_under_6": [rw, rr]}, run if sev != "ok" else [],
                       f"{100 * end:.0f} % of the points visible at the end; {len(run)} frames with fewer than "
                       f"{MIN_POINTS} visible while the object moves" + (f" ({int(rest.sum())} more while it rests)" if rest.any() else ""))


def _motion(tracks, visible) -> HealthCheck:
    from d2f.flow.filter import mean_motion_px

    thr = THRESHOLDS["motion_px"][1]
    v = float(mean_motion_px(tracks, visible).max()) if tracks.shape[1] else 0.0
    sev = "ok" if v >= thr else "reject"
    return HealthCheck(sev, v, thr, [], f"the fastest track moves {v:.2f} px/frame on average" +
                       ("" if sev == "ok" else ": the object does not move"))


ARTICULATED_STILL_SHARE = 0.5  # joint_axis judges an object at least this share of whose query points stay still


def joint_axis_check(flow, deformable: bool = False) -> HealthCheck:
    """The flow's joint model (``flow.provenance["articulation"]``, `d2f.flow.articulation`) moves
    its part about one axis throughout (`d2f.flow.articulation.axis_consistency`): a part that turns
    about another axis partway — the paper's "revolving around the wrong axis" (Sec. IV) — is a
    rejection; a flow without a revolute model (a slide's direction is too noisy to judge), or of an
    object that moves as a whole (under `ARTICULATED_STILL_SHARE` of its query points still by the
    movable-part filter), is not judged here (ok)."""
    from d2f.flow.articulation import AXIS_OFFSET_MAX_MM_PER_DEG as limit
    from d2f.flow.articulation import axis_consistency

    if deformable:  # a cloth bends: no rigid part turns about a joint on it
        return HealthCheck("ok", None, limit, reason="not judged: a deformable object")
    # over every query point (a run of an articulated task keeps only the movable part visible: its
    # still points are then invisible, not absent)
    movable = np.asarray(flow.movable, bool)
    still = float((~movable).sum()) / max(1, movable.size)
    if still < ARTICULATED_STILL_SHARE:
        # the object moves as a whole (a can carried, bread lifted: 35-38 % of its queries still, the
        # table and bowl rims its mask takes in) — no part of it turns about a joint; a door's or a
        # drawer's body stays (74-78 % still on the development dreams)
        return HealthCheck("ok", None, limit,
                           reason=f"not an articulated object ({100 * still:.0f} % of its points stay still, "
                                  f"under {100 * ARTICULATED_STILL_SHARE:.0f} %)")
    art = flow.articulation
    if art is None or art.kind == "free":
        rec = flow.provenance.get("articulation") or {}
        why = rec.get("status") if art is None else art.criterion
        return HealthCheck("ok", None, limit, reason=f"no joint model to judge ({why})")
    if art.kind != "revolute":
        # a slide's direction from the halves of a drawer's short, straight motion varies by 12-21° on
        # clean dreams (development seeds 2, 1000-1005): too noisy to refuse on
        return HealthCheck("ok", None, limit, reason=f"not judged: a {art.kind} joint (only a hinge's axis is)")
    r = axis_consistency(flow.points, flow.visible, art)
    if r["consistent"] is None:
        return HealthCheck("ok", None, limit, reason=f"not judged: {r['reason']}")
    return HealthCheck("ok" if r["consistent"] else "reject", r["offset_mm_per_deg"], limit, reason=r["reason"])
