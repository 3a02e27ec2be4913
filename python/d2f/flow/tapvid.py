"""TAP-Vid metrics and survival of 2D point tracks against hand-made ground truth (issue 13).

Metrics of Doersch et al., "TAP-Vid: A Benchmark for Tracking Any Point in a Video", NeurIPS 2022
(Sec. 3 and ``tapnet``'s ``compute_tapvid_metrics``, "query first" mode), evaluated only at the
frames the annotation holds, excluding the query frame 0:

- position accuracy δ^x: share of ground-truth-visible (point, frame) pairs whose predicted position
  is within x px (strictly less, as in tapnet), for x in 1, 2, 4, 8, 16; the predicted visibility is
  ignored here; a NaN prediction (a tracker that gave no position) counts as wrong. δ_avg: their mean.
- occlusion accuracy: share of evaluated (point, frame) pairs whose predicted visibility equals the
  ground truth's.
- Jaccard at x: TP / (TP + FP + FN) with TP = visible in both and within x; FP = predicted visible but
  occluded in the truth, or visible in both and not within x; FN = visible in the truth and predicted
  occluded or not within x. AJ: the mean over the thresholds.

Distances are in pixels of a resolution the caller chooses: ``resolution=None`` for the video's
native pixels, or ``(256, 256)`` (TAP-Vid's: u scaled by 256/W and v by 256/H) or any (W', H').
The result says which (``"resolution"``). At 256×256 one 1280×720 native pixel is 0.2 × 0.36 px.

Survival (our addition, issue 13): at the clip's last frame, the share of the queried points the
tracker calls visible (``survival``), and the share of those that are on the target — within
``radius_px`` (native px, default 8) of the annotated position; a point predicted visible where the
annotation says occluded counts as off target (``on_object``, the strict form). A tracker that is
right cannot show a point the annotation calls occluded there (the microwaves' queried inner faces
face the cavity once shut; the drawer's handle is below the image), so two more: ``kept``, the share
of the points the annotation sees at the end that the tracker shows visible there, and — when the
annotation outlines the object at the last frame (``object_polygon_last``) — ``in_object``, the
share of the tracker's visible points inside that outline (on the object, whichever part: not left
on the background or the hand beside it).

Edge cases: an empty denominator gives NaN (no ground-truth-visible pair: δ and AJ are NaN; no
evaluated pair: occlusion accuracy is NaN; no point predicted visible at the end: the on-object share
is NaN); the counts beside every number let a reader tell. A frame without any visible ground-truth
point contributes to occlusion accuracy and to the false positives only.

Annotation files (JSON, ``tests/data/real_videos/<clip>.json``) are read and checked by
:class:`Annotation`; the schema is its ``from_dict``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

THRESHOLDS_PX = (1, 2, 4, 8, 16)
TAPVID_RESOLUTION = (256, 256)
FORMAT = "d2f tapvid annotation"
VERSION = 1


@dataclass
class Annotation:
    """Hand-placed ground truth of one clip.

    ``clip``: name; ``video``: the video file relative to the fixture folder (``real_videos/``);
    ``size``: (W, H) [px]; ``num_frames``: T of the video; ``frames`` (K,) int: the annotated frame
    indices, ascending, the first 0 and the last T − 1; ``queries`` (n×2) [px]: the points at frame 0;
    ``points`` (K×n×2) [px] with NaN where ``visible`` (K×n) is False (occluded or out of view);
    ``object``: what the task object is; ``object_in_view_at_end``: whether it is still in view at the
    last frame; ``identifiable_at_end`` (optional, default true): false when the object is in view at
    the end but so changed (a jacket unfolded) that none of its frame-0 points can be placed on it;
    ``leaves_view``: whether it leaves the view during the clip; ``method`` and
    ``accuracy_px``: how the positions were placed and their estimated accuracy; ``where``: per point,
    which part of the object it is on; ``notes``: free text; ``object_polygon_last`` (optional,
    m×2 [px]): the object's outline at the last frame, by eye (None: not outlined).
    """

    clip: str
    video: str
    size: tuple[int, int]
    num_frames: int
    frames: np.ndarray
    queries: np.ndarray
    points: np.ndarray
    visible: np.ndarray
    object: str
    object_in_view_at_end: bool
    leaves_view: bool
    method: str
    accuracy_px: float
    instruction: str = ""
    where: list[str] = field(default_factory=list)
    notes: str = ""
    identifiable_at_end: bool = True
    object_polygon_last: np.ndarray | None = None

    @property
    def num_points(self) -> int:
        return int(self.queries.shape[0])

    @classmethod
    def load(cls, path: str | Path) -> "Annotation":
        from d2f._json import read_json

        path = Path(path)
        d = read_json(path, "annotation")
        try:
            return cls.from_dict(d)
        except ValueError as e:
            raise ValueError(f"annotation {path}: {e}") from e

    @classmethod
    def from_dict(cls, d: dict) -> "Annotation":
        """Check and read the JSON form; every mistake is a ``ValueError`` naming the field.

        ``{"format": "d2f tapvid annotation", "version": 1, "clip", "video", "size": [W, H],
        "num_frames": T, "frames": [0, …, T−1], "object", "instruction", "object_in_view_at_end",
        "leaves_view", "method", "accuracy_px", "notes", "points": [{"id", "where", "query": [u, v],
        "track": [[u, v] or null per annotated frame]}]}``.
        """
        if not isinstance(d, dict):
            raise ValueError(f"expected a JSON object, got {type(d).__name__}")
        for k in ("clip", "video", "size", "num_frames", "frames", "points", "object", "object_in_view_at_end",
                  "leaves_view", "method", "accuracy_px"):
            if k not in d:
                raise ValueError(f"missing field {k!r}")
        if d.get("format", FORMAT) != FORMAT or int(d.get("version", VERSION)) != VERSION:
            raise ValueError(f"expected format {FORMAT!r} version {VERSION}, got {d.get('format')!r} version {d.get('version')}")
        size = d["size"]
        if not (isinstance(size, list) and len(size) == 2 and all(isinstance(x, int) and x > 0 for x in size)):
            raise ValueError(f"expected size as [W, H] positive integers, got {size!r}")
        W, H = size
        T = d["num_frames"]
        if not isinstance(T, int) or T < 2:
            raise ValueError(f"expected num_frames an integer ≥ 2, got {T!r}")
        frames = d["frames"]
        if (not isinstance(frames, list) or len(frames) < 2 or not all(isinstance(t, int) for t in frames)
                or frames != sorted(set(frames)) or frames[0] != 0 or frames[-1] != T - 1):
            raise ValueError(f"expected frames as ascending distinct integers from 0 to the last frame {T - 1}, got {frames!r}")
        pts = d["points"]
        if not isinstance(pts, list) or not pts:
            raise ValueError("expected at least one point in 'points'")
        K, n = len(frames), len(pts)
        queries = np.zeros((n, 2))
        points = np.full((K, n, 2), np.nan)
        visible = np.zeros((K, n), bool)
        where = []
        for i, p in enumerate(pts):
            q = p.get("query") if isinstance(p, dict) else None
            tr = p.get("track") if isinstance(p, dict) else None
            if not _is_uv(q, W, H):
                raise ValueError(f"point {i}: expected query [u, v] inside the {W}x{H} image, got {q!r}")
            if not isinstance(tr, list) or len(tr) != K:
                raise ValueError(f"point {i}: expected a track of {K} entries (one per annotated frame), got "
                                 f"{len(tr) if isinstance(tr, list) else type(tr).__name__}")
            for k, uv in enumerate(tr):
                if uv is None:
                    continue
                if not _is_uv(uv, W, H):
                    raise ValueError(f"point {i}, frame {frames[k]}: expected [u, v] inside the {W}x{H} image or null, got {uv!r}")
                points[k, i] = uv
                visible[k, i] = True
            if not visible[0, i] or not np.allclose(points[0, i], q):
                raise ValueError(f"point {i}: the track's frame-0 entry {tr[0]!r} must equal its query {q!r}")
            queries[i] = q
            where.append(str(p.get("where", "")))
        acc = d["accuracy_px"]
        if not isinstance(acc, (int, float)) or not math.isfinite(acc) or acc <= 0:
            raise ValueError(f"expected accuracy_px > 0, got {acc!r}")
        for k in ("object_in_view_at_end", "leaves_view", "identifiable_at_end"):
            if not isinstance(d.get(k, True), bool):
                raise ValueError(f"expected {k} true or false, got {d[k]!r}")
        poly = d.get("object_polygon_last")
        if poly is not None:
            if not (isinstance(poly, list) and len(poly) >= 3 and all(_is_uv(uv, W, H) for uv in poly)):
                raise ValueError(f"expected object_polygon_last as at least 3 [u, v] inside the {W}x{H} image, got {poly!r}")
            poly = np.asarray(poly, np.float64)
        return cls(str(d["clip"]), str(d["video"]), (W, H), T, np.array(frames), queries, points, visible,
                   str(d["object"]), d["object_in_view_at_end"], d["leaves_view"], str(d["method"]), float(acc),
                   str(d.get("instruction", "")), where, str(d.get("notes", "")), d.get("identifiable_at_end", True),
                   poly)

    def to_dict(self) -> dict:
        pts = []
        for i in range(self.num_points):
            tr = [[round(float(u), 1), round(float(v), 1)] if self.visible[k, i] else None
                  for k, (u, v) in enumerate(self.points[:, i])]
            pts.append({"id": i, "where": self.where[i] if i < len(self.where) else "",
                        "query": [float(self.queries[i, 0]), float(self.queries[i, 1])], "track": tr})
        return {"format": FORMAT, "version": VERSION, "clip": self.clip, "video": self.video, "size": list(self.size),
                "num_frames": self.num_frames, "frames": [int(t) for t in self.frames], "object": self.object,
                "instruction": self.instruction, "object_in_view_at_end": self.object_in_view_at_end,
                "leaves_view": self.leaves_view, "identifiable_at_end": self.identifiable_at_end,
                "method": self.method, "accuracy_px": self.accuracy_px,
                "notes": self.notes, "points": pts,
                **({} if self.object_polygon_last is None
                   else {"object_polygon_last": [[float(u), float(v)] for u, v in self.object_polygon_last]})}


def _is_uv(uv, W: int, H: int) -> bool:
    return (isinstance(uv, list) and len(uv) == 2 and all(isinstance(x, (int, float)) and math.isfinite(x) for x in uv)
            and -0.5 <= uv[0] <= W - 0.5 and -0.5 <= uv[1] <= H - 0.5)


# --- metrics on arrays -------------------------------------------------------------------------------
def _check_pred(tracks, visible, n: int | None = None, T: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    tr = np.asarray(tracks, dtype=np.float64)
    vis = np.asarray(visible)
    if tr.ndim != 3 or tr.shape[2] != 2:
        raise ValueError(f"expected tracks as (T, n, 2) [px], got shape {tr.shape}")
    if vis.shape != tr.shape[:2]:
        raise ValueError(f"expected visibility of shape {tr.shape[:2]} (T, n) to match the tracks, got {vis.shape}")
    if vis.dtype != bool:
        raise ValueError(f"expected visibility as bool, got {vis.dtype}")
    if n is not None and tr.shape[1] != n:
        raise ValueError(f"expected tracks of the annotation's {n} points, got {tr.shape[1]}")
    if T is not None and tr.shape[0] != T:
        raise ValueError(f"expected tracks over the clip's {T} frames, got {tr.shape[0]}")
    return tr, vis


def _ratio(a: int, b: int) -> float:
    return float(a) / b if b else float("nan")


def tapvid_metrics_arrays(pred_tracks: np.ndarray, pred_visible: np.ndarray, gt_tracks: np.ndarray,
                          gt_visible: np.ndarray, *, evaluate: np.ndarray | None = None,
                          scale: tuple[float, float] = (1.0, 1.0),
                          thresholds: tuple[float, ...] = THRESHOLDS_PX) -> dict:
    """TAP-Vid metrics of (K×n×2) [px] predictions against (K×n×2) [px] ground truth at the same K frames.

    ``pred_visible``, ``gt_visible``: (K×n) bool; ``gt_tracks`` may hold NaN where ``gt_visible`` is
    False. ``evaluate`` (K×n) bool: the pairs that count (default: all — pass False for query frames);
    ``scale`` (s_u, s_v): distances are taken after multiplying u by s_u and v by s_v (e.g. 256/W,
    256/H); ``thresholds`` in those scaled pixels. Returns ``delta`` {x: share}, ``delta_avg``,
    ``jaccard`` {x: value}, ``average_jaccard``, ``occlusion_accuracy`` and the counts
    ``num_evaluated``, ``num_gt_visible`` (NaN where a denominator is 0).
    """
    pt, pv = _check_pred(pred_tracks, pred_visible)
    gt = np.asarray(gt_tracks, dtype=np.float64)
    gv = np.asarray(gt_visible, dtype=bool)
    if gt.shape != pt.shape or gv.shape != pv.shape:
        raise ValueError(f"expected ground truth of the predictions' shapes {pt.shape} and {pv.shape}, got {gt.shape} and {gv.shape}")
    ev = np.ones_like(gv) if evaluate is None else np.asarray(evaluate, dtype=bool)
    if ev.shape != gv.shape:
        raise ValueError(f"expected evaluate of shape {gv.shape}, got {ev.shape}")
    s = np.asarray(scale, dtype=np.float64).reshape(2)
    d = np.linalg.norm((pt - gt) * s, axis=2)  # NaN where either side has no position
    gv_e = gv & ev
    n_vis = int(gv_e.sum())
    out: dict = {"delta": {}, "jaccard": {}}
    for x in thresholds:
        within = np.nan_to_num(d, nan=np.inf) < x
        correct = int((within & gv_e).sum())
        tp = int((within & pv & gv_e).sum())
        fp = int((ev & pv & (~gv | ~within)).sum())
        out["delta"][x] = _ratio(correct, n_vis)
        out["jaccard"][x] = _ratio(tp, n_vis + fp)  # TP + FN = n_vis
    out["delta_avg"] = float(np.mean(list(out["delta"].values()))) if n_vis else float("nan")
    aj = list(out["jaccard"].values())
    out["average_jaccard"] = float(np.mean(aj)) if not any(map(math.isnan, aj)) else float("nan")
    out["occlusion_accuracy"] = _ratio(int(((pv == gv) & ev).sum()), int(ev.sum()))
    out["num_evaluated"] = int(ev.sum())
    out["num_gt_visible"] = n_vis
    return out


# --- metrics against an annotation --------------------------------------------------------------------
def tapvid_metrics(tracks: np.ndarray, visible: np.ndarray, annotation: Annotation, *,
                   resolution: tuple[int, int] | None = TAPVID_RESOLUTION,
                   thresholds: tuple[float, ...] = THRESHOLDS_PX) -> dict:
    """TAP-Vid metrics of a tracker's output on the annotation's queries.

    ``tracks`` (T×n×2) [px, native] and ``visible`` (T×n) bool over the whole clip (T = the
    annotation's ``num_frames``, n its points, in its order); evaluated at the annotated frames after
    frame 0. ``resolution``: (W', H') the thresholds are in (default TAP-Vid's 256×256), or None for
    native pixels. The result (see :func:`tapvid_metrics_arrays`) adds ``"resolution"``: ``"256x256"``
    or ``"native 1280x720"``.
    """
    tr, vis = _check_pred(tracks, visible, annotation.num_points, annotation.num_frames)
    W, H = annotation.size
    if resolution is None:
        scale, label = (1.0, 1.0), f"native {W}x{H}"
    else:
        rw, rh = resolution
        if rw <= 0 or rh <= 0:
            raise ValueError(f"expected a positive resolution (W, H), got {resolution}")
        scale, label = (rw / W, rh / H), f"{rw}x{rh}"
    f = annotation.frames
    ev = np.ones(annotation.visible.shape, bool)
    ev[f == 0] = False  # the query frame is not evaluated (TAP-Vid "query first")
    out = tapvid_metrics_arrays(tr[f], vis[f], annotation.points, annotation.visible, evaluate=ev, scale=scale,
                                thresholds=thresholds)
    out["resolution"] = label
    return out


def survival(tracks: np.ndarray, visible: np.ndarray, annotation: Annotation, *, radius_px: float = 8.0) -> dict:
    """Survival at the clip's last frame (see the module): ``survival`` = visible there / queried;
    ``on_object`` = the share of those within ``radius_px`` [native px] of the annotated position
    (annotated occluded: off target); ``kept`` = of the points the annotation sees there, the share
    shown visible; ``in_object`` = the share of the visible ones inside ``object_polygon_last`` (NaN
    without an outline). Counts ``num_queried``, ``num_visible_last``, ``num_on_object``,
    ``gt_visible_last``, ``num_kept``, ``num_in_object``."""
    tr, vis = _check_pred(tracks, visible, annotation.num_points, annotation.num_frames)
    last = annotation.num_frames - 1
    gv = annotation.visible[-1]
    pv = vis[last]
    d = np.linalg.norm(tr[last] - annotation.points[-1], axis=1)
    on = pv & gv & (np.nan_to_num(d, nan=np.inf) <= radius_px)
    n = annotation.num_points
    kept = pv & gv
    n_in, in_share = 0, float("nan")
    if annotation.object_polygon_last is not None:
        import cv2

        poly = annotation.object_polygon_last.astype(np.float32).reshape(-1, 1, 2)
        inside = np.array([bool(pv[i]) and np.all(np.isfinite(tr[last, i]))
                           and cv2.pointPolygonTest(poly, (float(tr[last, i, 0]), float(tr[last, i, 1])), False) >= 0
                           for i in range(n)])
        n_in = int(inside.sum())
        in_share = _ratio(n_in, int(pv.sum()))
    return {"survival": _ratio(int(pv.sum()), n), "on_object": _ratio(int(on.sum()), int(pv.sum())),
            "kept": _ratio(int(kept.sum()), int(gv.sum())), "in_object": in_share,
            "num_queried": n, "num_visible_last": int(pv.sum()), "num_on_object": int(on.sum()),
            "gt_visible_last": int(gv.sum()), "num_kept": int(kept.sum()), "num_in_object": n_in,
            "radius_px": float(radius_px)}


def evaluate(tracks: np.ndarray, visible: np.ndarray, annotation: Annotation, *,
             resolution: tuple[int, int] | None = TAPVID_RESOLUTION, radius_px: float = 8.0) -> dict:
    """:func:`tapvid_metrics` and :func:`survival` in one dict (``"tapvid"``, ``"survival"``)."""
    return {"tapvid": tapvid_metrics(tracks, visible, annotation, resolution=resolution),
            "survival": survival(tracks, visible, annotation, radius_px=radius_px)}
