"""Simulation benchmark (issue 4): real-time factor of the Push-T and bread scenes and the render rate.

- Push-T: random pushes on the T-block (the pusher in contact most of the time); target >= 100x.
- Put Bread in Bowl: the Franka (9 joint motors) following a joint trajectory over the table with the
  bread and the 17-piece bowl in contact with the table; target >= 20x.
- Rendering RGB + depth + segmentation at 640x480 from each scene's first camera; target >= 30 fps.

Prints medians of repeated runs, the problem sizes and the machine. Not a test: nothing is asserted.
Run: .venv/bin/python bench/sim.py
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import d2f.sim as sim

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import describe  # noqa: E402


def rtf_push_t(repeats: int, pushes: int) -> tuple[float, float]:
    rates = []
    sim_seconds = 0.0
    for r in range(repeats):
        w = sim.World.from_scene("push_t", seed=r)
        rng = np.random.default_rng(r)
        t0, s0 = time.perf_counter(), w.time
        for _ in range(pushes):
            T = w.body_pose("tblock")
            a = rng.uniform(-np.pi, np.pi)
            d = np.array([np.cos(a), np.sin(a)])
            start = T[:2, 3] - 0.17 * d + rng.uniform(-0.03, 0.03, 2)
            w.push(c_x=start[0], c_y=start[1], dir_x=d[0], dir_y=d[1], distance=0.12)
            if abs(T[0, 3] - 0.55) > 0.2 or abs(T[1, 3]) > 0.2:
                reset = np.eye(4)
                reset[:3, 3] = [0.55, 0.0, 0.02]
                w.set_body_pose("tblock", reset)
        wall = time.perf_counter() - t0
        sim_seconds = w.time - s0
        rates.append(sim_seconds / wall)
    return float(np.median(rates)), sim_seconds


def rtf_bread(repeats: int, seconds: float) -> tuple[float, float]:
    rates = []
    for r in range(repeats):
        w = sim.World.from_scene("bread_in_bowl", seed=r)
        q0 = w.robot_q
        t = np.linspace(0.0, seconds, 21)
        q = q0 + 0.3 * np.sin(2 * np.pi * t / seconds)[:, None] * np.array([1.0, 0.5, 0.0, 0.5, 0.0, 0.5, 1.0])
        t0, s0 = time.perf_counter(), w.time
        w.follow_trajectory(t, q, settle_time=0.0)
        w.gripper_close(force=20.0, duration=0.5)
        rates.append((w.time - s0) / (time.perf_counter() - t0))
    return float(np.median(rates)), seconds + 0.5


def render_fps(scene: str, repeats: int, frames: int) -> float:
    w = sim.World.from_scene(scene, seed=0)
    cam = w.cameras[0]
    w.render(cam)
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(frames):
            w.render(cam)
        rates.append(frames / (time.perf_counter() - t0))
    return float(np.median(rates))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="fewer pushes and frames (smoke run)")
    args = ap.parse_args(argv)
    pushes, seconds, frames = (5, 1.0, 3) if args.quick else (40, 5.0, 20)
    print(f"machine: {describe()}")
    print(f"median of {args.repeats} runs; physics: step 1/240 s, one thread; render: two threads")
    print()
    print("| measurement | size | result | target |")
    print("|---|---|---|---|")
    rtf, simsec = rtf_push_t(args.repeats, pushes)
    print(f"| Push-T real-time factor | {pushes} pushes, {simsec:.1f} s simulated, T-block + pusher | {rtf:.0f}x | >= 100x |")
    rtf, simsec = rtf_bread(args.repeats, seconds)
    print(f"| Bread-in-bowl real-time factor | Franka trajectory {simsec:.1f} s, bread + 17-piece bowl | {rtf:.0f}x | >= 20x |")
    for scene in ("push_t", "bread_in_bowl", "open_oven"):
        fps = render_fps(scene, args.repeats, frames)
        print(f"| render {scene} (rgb+depth+seg) | 640x480, {frames} frames | {fps:.1f} frames/s | >= 30 |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
