"""One task end to end on the offline default, non-oracle perception: the robot's RGB-D view and one
click on the bread (the simulator plays the user here) → the sim dreamer's video of a hand putting
the bread in the bowl → 3D object flow → grasp → rigid-grasp plan → Bullet execution → the paper's
success test (the simulator plays the judge). Small settings; writes nothing (``d2f run --out DIR``
writes artefacts).
Run: `.venv/bin/python examples/05_run_task.py` after `make`.
"""

from d2f.tasks.run import RunOptions, run_task

s = run_task("bread_in_bowl", seed=3, options=RunOptions(frames=40, num_points=200, steps=32))
print(f"perception oracle: {s['perception']['oracle']}; click {s['perception']['click']}")
print(f"grasp by {s['grasp']['reason']} ({s['grasp']['candidates']} candidates), plan {s['plan']['status']} "
      f"{s['plan']['duration_s']:.1f} s, flow frames {s['flow_window']['frames']}")
print(f"success: {s['success']} — {s['judge']}")
print("timings [s]: " + ", ".join(f"{k} {v:.2f}" for k, v in s["timings_s"].items()))
if not s["success"]:
    raise SystemExit(f"{s['stage']}: {s['reason']}")
