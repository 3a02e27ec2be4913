"""Issue 17: the d2f command's exit codes, for every command group (`d2f.cli`).

0 success, 1 the task ran and failed, 2 bad input (one line on stderr, no traceback, nothing written),
3 an internal error (one line; the traceback only with --debug). In process (``d2f.cli.main``), each
case failing before any real work, except one real refused run (``d2f run``, the flow's health check).

Exit 1 exists where a command has a verdict: ``d2f run`` (the task's judge, or a run from files that
ends before a plan) and ``d2f plan`` (no plan that is ok). ``d2f eval``, ``d2f pusht eval`` and
``d2f rl eval`` report a success rate, not a verdict; robot, flow, scene, grasp, pusht collect/train/score
and view have no task to fail.
"""

from __future__ import annotations

import pytest

from d2f.cli import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_INTERNAL, main

# the top-level command groups (d2f --help)
GROUPS = ["robot", "flow", "scene", "run", "eval", "grasp", "plan", "pusht", "view", "rl"]


def _bad_input_cases(t):
    """(command group, argv, words of the message): each refused before any work."""
    return [
        ("robot", ["robot", "no_such_robot"], "unknown robot"),
        ("flow", ["flow", "--video", t / "none.mp4", "--depth", t / "none.npy", "--camera", t / "none.json",
                  "--out", t / "f.npz"], "video not found"),
        ("scene", ["scene", "render", "no_such_scene", "--out", t / "r"], "no scene file or shipped scene"),
        ("run", ["run", "--task", "bread_in_bowl", "--video-generator", "file", "--out", t / "o"], "needs --video"),
        ("eval", ["eval", "--task", "push_t", "--interface", "avdc", "--out", t / "e"], "grasping tasks"),
        ("grasp", ["grasp", "--rgb", t / "none.png", "--depth", t / "none.npy", "--camera", t / "none.json",
                   "--point", "1", "1", "--out", t / "g.json"], "not found"),
        ("plan", ["plan", "--flow", t / "none.npz", "--grasps", t / "none.json", "--out", t / "p.npz"], "flow file not found"),
        ("pusht", ["pusht", "score", "--data", t / "none.npz"], "--data not found"),
        ("view", ["view", t / "nothing"], "no run folder"),
        ("rl", ["rl", "eval", "--embodiment", "no_such", "--reward", "flow", "--out", t / "rl"], "unknown embodiment"),
    ]


def test_every_command_group_is_covered(tmp_path):
    """A new command group gets its cases here: the tables name every registered one."""
    from d2f.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    assert set(GROUPS) == set(sub.choices), set(sub.choices) ^ set(GROUPS)
    assert [g for g, _, _ in _bad_input_cases(tmp_path)] == GROUPS == [g for g, _, _ in _internal_cases(tmp_path)]


@pytest.mark.parametrize("group", GROUPS)
def test_bad_input_exits_2_with_one_line(group, tmp_path, capsys):
    argv, words = next((a, w) for g, a, w in _bad_input_cases(tmp_path) if g == group)
    assert main([str(a) for a in argv]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith(("W0000", "INFO:", "WARNING:"))]
    assert "Traceback" not in err and len(lines) == 1, err
    assert lines[0].startswith(f"d2f {group}") and ": error: " in lines[0] and words in lines[0], err
    assert list(tmp_path.iterdir()) == []  # nothing written, no folder made


def test_a_usage_error_exits_2_without_a_traceback(capsys):
    with pytest.raises(SystemExit) as e:
        main(["run", "--task", "bread_in_bowl", "--steps", "0", "--out", "unused"])
    err = capsys.readouterr().err
    assert e.value.code == EXIT_BAD_INPUT and "Traceback" not in err
    assert err.splitlines()[0].startswith("usage:") and "--steps" in err.splitlines()[-1]


def _boom(*args, **kwargs):
    raise RuntimeError("boom in the library")


def _internal_cases(t):
    """(command group, the library function that raises, argv reaching it)."""
    return [
        ("robot", "d2f.robots.path", ["robot"]),
        ("flow", "d2f.flow.inputs.make_inputs", ["flow", "--video", t / "v.mp4", "--depth", t / "d.npy",
                                                 "--camera", t / "c.json", "--out", t / "f.npz"]),
        ("scene", "d2f.sim.views.save_view", ["scene", "render", "push_t", "--out", t / "r"]),
        ("run", "d2f.tasks.run.run_task", ["run", "--task", "bread_in_bowl", "--out", t / "o"]),
        ("eval", "d2f.tasks.eval.evaluate_tasks", ["eval", "--task", "bread_in_bowl", "--out", t / "e"]),
        ("grasp", "d2f.pipeline.run.grasps_from_files", ["grasp", "--rgb", t / "i.png", "--depth", t / "d.npy",
                                                         "--camera", t / "c.json", "--out", t / "g.json"]),
        ("plan", "d2f.pipeline.run.plan_from_files", ["plan", "--flow", t / "f.npz", "--grasps", t / "grasps.json",
                                                      "--out", t / "p.npz"]),
        ("pusht", "d2f.pusht.eval.run_ablation", ["pusht", "eval", "--dynamics", "heuristic", "--trials", "1"]),
        ("view", "d2f.view.load", ["view", t]),
        ("rl", "d2f.rl.train.evaluate", ["rl", "eval", "--embodiment", "franka_panda", "--reward", "state",
                                         "--out", t / "rl"]),
    ]


@pytest.mark.parametrize("group", GROUPS)
def test_an_internal_error_exits_3_traceback_only_with_debug(group, tmp_path, monkeypatch, capsys):
    import importlib

    (tmp_path / "grasps.json").write_text("{}")  # d2f plan checks its input files first
    name, argv = next((f, a) for g, f, a in _internal_cases(tmp_path) if g == group)
    module, attr = name.rsplit(".", 1)
    monkeypatch.setattr(importlib.import_module(module), attr, _boom)
    argv = [str(a) for a in argv]
    assert main(argv) == EXIT_INTERNAL
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert "internal error: RuntimeError: boom in the library (--debug for the traceback)" in err, err
    assert main([*argv, "--debug"]) == EXIT_INTERNAL
    err = capsys.readouterr().err
    assert "Traceback" in err and "_boom" in err and "internal error: RuntimeError: boom in the library" in err, err


def test_run_of_a_refused_flow_exits_1(tmp_path, capsys):
    """A real run: the dream goes wrong on purpose, the flow's health check refuses it (about 15 s)."""
    out = tmp_path / "run"
    code = main(["run", "--task", "bread_in_bowl", "--seed", "2", "--frames", "40", "--num-points", "200", "--steps", "24",
                 "--dream-failure", "hallucinate", "--quiet", "--out", str(out)])
    stdout = capsys.readouterr().out
    assert code == EXIT_FAILED and stdout.startswith("FAILURE: ") and "flow: the flow is unusable" in stdout, stdout
    assert (out / "summary.json").is_file()


def test_failed_verdicts_exit_1(tmp_path, monkeypatch, capsys):
    """The verdicts that are not the simulated tasks' judge, each from its library function."""
    import types

    import d2f.pipeline.run as pr
    import d2f.pusht.run as pt

    monkeypatch.setattr(pt, "run_one", lambda *a, **k: {"success": False, "stop": "push limit", "position_error": 0.1,
                                                         "angle_error": 0.5, "pushes": 30, "total_s": 1.0, "artifacts": []})
    assert main(["run", "--task", "push_t", "--quiet", "--out", str(tmp_path / "t")]) == EXIT_FAILED
    assert capsys.readouterr().out.startswith("FAILURE: Push-T")
    monkeypatch.setattr(pr, "run_files", lambda **k: {"stage": "grasp", "reason": "no reachable grasp", "artifacts": {}})
    assert main(["run", "--rgb", "i.png", "--depth", "d.npy", "--camera", "c.json", "--video", "v.mp4", "--point", "1", "1",
                 "--quiet", "--out", str(tmp_path / "f")]) == EXIT_FAILED
    assert "NOT PLANNED — grasp: no reachable grasp" in capsys.readouterr().out
    monkeypatch.setattr(pr, "plan_from_files", lambda **k: None)
    argv = ["plan", "--flow", "f.npz", "--grasps", "g.json", "--out", str(tmp_path / "p.npz")]
    assert main(argv) == EXIT_FAILED
    assert "NOT PLANNED — no grasp in the order is reachable" in capsys.readouterr().out
    failed = types.SimpleNamespace(success=False, status="max-iterations", message="did not converge", times=[0.0, 1.0],
                                   duration=1.0, metadata={})
    monkeypatch.setattr(pr, "plan_from_files", lambda **k: types.SimpleNamespace(plan=failed, index=0))
    assert main(argv) == EXIT_FAILED
    assert "NOT PLANNED (max-iterations: did not converge)" in capsys.readouterr().out
