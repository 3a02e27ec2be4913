"""Trackers on the real generated videos (issue 13) against the hand-made ground truth in
``tests/data/real_videos/<clip>.json``: Lucas–Kanade (the offline default, its defaults) and plain
chained DIS (``d2f.flow.dis.ChainedDIS``, MEDIUM at long side 640, 2 px forward–backward check), on the
annotation's frame-0 points. Prints per clip and overall TAP-Vid δ_avg and AJ (at 256×256, TAP-Vid's
convention, and δ_avg at native pixels), occlusion accuracy, survival at the last frame and the share of
the survivors on target (≤ 8 native px from the annotation), *kept* (of the points the annotation
sees at the end, the share shown visible there) and *in object* (the visible ones inside the
annotation's outline of the object at the last frame, where it has one), the tracking time (median of
``--repeat`` runs) and the machine. Reads ``../shared/fixtures/real_videos`` relative to the repository
root. Not a test: nothing is asserted.

    OMP_NUM_THREADS=1 .venv/bin/python bench/real_videos.py [--clips open_drawer ...] [--repeat 1]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import describe  # noqa: E402

from d2f.flow.dis import ChainedDIS  # noqa: E402
from d2f.flow.motion import MotionTracker  # noqa: E402
from d2f.flow.inputs import read_video  # noqa: E402
from d2f.flow.tapvid import Annotation, survival, tapvid_metrics  # noqa: E402
from d2f.flow.track import LucasKanade  # noqa: E402

FIXTURES = ROOT.parent / "shared" / "fixtures" / "real_videos"
DATA = ROOT / "tests" / "data" / "real_videos"


TRACKERS = {"lk": LucasKanade, "dis": ChainedDIS, "motion": MotionTracker}


def fmt(x: float, pct: bool = True) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    return f"{100 * x:.1f}" if pct else f"{x:.2f}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--clips", nargs="*", help="clip names (default: every annotated clip)")
    ap.add_argument("--repeat", type=int, default=1, help="tracking runs per tracker and clip (the median time is shown)")
    ap.add_argument("--trackers", nargs="*", choices=sorted(TRACKERS), default=sorted(TRACKERS),
                    help="trackers to compare (default: all)")
    args = ap.parse_args()
    if not FIXTURES.is_dir():
        print(f"bench/real_videos.py: {FIXTURES} is absent (../shared/fixtures/real_videos): nothing to measure")
        return 0
    files = sorted(DATA.glob("*.json"))
    if args.clips:
        files = [f for f in files if f.stem in set(args.clips)]
    if not files:
        print(f"bench/real_videos.py: no annotation in {DATA}")
        return 1
    try:
        import cv2

        cv2.setNumThreads(int(os.environ.get("OMP_NUM_THREADS", "1")))
    except Exception:  # noqa: BLE001
        pass
    trackers = [TRACKERS[k]() for k in args.trackers]
    print(f"# machine: {describe()}")
    print("# δ_avg, AJ: TAP-Vid (thresholds 1/2/4/8/16 px) at 256x256 unless marked native; OA: occlusion accuracy;")
    print("# survival: queried points visible at the last frame; on target: of those, within 8 native px of the annotation;")
    print("# kept: of the points the annotation sees at the last frame, shown visible there; in object: of the visible ones,")
    print("# inside the annotation's outline of the object at the last frame (— where it has none)")
    print(f"# evaluated at the annotated frames after frame 0; time: median of {args.repeat} tracking run(s), decoding excluded\n")
    rows: dict[str, list] = {t.name: [] for t in trackers}
    for f in files:
        ann = Annotation.load(f)
        video = FIXTURES / ann.video
        if not video.is_file():
            print(f"{ann.clip}: video {video} absent, skipped\n")
            continue
        frames, _ = read_video(video)
        if frames.shape[0] != ann.num_frames or frames.shape[1:3] != (ann.size[1], ann.size[0]):
            print(f"{ann.clip}: video is {frames.shape[:3]}, the annotation expects {ann.num_frames}x{ann.size[1]}x{ann.size[0]}; skipped\n")
            continue
        print(f"## {ann.clip}: {ann.num_points} points, {len(ann.frames)} annotated frames, {ann.num_frames} frames "
              f"{ann.size[0]}x{ann.size[1]}; object in view at the end: {'yes' if ann.object_in_view_at_end else 'no'} "
              f"(annotated visible there: {int(ann.visible[-1].sum())}/{ann.num_points}); annotation ±{ann.accuracy_px:g} px\n")
        print("| tracker | δ_avg | AJ | δ_avg native | AJ native | OA | survival | on target | kept | in object | time [s] |")
        print("|---|---|---|---|---|---|---|---|---|---|---|")
        for tr in trackers:
            times = []
            for _ in range(max(1, args.repeat)):
                t0 = time.perf_counter()
                tracks, vis = tr.track(frames, ann.queries)
                times.append(time.perf_counter() - t0)
            m = tapvid_metrics(tracks, vis, ann)
            mn = tapvid_metrics(tracks, vis, ann, resolution=None)
            s = survival(tracks, vis, ann)
            rows[tr.name].append((m, mn, s, statistics.median(times)))
            print(f"| {tr.name} | {fmt(m['delta_avg'])} | {fmt(m['average_jaccard'])} | {fmt(mn['delta_avg'])} | "
                  f"{fmt(mn['average_jaccard'])} | {fmt(m['occlusion_accuracy'])} | "
                  f"{s['num_visible_last']}/{s['num_queried']} ({fmt(s['survival'])}) | "
                  f"{s['num_on_object']}/{s['num_visible_last']} ({fmt(s['on_object'])}) | "
                  f"{s['num_kept']}/{s['gt_visible_last']} ({fmt(s['kept'])}) | "
                  f"{(str(s['num_in_object']) + '/' + str(s['num_visible_last']) + ' (' + fmt(s['in_object']) + ')') if ann.object_polygon_last is not None else '—'} | "
                  f"{statistics.median(times):.2f} |")
        print()
        del frames
    print("## overall (mean over clips of the per-clip values; survival and on object pooled over points)\n")
    print("| tracker | clips | δ_avg | AJ | δ_avg native | AJ native | OA | survival | on target | kept | time [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name, r in rows.items():
        if not r:
            continue

        def mean(vals):
            v = [x for x in vals if not math.isnan(x)]
            return float(np.mean(v)) if v else float("nan")

        vl = sum(s["num_visible_last"] for _, _, s, _ in r)
        nq = sum(s["num_queried"] for _, _, s, _ in r)
        on = sum(s["num_on_object"] for _, _, s, _ in r)
        kp = sum(s["num_kept"] for _, _, s, _ in r)
        gv = sum(s["gt_visible_last"] for _, _, s, _ in r)
        print(f"| {name} | {len(r)} | {fmt(mean([m['delta_avg'] for m, _, _, _ in r]))} | "
              f"{fmt(mean([m['average_jaccard'] for m, _, _, _ in r]))} | {fmt(mean([n['delta_avg'] for _, n, _, _ in r]))} | "
              f"{fmt(mean([n['average_jaccard'] for _, n, _, _ in r]))} | {fmt(mean([m['occlusion_accuracy'] for m, _, _, _ in r]))} | "
              f"{vl}/{nq} ({fmt(vl / nq if nq else float('nan'))}) | {on}/{vl} ({fmt(on / vl if vl else float('nan'))}) | "
              f"{kp}/{gv} ({fmt(kp / gv if gv else float('nan'))}) | "
              f"{sum(t for _, _, _, t in r):.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
