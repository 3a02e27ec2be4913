"""What the docs promise of the command's output: third-party log lines are dropped unless --debug,
a run ends with where to look next, and ``d2f rl eval`` without --policy says it rolls out the zero action."""

from __future__ import annotations

import argparse
import subprocess
import sys

from d2f.cli import _quiet, next_step

# The lines mediapipe's hand landmarker printed during `make demo` (TensorFlow Lite, absl, glog).
SPAM = [
    b"INFO: Created TensorFlow Lite XNNPACK delegate for CPU.",
    b"WARNING: All log messages before absl::InitializeLog() is called are written to STDERR",
    b"W0000 00:00:1798187594.073238   19564 inference_feedback_manager.cc:114] Feedback manager requires a model "
    b"with a single signature inference. Disabling support for feedback tensors.",
    b"W0000 00:00:1798187594.230703   19564 landmark_projection_calculator.cc:186] Using NORM_RECT without "
    b"IMAGE_DIMENSIONS is only supported for the square ROI.",
    b"WARNING:absl:some absl-py warning",
]
OURS = [b"[bread_in_bowl seed 0] flow ...", b"d2f run: error: --rgb not found: I0.png", b"Warning: d2f's own",
        b"INFO about d2f", b"W: short"]


def test_noise_lines_are_recognised_and_ours_are_not():
    assert all(_quiet.is_noise(line) for line in SPAM)
    assert not any(_quiet.is_noise(line) for line in OURS)


def test_filter_drops_noise_split_across_reads_and_passes_partial_lines_at_once():
    got = []
    f = _quiet._Filter(-1, -1)
    f._write = got.append
    f.feed(b"[t] observe ...\nW0000 00:00:1.2   7 a.cc:1")   # a noise line cut by the pipe: held back
    assert got == [b"[t] observe ...\n"]
    f.feed(b"4] x\n\rhand: 10%|#")                          # its end arrives; a progress bar is shown at once
    assert got[-1] == b"\rhand: 10%|#"
    f.feed(b"#  | 20%\nEnd")
    f.close()
    assert b"".join(got) == b"[t] observe ...\n\rhand: 10%|##  | 20%\nEnd"


def test_filter_drops_noise_after_a_progress_bars_carriage_return():
    """d2f eval's progress bar redraws after a carriage return, and a trial process's TensorFlow Lite line
    then starts on the bar's terminal line: it is dropped all the same, the bar kept."""
    got = []
    f = _quiet._Filter(-1, -1)
    f._write = got.append
    f.feed(b"d2f eval:   0%|   | 0/10\rINFO: Created TensorFlow Lite XNNPACK delegate for CPU.\n")
    f.feed(b"d2f eval:  10%|#  | 1/10\r[Open Oven] trial 1/10 (seed 2490): success\n")
    f.close()
    assert b"".join(got) == b"d2f eval:   0%|   | 0/10\rd2f eval:  10%|#  | 1/10\r[Open Oven] trial 1/10 (seed 2490): success\n"


def _child(debug: bool) -> str:
    code = ("import os, sys\n"
            "from d2f.cli._quiet import quiet_stderr\n"
            f"spam = {SPAM!r}\n"
            "def work():\n"
            "    print('[task] flow ...', file=sys.stderr, flush=True)\n"
            "    for line in spam: os.write(2, line + b'\\n')\n"
            "    print('[task] grasp ...', file=sys.stderr, flush=True)\n"
            f"if {debug}: work()\n"
            "else:\n"
            "    with quiet_stderr(): work()\n"
            "print('done', file=sys.stderr)\n")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stderr


def test_quiet_stderr_keeps_only_our_lines_and_debug_keeps_all():
    assert _child(False).splitlines() == ["[task] flow ...", "[task] grasp ...", "done"]
    assert len(_child(True).splitlines()) == 3 + len(SPAM)


def test_a_run_ends_with_where_to_look(tmp_path):
    (tmp_path / "flow.npz").write_bytes(b"")
    assert next_step(argparse.Namespace(command="run", out=str(tmp_path))) == f"look at it in 3D: d2f view {tmp_path}"
    assert next_step(argparse.Namespace(command="flow", out=str(tmp_path / "flow.npz"))).endswith("flow.npz")
    assert next_step(argparse.Namespace(command="scene", out=str(tmp_path))) is None
    ev = tmp_path / "eval"
    trial = ev / "bread_in_bowl" / "seed0"
    trial.mkdir(parents=True)
    assert next_step(argparse.Namespace(command="eval", out=str(ev))) is None  # no --artifacts: nothing to view
    (trial / "flow.npz").write_bytes(b"")
    assert next_step(argparse.Namespace(command="eval", out=str(ev))) == f"look at a trial in 3D: d2f view {trial}"


def test_rl_eval_without_policy_says_it_rolls_out_the_zero_action(tmp_path, monkeypatch, capsys):
    import d2f.rl.train as train
    from d2f.rl import cli

    seen = {}

    def evaluate(embodiment, reward, episodes, seed, out, policy=None, **kw):
        seen["policy"] = policy
        return {"successes": 0, "episodes": episodes, "mean_hinge_deg": 0.0}

    monkeypatch.setattr(train, "evaluate", evaluate)
    args = argparse.Namespace(embodiment="franka_panda", reward="state", seed=1, out=str(tmp_path / "e"), flow=None,
                              horizon=5, no_progress=True, policy=None, episodes=2)
    assert cli.run_eval(args) == 0
    out = capsys.readouterr()
    assert seen["policy"] is None
    first, last = out.out.splitlines()[0], out.out.splitlines()[-1]
    assert "no --policy given: rolling out the zero action" in first and "--policy shipped" in first
    assert "zero action" in last
