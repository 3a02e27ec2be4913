"""Benchmark of the flow front end on its offline defaults (issue 5): 192 frames at 1280×720, n = 1024,
a textured box moving and turning, box prompt + GrabCut, Lucas–Kanade with forward–backward check, and
both depth modes (provided depth video; rigid PnP). Prints the median of repeated runs per stage, the
sizes and the machine. Not a test: nothing is asserted."""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import describe  # noqa: E402

from d2f.flow import synthetic  # noqa: E402
from d2f.flow.depth import ProvidedDepth  # noqa: E402
from d2f.flow.inputs import make_inputs  # noqa: E402
from d2f.flow.localize import BoxGrabCut  # noqa: E402
from d2f.flow.pipeline import FlowOptions, FlowStages, extract_flow  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--frames", type=int, default=192)
    ap.add_argument("--width", type=int, default=1280)
    ap.add_argument("--height", type=int, default=720)
    ap.add_argument("-n", type=int, default=1024)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()

    t = time.perf_counter()
    # a bigger, nearer box than the tests' so that its mask holds well over 1024 × 100 pixels
    scene = synthetic.box_scene(num_frames=args.frames, width=args.width, height=args.height, seed=0,
                                size=(0.24, 0.20, 0.16), texture_size=512)
    print(f"# scene rendered in {time.perf_counter() - t:.1f} s (not timed below); mask {int(scene.mask0().sum())} px")
    print(f"# machine: {describe()}")
    print(f"# {args.frames} frames, {args.width}x{args.height}, n = {args.n}, median of {args.repeat} runs [s]")
    for mode in ("provided-depth", "rigid"):
        inputs = make_inputs(scene.frames, scene.rgb0, scene.depth0, scene.camera,
                             depth_video=scene.depth_video if mode == "provided-depth" else None)
        depth = ProvidedDepth(inputs.depth_video) if mode == "provided-depth" else "rigid"
        runs, totals = [], []
        for _ in range(args.repeat):
            t = time.perf_counter()
            flow = extract_flow(inputs, FlowStages(BoxGrabCut(scene.box0()), depth=depth), FlowOptions(n=args.n, seed=0))
            totals.append(time.perf_counter() - t)
            runs.append(flow.provenance["timings_s"])
        gt, gv, _ = scene.ground_truth(flow.query_px)
        err = np.linalg.norm(flow.points - gt, axis=2)[flow.visible]
        recall = (flow.visible & gv).sum() / gv.sum()
        print(f"\n{mode}: n = {flow.num_points}, median 3D error {1000 * np.median(err):.2f} mm, "
              f"{100 * recall:.1f}% of truly visible points visible")
        print("| stage | median [s] |\n|---|---|")
        for k in runs[0]:
            print(f"| {k} | {statistics.median(r[k] for r in runs):.3f} |")
        print(f"| **total** | **{statistics.median(totals):.3f}** |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
