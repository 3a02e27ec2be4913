"""``d2f eval``: N randomised trials per task and a table in the shape of the paper's (issue 6)."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from d2f._atomic import write_bytes_atomic
from d2f._json import dumps, write_json_atomic
from d2f.tasks.run import RunOptions, run_task
from d2f.tasks.specs import task_spec

__all__ = ["evaluate_interfaces", "evaluate_tasks", "format_interface_table", "format_table", "run_trial"]


def format_table(rows: list[dict], command: str = "", oracle: bool = False, tracker: str | None = None,
                 optimizer: str | None = None) -> str:
    """Markdown: task | successes | mean metric | failures by stage, under a line saying whether
    perception was oracle (simulator truth) or not, which 2D tracker made the flows and which solver
    planned them."""
    lines = [("Perception: **oracle** (simulator truth stands in for perception — an upper bound)" if oracle else
              "Perception: **not oracle** (the robot's RGB-D view, one click, the video; the simulator dreams and judges only)")
             + (f"; tracker: {tracker}" if tracker else "") + (f"; optimizer: {optimizer}" if optimizer else ""),
             "", "| task | success | metric (mean) | failures |", "|---|---|---|---|"]
    for r in rows:
        fails = ", ".join(f"{k} {v}" for k, v in sorted(r["failures"].items())) or "—"
        lines.append(f"| {r['title']} | {r['successes']}/{r['trials']} | {r['metric_mean']:.1f} {r['metric_name']} | {fails} |")
    if command:
        lines += ["", f"`{command}`"]
    return "\n".join(lines) + "\n"


def run_trial(task: str, seed: int, trial_dir: str | Path, options: RunOptions | None) -> dict:
    """One trial, in this process or a worker's: `run_task`'s summary reduced to what the table needs
    (a crash is recorded as a failure at stage "error" and its summary written, never raised)."""
    t0 = time.perf_counter()
    try:
        s = run_task(task, seed, trial_dir, options)
    except Exception as e:  # one trial's crash never loses the table: it is recorded and counted
        s = {"task": task, "title": task_spec(task).title, "seed": seed, "success": False, "metric": None,
             "metric_name": None, "stage": "error", "reason": f"{type(e).__name__}: {e}",
             "perception": {"oracle": bool(getattr(options, "oracle", False))}}
        write_json_atomic(Path(trial_dir) / "summary.json", s)
    return _record(s, task, seed, time.perf_counter() - t0)


def _record(s: dict, task: str, seed: int, wall_s: float | None) -> dict:
    return {"task": task, "seed": seed, "success": bool(s.get("success")),
            "metric": None if s.get("metric") is None else float(s["metric"]), "metric_name": s.get("metric_name"),
            "stage": s.get("stage"), "reason": None if s.get("reason") is None else str(s["reason"]),
            "cause": ((s.get("provenance") or {}).get("interface") or {}).get("cause"),  # a baseline's failure mode
            "wall_s": None if wall_s is None else round(wall_s, 2)}


def _finished(trial_dir: Path, task: str, seed: int) -> dict | None:
    """The record of a trial whose summary.json is complete (for ``resume``), else None."""
    try:
        s = json.loads((trial_dir / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(s, dict) or s.get("seed") != seed or "success" not in s or "stage" not in s:
        return None
    return _record(s, task, seed, None)


def evaluate_tasks(tasks, trials: int, seed: int, out, options: RunOptions | None = None, progress: bool = True,
                   workers: int = 1, resume: bool = False, backend: str = "process") -> str:
    """Runs ``trials`` trials of each task (trial k: seed ``seed + k``), writes ``out/<task>/trials/<k>/
    summary.json`` (``out/trials/<k>`` for a single task), streams one line per finished trial to
    ``out/trials.jsonl``, and writes ``out/table.md`` and ``out/table.json``; returns the table.

    ``workers`` > 1: the trials run in a pool of that many processes (spawned, each trial seeded as in
    one process: the table is the same for any number of workers; the order of ``trials.jsonl`` is the
    order trials finish in). ``backend``: ``"process"`` (a local process pool) or ``"ray"`` (Ray tasks,
    the optional extra ``d2f[ray]``: ``ray.init(num_cpus=workers, include_dashboard=False)`` unless
    Ray is already initialised, e.g. on a cluster; the same trial function). ``resume``: trials whose
    summary.json is complete are not run again. The wall time, the backend and the number of workers go
    to ``out/eval.json``, not into the table."""
    if workers < 1:
        raise ValueError(f"expected workers >= 1, got {workers}")
    if backend not in ("process", "ray"):
        raise ValueError(f"expected backend 'process' or 'ray', got {backend!r}")
    if backend == "ray":
        from d2f._extras import require

        ray = require("ray", "ray", "d2f eval --backend ray")
    out = Path(out)
    tasks = [tasks] if isinstance(tasks, str) else list(tasks)
    bases = {task: (out if len(tasks) == 1 else out / task) for task in tasks}
    jobs = [(task, k) for task in tasks for k in range(trials)]
    results: dict[tuple[str, int], dict] = {}
    if resume:
        for task, k in jobs:
            r = _finished(bases[task] / "trials" / str(k), task, seed + k)
            if r is not None:
                results[(task, k)] = r
    todo = [j for j in jobs if j not in results]
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(jobs), initial=len(results), desc="d2f eval", unit="trial", file=sys.stderr, leave=False)
    log = (out / "trials.jsonl").open("a" if resume else "w", encoding="utf-8")

    def done(task, k, r):
        results[(task, k)] = r
        log.write(dumps({"trial": k, **r}) + "\n")
        log.flush()
        if bar is not None:
            ok = sum(v["success"] for v in results.values())
            bar.set_postfix_str(f"{ok}/{len(results)} succeeded")
            bar.update(1)
            why = "" if r["success"] else f" ({r['stage']}: {str(r['reason'])[:120]})"
            bar.write(f"[{task_spec(task).title}] trial {k + 1}/{trials} (seed {seed + k}): "
                      f"{'success' if r['success'] else 'failure'} {r['metric']}{why}", file=sys.stderr)

    try:
        if backend == "ray" and todo:
            started = not ray.is_initialized()
            if started:
                ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
            try:
                remote = ray.remote(num_cpus=1)(run_trial)
                refs = {remote.remote(task, seed + k, str(bases[task] / "trials" / str(k)), options): (task, k)
                        for task, k in todo}
                pending = list(refs)
                while pending:
                    ready, pending = ray.wait(pending, num_returns=1)
                    task, k = refs[ready[0]]
                    done(task, k, ray.get(ready[0]))
            finally:
                if started:
                    ray.shutdown()
        elif workers == 1:
            for task, k in todo:
                done(task, k, run_trial(task, seed + k, bases[task] / "trials" / str(k), options))
        elif todo:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor, as_completed

            with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
                futures = {pool.submit(run_trial, task, seed + k, bases[task] / "trials" / str(k), options): (task, k)
                           for task, k in todo}
                for f in as_completed(futures):
                    task, k = futures[f]
                    done(task, k, f.result())
    finally:
        log.close()
        if bar is not None:
            bar.close()
    rows = []
    for task in tasks:
        spec = task_spec(task)
        recs = [results[(task, k)] for k in range(trials)]
        metrics = [r["metric"] for r in recs if r["metric"] is not None]
        failures: dict[str, int] = {}
        causes: dict[str, int] = {}  # "stage: cause" of a baseline interface's failures (issue 16)
        for r in recs:
            if not r["success"]:
                failures[r["stage"] or "?"] = failures.get(r["stage"] or "?", 0) + 1
                if r.get("cause"):
                    key = f"{r['stage'] or '?'}: {r['cause']}"
                    causes[key] = causes.get(key, 0) + 1
        metric_name = next((r["metric_name"] for r in reversed(recs) if r["metric_name"]), "")
        rows.append({"task": task, "interface": getattr(options, "interface", "flow"), "title": spec.title, "trials": trials,
                     "successes": sum(r["success"] for r in recs),
                     "metric_mean": sum(metrics) / max(1, len(metrics)), "metric_name": metric_name, "failures": failures,
                     "failure_causes": causes, "oracle": bool(getattr(options, "oracle", False))})
    oracle = bool(getattr(options, "oracle", False))
    iface = getattr(options, "interface", "flow")
    command = (f"d2f eval --task {' '.join(tasks)}{'' if iface == 'flow' else ' --interface ' + iface} --trials {trials} "
               f"--seed {seed}{' --oracle' if oracle else ''} --out {out}")
    from d2f.flow.track import DEFAULT_TRACKER

    # the run's tracker, else each task's own (cover_bowl: dis) or the default
    trackers = ", ".join(dict.fromkeys(task_spec(t).tracker or DEFAULT_TRACKER for t in tasks))
    table = format_table(rows, command, oracle=oracle, tracker=getattr(options, "tracker", None) or trackers,
                         optimizer=getattr(options, "optimizer", None) or RunOptions.optimizer)
    write_bytes_atomic(out / "table.md", table.encode())
    write_json_atomic(out / "table.json", rows)
    write_json_atomic(out / "eval.json", {"backend": backend, "workers": workers, "resumed": len(jobs) - len(todo),
                                          "ran": len(todo), "wall_s": round(time.perf_counter() - t_start, 1)})
    return table


def format_interface_table(rows: list[dict], interfaces, command: str = "", oracle: bool = False,
                           tracker: str | None = None, optimizer: str | None = None) -> str:
    """Markdown in the shape of the paper's Table "Comparisons of intermediate representations": one
    row per task, one column per interface (successes/trials), then the failures by stage of each
    interface with the baselines' failure modes (``failure_causes``)."""
    head = format_table([], oracle=oracle, tracker=tracker, optimizer=optimizer).splitlines()[0]
    tasks = list(dict.fromkeys(r["task"] for r in rows))
    cell = {(r["task"], r["interface"]): r for r in rows}
    lines = [head, "", "| task | " + " | ".join(interfaces) + " |", "|---|" + "---|" * len(interfaces)]
    for t in tasks:
        title = next(r["title"] for r in rows if r["task"] == t)
        lines.append(f"| {title} | " + " | ".join(
            f"{cell[(t, i)]['successes']}/{cell[(t, i)]['trials']}" if (t, i) in cell else "—" for i in interfaces) + " |")
    lines += ["", "| task | interface | failures by stage | failure modes |", "|---|---|---|---|"]
    for t in tasks:
        for i in interfaces:
            r = cell.get((t, i))
            if r is None:
                continue
            fails = ", ".join(f"{k} {v}" for k, v in sorted(r["failures"].items())) or "—"
            modes = ", ".join(f"{k} {v}" for k, v in sorted(r.get("failure_causes", {}).items())) or "—"
            lines.append(f"| {r['title']} | {i} | {fails} | {modes} |")
    if command:
        lines += ["", f"`{command}`"]
    return "\n".join(lines) + "\n"


def evaluate_interfaces(tasks, interfaces, trials: int, seed: int, out, options: RunOptions | None = None,
                        **kwargs) -> str:
    """`evaluate_tasks` once per interface (``out/<interface>/``, the same seeds for each), then
    ``out/table.md`` (`format_interface_table`), ``out/table.json`` (every interface's rows, each with
    its ``"interface"``) and ``out/eval.json`` (the wall time); returns the table. ``kwargs``:
    `evaluate_tasks`' (workers, resume, backend, progress)."""
    from dataclasses import replace

    out = Path(out)
    tasks = [tasks] if isinstance(tasks, str) else list(tasks)
    interfaces = list(dict.fromkeys(interfaces))
    base = options or RunOptions()
    t0 = time.perf_counter()
    rows = []
    for iface in interfaces:
        evaluate_tasks(tasks, trials, seed, out / iface, replace(base, interface=iface), **kwargs)
        rows += json.loads((out / iface / "table.json").read_text())
    oracle = bool(base.oracle)
    command = (f"d2f eval --task {' '.join(tasks)} --interface {' '.join(interfaces)} --trials {trials} --seed {seed}"
               f"{' --oracle' if oracle else ''} --out {out}")
    from d2f.flow.track import DEFAULT_TRACKER

    trackers = ", ".join(dict.fromkeys(task_spec(t).tracker or DEFAULT_TRACKER for t in tasks))  # as evaluate_tasks
    table = format_interface_table(rows, interfaces, command, oracle=oracle, tracker=base.tracker or trackers,
                                   optimizer=base.optimizer)
    write_bytes_atomic(out / "table.md", table.encode())
    write_json_atomic(out / "table.json", rows)
    write_json_atomic(out / "eval.json", {"interfaces": interfaces, "wall_s": round(time.perf_counter() - t0, 1),
                                          **{k: v for k, v in kwargs.items() if k != "progress"}})
    return table
