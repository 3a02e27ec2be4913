"""The fuzz harness itself can fail: a target that crashes, hangs, returns NaN with OK and raises a
foreign exception is counted as such, and the campaign goes on after each (issue 14)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def test_the_harness_counts_crashes_hangs_nan_and_foreign_exceptions(tmp_path):
    out = tmp_path / "r.json"
    r = subprocess.run([sys.executable, str(HERE / "run_fuzz.py"), "--targets", "selftest", "--inputs", "10", "--json",
                        str(out), "--quiet"], capture_output=True, text=True, timeout=120,
                       env={**os.environ, "D2F_FUZZ_SELFTEST": "1"})
    assert r.returncode == 1, r.stdout + r.stderr  # violations that no pending fix explains
    row = json.loads(out.read_text())["targets"]["selftest"]
    assert row["inputs"] == 10
    for kind in ("ok", "crash", "hang", "nan_ok", "foreign"):  # the target cycles through the five
        assert row.get(kind, 0) == 2, (kind, row)
    v = json.loads(out.read_text())["violations"]
    assert len(v) == 8 and all(x["known"] is None and "case" in x and "index" in x for x in v)
