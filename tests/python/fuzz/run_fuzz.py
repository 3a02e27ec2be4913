"""The fuzz campaign of issue 14: every target of `targets.py` run in worker subprocesses, so that a
crash (a signal) or a hang (no progress for the target's ``hang_s``) is counted and its case
recorded, and the campaign goes on in a fresh worker.

    python tests/python/fuzz/run_fuzz.py --inputs 100000          # make fuzz
    python tests/python/fuzz/run_fuzz.py --budget-s 40 --json r.json  # the smoke run in make test

Prints per target the inputs run and their outcomes — ok, status, rejected (ValueError / d2f.Error)
and the violations: crash, hang, nan_ok, accepted (a refused input taken silently), foreign (another
exception type) — and which violations reproduce a known C++-side fix of issue 14 still pending
(`targets.KNOWN`). Exit 0 when no violation is left that is not known, else 1.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

HERE = Path(__file__).resolve().parent
VIOLATIONS = ("crash", "hang", "nan_ok", "accepted", "foreign")


def _kind_class(kind: str) -> str:
    return "foreign" if kind.startswith("foreign:") else kind


def run_batch(name: str, seed: int, n: int, hang_s: float, deadline_s: float, log) -> tuple[Counter, list[dict], int]:
    """Runs up to ``n`` cases of ``name`` in workers (a new one after each crash or hang), within
    ``deadline_s``; returns (outcome counts, violation records, inputs run)."""
    counts: Counter = Counter()
    records: list[dict] = []
    done = 0
    restarts = 0
    t_end = time.monotonic() + deadline_s
    while done < n and time.monotonic() < t_end:
        with tempfile.NamedTemporaryFile("w+", prefix=f"fuzz-{name}-", suffix=".log", delete=False) as f:
            log_path = Path(f.name)
        cmd = [sys.executable, str(HERE / "worker.py"), name, "--seed", str(seed + 7919 * restarts), "--n", str(n - done),
               "--out", str(log_path), "--deadline-s", str(max(0.5, t_end - time.monotonic()))]
        err_file = tempfile.TemporaryFile("w+")  # not a pipe: a chatty library (urdfdom's warnings) would block it
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err_file, text=True,
                                env={**os.environ, "OMP_NUM_THREADS": "1", "PYTHONFAULTHANDLER": "0"})
        pos, pending, last_progress, ended = 0, None, time.monotonic(), False
        hung = False
        while True:
            rc = proc.poll()
            with open(log_path) as fh:
                fh.seek(pos)
                chunk = fh.read()
            lines = chunk.split("\n")
            complete, rest = lines[:-1], lines[-1]
            pos += len(chunk) - len(rest)
            for line in complete:
                parts = line.split("\t")
                if parts[0] == "S":
                    pending = {"index": int(parts[1]), "case": json.loads(parts[2]), "hints": json.loads(parts[3])}
                    last_progress = time.monotonic()
                elif parts[0] == "E":
                    kind = parts[2]
                    counts[_kind_class(kind)] += 1
                    done += 1
                    if _kind_class(kind) in VIOLATIONS:
                        records.append({"target": name, "kind": kind, "detail": json.loads(parts[3]),
                                        "known": json.loads(parts[4]), **(pending or {})})
                    pending = None
                    last_progress = time.monotonic()
                elif parts[0] == "DONE":
                    ended = True
            if rc is not None:
                break
            if pending is not None and time.monotonic() - last_progress > hang_s:
                proc.kill()
                proc.wait()
                hung = True
                break
            time.sleep(0.01)
        err_file.seek(0, os.SEEK_END)
        err_file.seek(max(0, err_file.tell() - 4000))
        stderr = err_file.read()
        err_file.close()
        log_path.unlink(missing_ok=True)
        if hung:
            counts["hang"] += 1
            done += 1
            records.append({"target": name, "kind": "hang", "detail": f"no progress in {hang_s} s",
                            "known": pending["hints"].get("hang"), **pending})
        elif pending is not None:  # died inside a case: a crash (signal) or an exit from C code
            counts["crash"] += 1
            done += 1
            records.append({"target": name, "kind": "crash", "detail": f"exit status {proc.returncode}; "
                            + stderr.strip()[-300:], "known": pending["hints"].get("crash"), **pending})
        elif not ended:
            if proc.returncode != 0:  # the worker itself failed between cases (generation, import)
                raise RuntimeError(f"fuzz worker for {name} failed (exit {proc.returncode}): {stderr.strip()[-2000:]}")
            break
        else:
            break
        restarts += 1
        if log:
            log(f"  {name}: {records[-1]['kind']} in case {records[-1]['index']}; a new worker goes on")
    return counts, records, done


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--inputs", type=int, default=100_000, help="inputs in all, shared by the targets' weights")
    ap.add_argument("--budget-s", type=float, default=None, help="wall-clock budget in all [s] (default: none)")
    ap.add_argument("--targets", default="", help="comma-separated target names (default: all)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--batch", type=int, default=2000, help="cases per worker start")
    ap.add_argument("--json", help="write the report here")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)

    sys.path.insert(0, str(HERE))
    from targets import TARGETS, control_library

    names = [n for n in (a.targets.split(",") if a.targets else TARGETS) if n]
    unknown = [n for n in names if n not in TARGETS]
    if unknown:
        ap.error(f"unknown targets {unknown}; known: {sorted(TARGETS)}")
    skipped = {}
    if control_library() is None:
        for n in [n for n in names if TARGETS[n].needs == "ctypes"]:
            names.remove(n)
            skipped[n] = "the controller library (libd2f_control.so) is not built"
    total_w = sum(TARGETS[n].weight for n in names) or 1.0
    log = None if a.quiet else (lambda m: print(m, file=sys.stderr, flush=True))
    report = {"targets": {}, "skipped": skipped, "violations": []}
    t0 = time.monotonic()
    for k, name in enumerate(names):
        t = TARGETS[name]
        quota = max(1, math.ceil(a.inputs * t.weight / total_w))  # ceil: the targets' quotas add up to >= --inputs
        budget = None
        if a.budget_s is not None:
            left_w = sum(TARGETS[m].weight for m in names[k:])
            budget = max(1.0, (a.budget_s - (time.monotonic() - t0)) * t.weight / left_w)
        ts = time.monotonic()
        counts, records, done = Counter(), [], 0
        seed = a.seed * 1_000_003 + k * 101
        while done < quota and (budget is None or time.monotonic() - ts < budget):
            left = None if budget is None else budget - (time.monotonic() - ts)
            c, r, d = run_batch(name, seed, min(a.batch, quota - done), t.hang_s, 1e9 if left is None else left, log)
            counts.update(c)
            records += r
            done += d
            seed += 1
            if d == 0:
                break
        report["targets"][name] = {"inputs": done, "seconds": round(time.monotonic() - ts, 1), **counts}
        report["violations"] += records
        if log:
            log(f"{name}: {done} inputs in {time.monotonic() - ts:.1f} s " + " ".join(f"{k}={v}" for k, v in sorted(counts.items())))
    report["totals"] = totals = Counter()
    for name, row in report["targets"].items():
        totals["inputs"] += row["inputs"]
        for k in ("ok", "status", "rejected", *VIOLATIONS):
            totals[k] += row.get(k, 0)
    totals["known_cpp_pending"] = sum(1 for v in report["violations"] if v.get("known"))
    totals["unexplained"] = sum(1 for v in report["violations"] if not v.get("known"))
    totals["seconds"] = round(time.monotonic() - t0, 1)
    print(_table(report))
    if a.json:
        Path(a.json).write_text(json.dumps(report, indent=1, default=str))
    return 0 if totals["unexplained"] == 0 else 1


def _table(report) -> str:
    cols = ("inputs", "ok", "status", "rejected", "crash", "hang", "nan_ok", "accepted", "foreign")
    lines = ["| target | " + " | ".join(cols) + " | known C++ pending | seconds |", "|---" * (len(cols) + 3) + "|"]
    for name, row in report["targets"].items():
        known = sum(1 for v in report["violations"] if v["target"] == name and v.get("known"))
        lines.append(f"| {name} | " + " | ".join(str(row.get(c, 0)) for c in cols) + f" | {known} | {row['seconds']} |")
    t = report["totals"]
    lines.append("| **all** | " + " | ".join(str(t.get(c, 0)) for c in cols) + f" | {t['known_cpp_pending']} | {t['seconds']} |")
    for n, why in report["skipped"].items():
        lines.append(f"skipped {n}: {why}")
    lines.append(f"inputs {t['inputs']}, crashes {t['crash']}, hangs {t['hang']}, NaN-with-OK {t['nan_ok']}, "
                 f"silently accepted {t['accepted']}, foreign exceptions {t['foreign']}; of these violations "
                 f"{t['known_cpp_pending']} reproduce a known C++ fix of issue 14 still pending, {t['unexplained']} do not")
    by = {}
    for v in report["violations"]:
        key = (v["target"], v["kind"], v.get("known"))
        by.setdefault(key, v)
    for (target, kind, known), v in sorted(by.items(), key=lambda kv: str(kv[0])):
        count = sum(1 for w in report["violations"] if (w["target"], w["kind"], w.get("known")) == (target, kind, known))
        lines.append(f"  {target} {kind} x{count}" + (f" [known: {known}]" if known else " [NOT KNOWN]")
                     + f": {str(v.get('detail'))[:160]} — e.g. {str(v.get('case'))[:300]}")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
