"""One task end to end on the offline default: the sim dreamer's video of a hand putting the bread
in the bowl → 3D object flow → grasp chosen by the thumb → rigid-grasp plan → Bullet execution →
the paper's success test. Small settings; writes nothing (``d2f run --out DIR`` writes artefacts).
Run: `.venv/bin/python examples/05_run_task.py` after `make`.
"""

from d2f.tasks.run import RunOptions, run_task

s = run_task("bread_in_bowl", seed=3, options=RunOptions(frames=40, num_points=200, steps=32))
print(f"grasp by {s['grasp']['reason']} ({s['grasp']['candidates']} candidates), plan {s['plan']['status']} "
      f"{s['plan']['duration_s']:.1f} s, flow frames {s['flow_window']['frames']}")
print(f"success: {s['success']} — {s['judge']}")
print("timings [s]: " + ", ".join(f"{k} {v:.2f}" for k, v in s["timings_s"].items()))
if not s["success"]:
    raise SystemExit(f"{s['stage']}: {s['reason']}")
