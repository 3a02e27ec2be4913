"""Parallel evaluation (issue 17): the wall time of a ``--trials`` Bread in Bowl evaluation with 1 and
with ``--workers`` worker processes, on the offline default (non-oracle, the real-video tracker, no
artefacts), and whether the two tables are the same. Prints the machine. Not a test: nothing is
asserted.

    OMP_NUM_THREADS=1 .venv/bin/python bench/eval_parallel.py [--trials 10] [--workers 2] [--task bread_in_bowl]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine import describe  # noqa: E402

from d2f.tasks.eval import evaluate_tasks  # noqa: E402
from d2f.tasks.run import RunOptions  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--task", default="bread_in_bowl")
    ap.add_argument("--seed", type=int, default=2000)
    args = ap.parse_args()
    opts = RunOptions(write_artifacts=False, rollout_fps=0.0)
    print(f"# machine: {describe()}")
    print(f"# {args.task}, {args.trials} trials from seed {args.seed}, non-oracle, no artefacts")
    tables, times = {}, {}
    with tempfile.TemporaryDirectory() as d:
        for w in (1, args.workers):
            t = time.perf_counter()
            evaluate_tasks(args.task, args.trials, args.seed, Path(d) / f"w{w}", opts, progress=False, workers=w)
            times[w] = time.perf_counter() - t
            tables[w] = json.loads((Path(d) / f"w{w}" / "table.json").read_text())
    print("| workers | wall [s] | per trial [s] | successes |")
    print("|---|---|---|---|")
    for w in (1, args.workers):
        print(f"| {w} | {times[w]:.1f} | {times[w] / args.trials:.2f} | {tables[w][0]['successes']}/{args.trials} |")
    print(f"\nspeed-up {times[1] / times[args.workers]:.2f}x; tables identical: {tables[1] == tables[args.workers]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
