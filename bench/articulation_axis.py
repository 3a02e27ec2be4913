"""Benchmark of the joint model fitted to the 3D object flow (issue 28, "axis accuracy"): per dream of an
articulated task (the offline `sim` dreamer, non-oracle perception), the fitted axis direction error
[deg], the axis line's distance from the true one near the part [m] (revolute) and the final opening's
error [deg or m], against the scene's true joint, which only this benchmark reads: the moved link's
pose at q = 0 and q = 0.05 gives its screw axis (the world's own kinematics, no scene parsing). Prints
the machine, per-dream lines and the medians. Not a test: nothing is asserted.

    OMP_NUM_THREADS=1 .venv/bin/python bench/articulation_axis.py --task open_oven --seeds 1000 1019

θ(t), the per-frame opening of the model (``flow.npz``'s articulation, the tracks' fit and what the
depth video shows after them), is compared with the dream's own per-frame joint value (the `sim`
dreamer's provenance ``joint_positions``, truth the pipeline never reads), both relative to frame 0 (the
drawer's dreams start partly open): the median over the frames from the part's first motion on of
|θ_model(t) − (θ_dream(t) − θ_dream(0))| per dream, and the final opening's error."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import describe  # noqa: E402


def true_joint(task: str, seed: int):
    """(kind, unit axis, a point on it, base frame) of the task's joint in its scene at ``seed``."""
    import d2f.sim
    from d2f.tasks.specs import task_spec

    spec = task_spec(task)
    world = d2f.sim.World.from_scene(spec.scene, seed)
    to_base = np.linalg.inv(np.asarray(world.robot_base_pose))
    q0 = np.asarray(world.joint_positions(spec.object), dtype=np.float64)
    names = list(world.joint_names(spec.object))
    k = names.index(spec.joint) if spec.joint in names else 0
    T0 = to_base @ np.asarray(world.link_pose(spec.object, spec.joint))
    q1 = q0.copy()
    q1[k] += 0.05
    world.set_joint_positions(spec.object, q1)
    T1 = to_base @ np.asarray(world.link_pose(spec.object, spec.joint))
    dT = T1 @ np.linalg.inv(T0)
    R, t = dT[:3, :3], dT[:3, 3]
    ang = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
    if ang < 1e-6:  # a slide
        return "prismatic", t / np.linalg.norm(t), T0[:3, 3]
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / (2 * np.sin(ang))
    p = np.linalg.lstsq(np.eye(3) - R, t, rcond=None)[0]  # a point the motion leaves fixed
    return "revolute", w, p


def q_errors(q, q_final: float, dream_q) -> tuple[float, float]:
    """The model's per-frame joint value ``q`` (T,) against the dream's ``dream_q`` (T,): the median
    |error| over the frames from the part's first motion on, and the final value's |error| [rad or m].
    The model's q is relative to frame 0 (`d2f.flow.articulation.Articulation`), so the dream's is
    taken so too: the drawer's dreams start partly open (the scene's initial 5-10 cm), and against its
    absolute value that initial opening counted as the model's error (6.8 cm median over 20 dreams)."""
    q, dream = np.asarray(q, dtype=np.float64), np.asarray(dream_q, dtype=np.float64)
    rel = dream - dream[0]
    moving = np.abs(rel) > 0.02 * abs(rel[-1])  # from the part's first motion
    return float(np.median(np.abs(q - rel)[moving])), abs(float(q_final) - float(rel[-1]))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--task", default="open_oven", choices=["open_oven", "open_drawer", "open_cabinet"])
    ap.add_argument("--seeds", type=int, nargs=2, default=[1000, 1019], metavar=("FIRST", "LAST"))
    a = ap.parse_args()
    from d2f.tasks.run import RunOptions, run_task

    print(describe())
    import tempfile

    from d2f.flow.objectflow import ObjectFlow

    rows = []
    for seed in range(a.seeds[0], a.seeds[1] + 1):
        t = time.perf_counter()
        with tempfile.TemporaryDirectory() as tmp:
            s = run_task(a.task, seed, tmp, RunOptions(write_artifacts=True, rollout_fps=0))
            flow_file = Path(tmp) / "flow.npz"
            model = ObjectFlow.load(flow_file).articulation if flow_file.is_file() else None
        art = (s.get("provenance") or {}).get("articulation") or {}
        dream_q = np.asarray(((s.get("provenance") or {}).get("video") or {}).get("joint_positions") or [], dtype=np.float64)
        kind, axis, point = true_joint(a.task, seed)
        if "axis" not in art:
            print(f"{seed}: no joint model ({art.get('status')}, {art.get('why_not')})")
            continue
        ax, org = np.asarray(art["axis"], dtype=np.float64), np.asarray(art["origin"], dtype=np.float64)
        ax = ax / np.linalg.norm(ax)  # rounded to 4 decimals in the summary
        err_dir = float(np.degrees(np.arccos(min(1.0, abs(ax @ axis)))))
        row = {"seed": seed, "kind": art.get("kind"), "dir_deg": err_dir}
        if kind == "revolute" and art.get("kind") == "revolute":
            row["line_m"] = float(np.linalg.norm(np.cross(axis, org - point)))  # the true line's distance at the fit's point
        final = art.get("final_deg", art.get("final_m"))
        row["final"] = final
        unit = np.degrees(1.0) if kind == "revolute" else 100.0  # deg or cm
        if model is not None and len(dream_q) == len(model.q):
            row["theta_err"], row["final_err"] = (unit * e for e in q_errors(model.q, model.q_final, dream_q))
            row["q0"] = float(dream_q[0]) * unit
        row["s"] = time.perf_counter() - t
        rows.append(row)
        print(f"{seed}: {row['kind']}, direction {err_dir:.2f} deg" + (f", line {1000 * row['line_m']:.1f} mm" if "line_m" in row else "")
              + f", final {final}" + (f" (error {row['final_err']:.2f} {'deg' if kind == 'revolute' else 'cm'}; "
                                      f"the dream's frame 0 at {row['q0']:.1f}), "
                                      f"theta(t) median error {row['theta_err']:.2f}" if "theta_err" in row else "")
              + f", {row['s']:.1f} s", flush=True)
    if rows:
        med = lambda k: float(np.median([r[k] for r in rows if k in r]))  # noqa: E731
        print(f"median over {len(rows)} dreams: direction {med('dir_deg'):.2f} deg"
              + (f", line {1000 * med('line_m'):.1f} mm" if any("line_m" in r for r in rows) else "")
              + (f", theta(t) {med('theta_err'):.2f}, final {med('final_err'):.2f} ({'deg' if rows[0]['kind'] == 'revolute' else 'cm'})"
                 if any("theta_err" in r for r in rows) else ""))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
