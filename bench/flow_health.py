"""Benchmark of the flow health check (issue 13) on the real generated videos of the fixtures: per
clip the verdict and each check's severity and value, with the time of tracking (``--tracker``: the
real-video tracker ``motion``, the offline default, or ``lk``/``dis``), of the check and their sum (issue
13's target: ≤ 10 s for 192 frames at 1280×720) and the process's CPU time for both (what a busy machine's
wall clock hides), decoding excluded. The object's frame-0 mask is the convex hull of the hand
annotation's query points (tests/data/real_videos), dilated by 15 px — a stand-in for the user's box;
the queries are 400 points sampled in it. *End*: of those, how many are visible at the last frame and,
where the annotation outlines the object there (``object_polygon_last``), the share of them inside
the outline (on the object, not left on the background). Reads ../shared/fixtures/real_videos; exits with a message
when absent. Not a test: nothing is asserted.

    OMP_NUM_THREADS=1 .venv/bin/python bench/flow_health.py [--tracker motion|lk|dis]"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import describe  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
VIDEOS = ROOT.parent / "shared" / "fixtures" / "real_videos"


def main() -> int:
    from d2f.flow import make_tracker, read_video
    from d2f.flow.health import assess, tracker_evidence

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tracker", default="motion", choices=["motion", "lk", "dis"])
    args = ap.parse_args()
    cv2.setNumThreads(int(os.environ.get("OMP_NUM_THREADS", "1")))

    if not VIDEOS.is_dir():
        print(f"no fixture videos at {VIDEOS}: nothing to measure")
        return 0
    print(f"# machine: {describe()}")
    print(f"# tracker: {args.tracker}")
    print("| clip | frames | usable | camera_motion | morphing | hallucination | track_survival | motion | end: visible (in object) | track [s] | health [s] | sum [s] | CPU [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for ann_path in sorted((ROOT / "tests" / "data" / "real_videos").glob("*.json")):
        ann = json.loads(ann_path.read_text())
        frames, _ = read_video(VIDEOS / ann["video"])
        q0 = np.array([p["query"] for p in ann["points"]], dtype=np.float32)
        mask = np.zeros(frames.shape[1:3], np.uint8)
        cv2.fillConvexPoly(mask, cv2.convexHull(q0).astype(np.int32), 1)
        mask = cv2.dilate(mask, np.ones((31, 31), np.uint8)).astype(bool)
        v, u = np.nonzero(mask)
        pick = np.random.default_rng(0).choice(len(u), min(400, len(u)), replace=False)
        queries = np.stack([u[pick], v[pick]], axis=1).astype(np.float64)
        t, c = time.perf_counter(), time.process_time()
        tracker = make_tracker(args.tracker)
        if getattr(tracker, "takes_mask", False):
            tracks, vis = tracker.track(frames, queries, mask=mask)
        else:
            tracks, vis = tracker.track(frames, queries)
        t_track = time.perf_counter() - t
        t = time.perf_counter()
        deformable = any(w in ann["clip"] for w in ("jacket", "pasta"))
        r = assess(frames, tracks, vis, mask, deformable=deformable, **tracker_evidence(tracker))
        t_health = time.perf_counter() - t
        cpu = time.process_time() - c  # this process's CPU time: what a busy machine's wall hides
        cells = [f"{c.severity} ({c.value:.3g})" if c.value is not None else c.severity for c in r.checks.values()]
        end = vis[-1]
        cell = f"{int(end.sum())}/{len(queries)}"
        if ann.get("object_polygon_last"):
            poly = np.asarray(ann["object_polygon_last"], np.float32).reshape(-1, 1, 2)
            inside = sum(cv2.pointPolygonTest(poly, (float(x), float(y)), False) >= 0 for x, y in tracks[-1][end])
            cell += f" ({100 * inside / max(int(end.sum()), 1):.0f} %)"
        cells.append(cell)
        print(f"| {ann['clip']} | {len(frames)} | {'yes' if r.usable else 'no'} | " + " | ".join(cells) +
              f" | {t_track:.2f} | {t_health:.2f} | {t_track + t_health:.2f} | {cpu:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
