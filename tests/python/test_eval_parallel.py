"""``d2f eval --workers N`` (issue 17): the same table for any number of worker processes, trials
streamed to trials.jsonl as they finish, ``--resume`` runs only what is missing."""

from __future__ import annotations

import json

import pytest

sim = pytest.importorskip("d2f.sim", reason="the simulator module d2f.sim is not built")

from d2f.tasks.eval import evaluate_tasks  # noqa: E402
from d2f.tasks.run import RunOptions  # noqa: E402

SMALL = RunOptions(frames=20, num_points=120, steps=16, rollout_fps=0.0, hand=False, write_artifacts=False)


def test_two_workers_give_the_table_of_one_and_resume_skips_what_is_done(tmp_path):
    one, two = tmp_path / "one", tmp_path / "two"
    t1 = evaluate_tasks("bread_in_bowl", 2, 40, one, SMALL, progress=False, workers=1)
    t2 = evaluate_tasks("bread_in_bowl", 2, 40, two, SMALL, progress=False, workers=2)
    assert json.loads((one / "table.json").read_text()) == json.loads((two / "table.json").read_text())
    assert t1.replace(str(one), "OUT") == t2.replace(str(two), "OUT")
    lines = [json.loads(x) for x in (two / "trials.jsonl").read_text().splitlines()]
    assert sorted(r["trial"] for r in lines) == [0, 1] and {r["seed"] for r in lines} == {40, 41}
    assert json.loads((two / "eval.json").read_text())["workers"] == 2
    # resume: a complete trial is kept, a missing one is run again
    (one / "trials" / "1" / "summary.json").unlink()
    before = (one / "trials" / "0" / "summary.json").stat().st_mtime_ns
    t3 = evaluate_tasks("bread_in_bowl", 2, 40, one, SMALL, progress=False, workers=1, resume=True)
    assert (one / "trials" / "0" / "summary.json").stat().st_mtime_ns == before
    info = json.loads((one / "eval.json").read_text())
    assert info["resumed"] == 1 and info["ran"] == 1
    assert t3 == t1


def test_workers_must_be_positive(tmp_path):
    with pytest.raises(ValueError, match="workers"):
        evaluate_tasks("bread_in_bowl", 1, 0, tmp_path, SMALL, progress=False, workers=0)


def test_the_ray_backend_gives_the_same_table(tmp_path):
    try:
        import ray  # noqa: F401
    except ImportError:
        pytest.skip("Ray is not installed (the optional extra d2f[ray]): --backend ray not checked")
    local, rayed = tmp_path / "local", tmp_path / "ray"
    evaluate_tasks("bread_in_bowl", 2, 40, local, SMALL, progress=False, workers=1)
    evaluate_tasks("bread_in_bowl", 2, 40, rayed, SMALL, progress=False, workers=2, backend="ray")
    assert json.loads((local / "table.json").read_text()) == json.loads((rayed / "table.json").read_text())
    assert json.loads((rayed / "eval.json").read_text())["backend"] == "ray"


def test_an_unknown_backend_is_refused(tmp_path):
    with pytest.raises(ValueError, match="backend"):
        evaluate_tasks("bread_in_bowl", 1, 0, tmp_path, SMALL, progress=False, backend="dask")
