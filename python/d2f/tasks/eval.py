"""``d2f eval``: N randomised trials per task and a table in the shape of the paper's (issue 6)."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from d2f._atomic import write_bytes_atomic
from d2f.tasks.run import RunOptions, run_task
from d2f.tasks.specs import task_spec

__all__ = ["evaluate_tasks", "format_table"]


def format_table(rows: list[dict], command: str = "", oracle: bool = False, tracker: str | None = None) -> str:
    """Markdown: task | successes | mean metric | failures by stage, under a line saying whether
    perception was oracle (simulator truth) or not, and which 2D tracker made the flows."""
    lines = [("Perception: **oracle** (simulator truth stands in for perception — an upper bound)" if oracle else
              "Perception: **not oracle** (the robot's RGB-D view, one click, the video; the simulator dreams and judges only)")
             + (f"; tracker: {tracker}" if tracker else ""),
             "", "| task | success | metric (mean) | failures |", "|---|---|---|---|"]
    for r in rows:
        fails = ", ".join(f"{k} {v}" for k, v in sorted(r["failures"].items())) or "—"
        lines.append(f"| {r['title']} | {r['successes']}/{r['trials']} | {r['metric_mean']:.1f} {r['metric_name']} | {fails} |")
    if command:
        lines += ["", f"`{command}`"]
    return "\n".join(lines) + "\n"


def evaluate_tasks(tasks, trials: int, seed: int, out, options: RunOptions | None = None, progress: bool = True) -> str:
    """Runs ``trials`` trials of each task (trial k: seed ``seed + k``), writes ``out/<task>/trials/<k>/
    summary.json`` (``out/trials/<k>`` for a single task) and ``out/table.md``; returns the table."""
    out = Path(out)
    tasks = [tasks] if isinstance(tasks, str) else list(tasks)
    rows = []
    for task in tasks:
        spec = task_spec(task)
        base = out if len(tasks) == 1 else out / task
        ok, metrics, failures, t0 = 0, [], {}, time.perf_counter()
        metric_name = None
        for k in range(trials):
            try:
                s = run_task(task, seed + k, base / "trials" / str(k), options)
            except Exception as e:  # one trial's crash never loses the table: it is recorded and counted
                s = {"task": task, "title": spec.title, "seed": seed + k, "success": False, "metric": None, "metric_name": None,
                     "stage": "error", "reason": f"{type(e).__name__}: {e}",
                     "perception": {"oracle": bool(getattr(options, "oracle", False))}}
                write_bytes_atomic(base / "trials" / str(k) / "summary.json", json.dumps(s, indent=2).encode())
            metric_name = s["metric_name"] or metric_name
            ok += bool(s["success"])
            if s["metric"] is not None:
                metrics.append(float(s["metric"]))
            if not s["success"]:
                failures[s["stage"] or "?"] = failures.get(s["stage"] or "?", 0) + 1
            if progress:
                why = "" if s["success"] else f" ({s['stage']}: {str(s['reason'])[:120]})"
                print(f"[{spec.title}] trial {k + 1}/{trials} (seed {seed + k}): {'success' if s['success'] else 'failure'} "
                      f"{s['metric']}{why} — {ok}/{k + 1} so far, {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
        rows.append({"task": task, "title": spec.title, "trials": trials, "successes": ok,
                     "metric_mean": sum(metrics) / max(1, len(metrics)), "metric_name": metric_name or "", "failures": failures,
                     "oracle": bool(getattr(options, "oracle", False)), "wall_s": round(time.perf_counter() - t0, 1)})
    oracle = bool(getattr(options, "oracle", False))
    command = f"d2f eval --task {' '.join(tasks)} --trials {trials} --seed {seed}{' --oracle' if oracle else ''} --out {out}"
    from d2f.flow.track import DEFAULT_TRACKER

    table = format_table(rows, command, oracle=oracle, tracker=getattr(options, "tracker", None) or DEFAULT_TRACKER)
    write_bytes_atomic(out / "table.md", table.encode())
    write_bytes_atomic(out / "table.json", json.dumps(rows, indent=2).encode())
    return table
