"""One fuzz worker: runs ``--n`` hypothesis-generated cases of one target in this process and writes
one line per case to ``--out`` before the call ("S", index, the case, the known C++ fix a crash or hang
would reproduce) and after it ("E", index, outcome, detail, known fix), line-buffered, so that the parent (`run_fuzz.py`) knows which case a crash or a
hang happened in. Outcomes: ok, status, rejected (ValueError / d2f.Error), nan_ok, accepted,
foreign:<type>. Usage: python worker.py TARGET --seed S --n N --out FILE."""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
os.environ.setdefault("OMP_NUM_THREADS", "1")


class _Stop(BaseException):
    """The batch is over (its count or its deadline)."""


def classify(target, case) -> tuple[str, str]:
    import d2f
    from targets import Accepted, NanWithOk

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return target.run(case), ""
    except NanWithOk as e:
        return "nan_ok", str(e)[:300]
    except Accepted as e:
        return "accepted", str(e)[:300]
    except (ValueError, d2f.Error) as e:
        return "rejected", f"{type(e).__name__}: {str(e)[:200]}"
    except RecursionError as e:
        return "foreign:RecursionError", str(e)[:200]
    except Exception as e:  # noqa: BLE001 - exactly what the invariant forbids: record it
        return f"foreign:{type(e).__name__}", str(e)[:300]


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("target")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--n", type=int, default=100)
    ap.add_argument("--out", required=True)
    ap.add_argument("--deadline-s", type=float, default=1e9, help="stop starting cases after this many seconds")
    a = ap.parse_args()

    from hypothesis import HealthCheck, Phase, given, seed, settings
    from hypothesis.configuration import set_hypothesis_home_dir

    set_hypothesis_home_dir(os.path.join(tempfile.gettempdir(), "d2f-fuzz-hypothesis"))  # not .hypothesis/ in the tree

    from targets import TARGETS, generic_known

    target = TARGETS[a.target]
    out = open(a.out, "a", buffering=1)
    t_end = time.monotonic() + a.deadline_s
    state = {"i": 0}

    @settings(max_examples=a.n, database=None, deadline=None, phases=[Phase.generate], derandomize=False,
              suppress_health_check=list(HealthCheck), report_multiple_bugs=False)
    @seed(a.seed)
    @given(target.strategy)
    def body(case):
        if time.monotonic() > t_end or state["i"] >= a.n:
            raise _Stop  # a BaseException: hypothesis lets it through at once, no more generation
        i = state["i"]
        state["i"] += 1
        # which known C++ fix a crash or hang of this case would reproduce: decided before the call
        hints = {k: target.known(case, k) for k in ("crash", "hang")}
        out.write("S\t%d\t%s\t%s\n" % (i, json.dumps(target.describe(case)), json.dumps(hints)))
        kind, detail = classify(target, case)
        tag = (target.known(case, kind) or generic_known(kind, detail)) if kind not in ("ok", "status", "rejected") else None
        out.write("E\t%d\t%s\t%s\t%s\n" % (i, kind, json.dumps(detail), json.dumps(tag)))

    try:
        body()
    except _Stop:
        pass
    out.write("DONE\t%d\n" % state["i"])
    out.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
