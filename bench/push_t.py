"""Push-T planning benchmark (issue 7): candidates per second of each dynamics model and planning time
per push (target <= 0.5 s with the particle model, r = 100 candidates, on the 2-core CPU machine).

One planning step = t* and the subgoal (`d2f.plan.nearest_frame`), r contact-making pushes sampled
against the T's footprint, the model's prediction of the tracked points under each, the cost against
the subgoal — exactly `d2f.pusht.planner.plan_push`. The particle model also needs the scene's
particles (`observe`: four fused 640x480 cameras, 1.5 cm voxels, normals, k-NN graph), timed
separately: in the rendered observation mode it runs once per push; the T's pose registration
(`estimate_pose`) likewise. The tracked points are the dreamed flow's (`d2f.pusht.dream`).

Prints medians over repeated steps, the problem sizes, torch's thread count and the machine. Not a
test: nothing is asserted. Run: .venv/bin/python bench/push_t.py [--r 100] [--repeats 15]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import describe  # noqa: E402


def _median_time(fn, repeats: int) -> tuple[float, object]:
    out, times = None, []
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times)), out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--r", type=int, default=100, help="candidates per planning step (the eval's default)")
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--state", type=int, default=3, help="initial state (scene seed)")
    ap.add_argument("--checkpoint-dir", default=None)
    args = ap.parse_args()

    import torch

    import d2f.sim
    from d2f.pusht import TShape, observe_particles, pose2d, pose_from_2d, sample_pushes
    from d2f.pusht.dream import dreamed_flow
    from d2f.pusht.observe import estimate_pose, t_points
    from d2f.pusht.planner import plan_push
    from d2f.pusht.dynamics import load_model

    shape = TShape.from_scene("push_t")
    world = d2f.sim.World.from_scene("push_t", args.state)
    from d2f.pusht.perception import Perception

    T0 = pose_from_2d(estimate_pose(t_points(world, shape), shape))  # registered, as the pipeline does
    t_seg, _ = _median_time(lambda: Perception(shape).fused(world), max(3, args.repeats // 3))
    t_flow = time.perf_counter()
    flow = dreamed_flow(args.state)
    t_flow = time.perf_counter() - t_flow
    keep = flow.visible[0]
    points, vis = flow.points[:, keep], flow.visible[:, keep]
    xyz = points[0]
    body = (xyz - T0[:3, 3]) @ T0[:3, :3]
    obs = observe_particles(world, shape, seed=0)
    t_obs, _ = _median_time(lambda: observe_particles(world, shape, seed=0), max(3, args.repeats // 3))
    t_reg, _ = _median_time(lambda: estimate_pose(t_points(world, shape), shape), max(3, args.repeats // 3))
    from d2f.pusht import Push
    from d2f.pusht.track import PushTracker

    def one_push(tracked: bool, rng) -> float:
        """Seconds for a random push from the initial state, simulated alone or tracked (the task camera
        rendered at 30 fps, LK, lifting, fit: the 'tracked' mode)."""
        w = d2f.sim.World.from_scene("push_t", args.state)
        p = Push.from_array(sample_pushes(shape, pose2d(T0), 1, seed=int(rng.integers(1 << 30)))[0])
        t = time.perf_counter()
        if tracked:
            PushTracker(w).push(p, xyz)
        else:
            p.execute(w)
        return time.perf_counter() - t

    rng = np.random.default_rng(0)
    t_tracked = float(np.median([one_push(True, rng) for _ in range(5)]))
    rng = np.random.default_rng(0)
    t_plain = float(np.median([one_push(False, rng) for _ in range(5)]))
    cands = sample_pushes(shape, pose2d(T0), args.r, seed=0)
    t_sample, _ = _median_time(lambda: sample_pushes(shape, pose2d(T0), args.r, seed=0), args.repeats)

    print(f"machine: {describe()}; torch {torch.__version__}, {torch.get_num_threads()} threads")
    print(f"sizes: r = {args.r} candidates, {len(xyz)} tracked flow points (of {flow.num_points}), flow {flow.num_frames} frames, "
          f"{len(obs)} scene particles ({int(obs.object.sum())} on the T); medians of {args.repeats} steps")
    print(f"dreamed flow for one initial state (render 81 frames + d2f.flow): {t_flow:.2f} s, once per initial state")
    print(f"per push, observation: scene particles (4 cameras) {1000 * t_obs:.0f} ms, T pose registration "
          f"{1000 * t_reg:.0f} ms (each includes rendering 4 cameras and segmenting the T from their RGB-D: "
          f"{1000 * t_seg:.0f} ms); push sampling {1000 * t_sample:.1f} ms")
    print(f"per push, execution: simulated push {1000 * t_plain:.0f} ms; the same push tracked (30 fps renders + LK + "
          f"lifting + fit, 'tracked' mode) {1000 * t_tracked:.0f} ms\n")
    print("| dynamics | candidates/s | predict r [ms] | plan_push [ms] | + observe (particle) [ms] | per push, rendered mode [ms] |")
    print("|---|---|---|---|---|---|")
    for name in ("heuristic", "pose", "pose-block", "particle"):
        model = load_model(name, args.checkpoint_dir)
        observe_ms = 0.0
        if hasattr(model, "track"):
            model.track(body)
        if hasattr(model, "observe"):
            t_o, _ = _median_time(lambda: model.observe(obs), args.repeats)
            observe_ms = 1000 * t_o
        t_pred, _ = _median_time(lambda: model.predict_batch(xyz, cands), args.repeats)
        t_plan, _ = _median_time(lambda: plan_push(model, xyz, points, vis, shape, body_points=body, r=args.r, seed=1),
                                 args.repeats)
        per_push = 1000 * (t_plan + t_reg + (t_obs if hasattr(model, "observe") else 0.0)) + observe_ms
        print(f"| {name} | {args.r / t_pred:,.0f} | {1000 * t_pred:.1f} | {1000 * t_plan:.1f} | {observe_ms:.1f} | {per_push:.0f} |")
    print("\ntarget: planning time per push <= 500 ms with the particle model (plan_push + its observe)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
