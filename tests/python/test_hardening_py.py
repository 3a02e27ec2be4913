"""Issue 14, the Python half: every reproducer of the issue as a test — loaders raise ValueError naming the
file, the one atomic writer (mode, fsync, nothing left on failure), the command line's exit codes and
up-front checks, and plans from files that start at the arm's configuration."""

from __future__ import annotations

import io
import json
import os
import stat
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

import d2f
from d2f import _atomic
from d2f.flow import ObjectFlow
from d2f.flow.camera import Camera
from d2f.plan import Plan, plan_rigid_grasp, time_align

D2F = Path(sys.executable).with_name("d2f")
READY = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])
NAMES = [f"panda_joint{i}" for i in range(1, 8)]


# --- loaders: one ValueError naming the file, never EOFError/KeyError/TypeError/zlib.error ----------

def _plan() -> Plan:
    return Plan(times=[0.0, 1.0], waypoints=np.zeros((2, 7)), tcp_poses=np.tile(np.eye(4), (2, 1, 1)), joint_names=NAMES)


def _plan_file(path: Path, meta, **arrays) -> Path:
    a = {"times": np.array([0.0, 1.0]), "waypoints": np.zeros((2, 7)), "tcp_poses": np.tile(np.eye(4), (2, 1, 1))}
    a.update(arrays)
    if meta is not None:
        a["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    buf = io.BytesIO()
    np.savez(buf, **{k: v for k, v in a.items() if v is not None})
    path.write_bytes(buf.getvalue())
    return path


GOOD_META = {"format": "d2f.plan", "format_version": 1, "joint_names": NAMES, "status": "ok"}


@pytest.mark.parametrize("case, meta, arrays", [
    ("no status (was KeyError)", {k: v for k, v in GOOD_META.items() if k != "status"}, {}),
    ("joint names a string (was seven names)", {**GOOD_META, "joint_names": "abcdefg"}, {}),
    ("joint names a number (was TypeError)", {**GOOD_META, "joint_names": 7}, {}),
    ("meta a list (was AttributeError)", [1, 2], {}),
    ("optimisation a list (was TypeError)", {**GOOD_META, "optimisation": [1]}, {}),
    ("string times", GOOD_META, {"times": np.array(["a", "b"])}),
    ("complex waypoints", GOOD_META, {"waypoints": np.zeros((2, 7), complex)}),
    ("NaN waypoints", GOOD_META, {"waypoints": np.full((2, 7), np.nan)}),
    ("no meta", None, {}),
])
def test_plan_load_malformed_is_a_value_error_naming_the_file(tmp_path, case, meta, arrays):
    path = _plan_file(tmp_path / "p.npz", meta, **arrays)
    with pytest.raises(ValueError, match=str(path)) as e:
        Plan.load(path)
    assert "\n" not in str(e.value)


def test_plan_load_truncated_and_empty(tmp_path):
    _plan().save(tmp_path / "p.npz")
    raw = (tmp_path / "p.npz").read_bytes()
    for name, data in (("empty.npz", b""), ("half.npz", raw[: len(raw) // 2]), ("junk.npz", b"PK\x03\x04junk")):
        (tmp_path / name).write_bytes(data)
        with pytest.raises(ValueError, match=f"{tmp_path / name} is not a readable d2f plan file"):
            Plan.load(tmp_path / name)
    assert Plan.load(tmp_path / "p.npz").joint_names == NAMES


@pytest.fixture
def cam() -> Camera:
    return Camera(4, 3, [[5, 0, 2], [0, 5, 1], [0, 0, 1]], np.eye(4))


def _flow(cam, T=3, n=2) -> ObjectFlow:
    return ObjectFlow(points=np.zeros((T, n, 3)), visible=np.ones((T, n), bool), tracks_2d=np.zeros((T, n, 2)),
                      track_visible=np.ones((T, n), bool), query_px=np.zeros((n, 2)), mask=np.zeros((3, 4), bool),
                      movable=np.ones(n, bool), camera=cam, fps=10.0)


def test_objectflow_load_corrupt_and_foreign(tmp_path, cam):
    _flow(cam).save(tmp_path / "f.npz")
    raw = bytearray((tmp_path / "f.npz").read_bytes())
    for i in range(200, 260):  # corrupt the deflate stream of the first member (was zlib.error)
        raw[i] ^= 0xFF
    (tmp_path / "corrupt.npz").write_bytes(bytes(raw))
    (tmp_path / "empty.npz").write_bytes(b"")
    for name in ("corrupt.npz", "empty.npz"):
        with pytest.raises(ValueError, match=f"{tmp_path / name} is not a d2f flow file"):
            ObjectFlow.load(tmp_path / name)
    with zipfile.ZipFile(tmp_path / "notnpz.npz", "w") as z:  # a zip of a text file (was BadZipFile / KeyError)
        z.writestr("hello.txt", "hi")
    with pytest.raises(ValueError, match="notnpz.npz"):
        ObjectFlow.load(tmp_path / "notnpz.npz")


@pytest.mark.parametrize("change", [
    {"drop": "camera"}, {"drop": "fps"}, {"fps": "x"}, {"provenance": [1]}, {"camera": {"width": None}},
    {"raw": "{"}, {"raw": "[1]"}, {"points": np.zeros((3, 2, 3), complex)}, {"points": np.array([["a"]])},
    {"zero_frames": True},
])
def test_objectflow_load_bad_meta_and_arrays(tmp_path, cam, change):
    _flow(cam).save(tmp_path / "f.npz")
    with np.load(tmp_path / "f.npz") as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays["meta"]))
    if "drop" in change:
        meta.pop(change["drop"])
    for k in ("fps", "provenance", "camera"):
        if k in change:
            meta[k] = change[k]
    arrays["meta"] = np.array(change.get("raw", json.dumps(meta)))
    if "points" in change:
        arrays["points"] = change["points"]
    if change.get("zero_frames"):
        for k, shape in (("points", (0, 2, 3)), ("visible", (0, 2)), ("tracks_2d", (0, 2, 2)), ("track_visible", (0, 2))):
            arrays[k] = np.zeros(shape, bool if "visible" in k else float)
    np.savez(tmp_path / "bad.npz", **arrays)
    with pytest.raises(ValueError, match="bad.npz"):
        ObjectFlow.load(tmp_path / "bad.npz")


@pytest.mark.parametrize("width", [None, [1], float("inf"), float("nan"), 1e300, 2**70, "640", True, 640.5, 0, -1])
def test_camera_width_is_checked(width):
    with pytest.raises(ValueError, match="camera width"):
        Camera(width, 480, [[500, 0, 320], [0, 500, 240], [0, 0, 1]], np.eye(4))


def test_camera_json_with_huge_integers(tmp_path):
    (tmp_path / "c.json").write_text('{"width": 4, "height": 3, "K": [[1e999, 0, 2], [0, 5, 1], [0, 0, 1]], '
                                     '"T_robot_cam": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}')
    with pytest.raises(ValueError, match="finite"):
        Camera.load(tmp_path / "c.json")
    (tmp_path / "c.json").write_text('{"width": 4, "height": 3, "K": [[' + "9" * 400 + ', 0, 2], [0, 5, 1], [0, 0, 1]], '
                                     '"T_robot_cam": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}')
    with pytest.raises(ValueError):
        Camera.load(tmp_path / "c.json")
    (tmp_path / "c.json").write_bytes(b"\xff\xfe{")
    with pytest.raises(ValueError, match="not valid JSON"):
        Camera.load(tmp_path / "c.json")


def test_plan_rigid_grasp_zero_frames_and_time_align_huge_steps(panda):
    with pytest.raises(ValueError, match="at least 2 frames"):
        plan_rigid_grasp(panda, READY, np.zeros((0, 2, 3)), np.zeros((0, 2), bool))
    P, V = np.zeros((3, 2, 3)), np.ones((3, 2), bool)
    for steps in (2**63, 2**40, np.int64(2**62), True, 0, -1, 2.0):
        with pytest.raises(ValueError, match="steps"):
            time_align(P, V, steps)
    assert time_align(P, V, 5)[0].shape == (5, 2, 3)


# --- the one atomic writer ---------------------------------------------------------------------------

def test_atomic_write_mode_follows_the_umask_and_syncs(tmp_path, monkeypatch):
    synced = []
    real = os.fsync
    monkeypatch.setattr(os, "fsync", lambda fd: (synced.append(fd), real(fd)))
    old = os.umask(0o022)
    try:
        _atomic.write_text_atomic(tmp_path / "a.txt", "x")
        os.umask(0o077)
        _atomic.write_text_atomic(tmp_path / "b.txt", "y")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "a.txt").stat().st_mode) == 0o644
    assert stat.S_IMODE((tmp_path / "b.txt").stat().st_mode) == 0o600
    assert len(synced) >= 4  # each file and its folder
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b.txt"]


@pytest.mark.parametrize("error", [RuntimeError, KeyboardInterrupt, OSError])
def test_atomic_failure_leaves_nothing_and_keeps_the_old_file(tmp_path, error):
    (tmp_path / "keep.npz").write_bytes(b"old")
    with pytest.raises(error):
        with _atomic.atomic_path(tmp_path / "keep.npz") as tmp:
            tmp.write_bytes(b"half")
            raise error("disk full")
    assert [p.name for p in tmp_path.iterdir()] == ["keep.npz"] and (tmp_path / "keep.npz").read_bytes() == b"old"


def test_atomic_refuses_folders_and_files_as_folders(tmp_path):
    (tmp_path / "f").write_text("")
    with pytest.raises(ValueError, match="is a file, not a folder"):
        _atomic.write_text_atomic(tmp_path / "f" / "x.json", "{}")
    with pytest.raises(ValueError, match="it is a folder"):
        _atomic.write_text_atomic(tmp_path, "{}")


def test_no_hand_rolled_writer_is_left():
    """Every writer goes through d2f._atomic: no ``.tmp`` names and no ``tmp.replace`` in the package."""
    root = Path(d2f.__file__).parent
    bad = []
    for f in root.rglob("*.py"):
        text = f.read_text()
        if f.name != "_atomic.py" and (".tmp\"" in text or "tmp.replace(" in text or "mkstemp" in text):
            bad.append(str(f.relative_to(root)))
    assert bad == []


def test_the_former_hand_rolled_writers_leave_nothing_on_failure(tmp_path, monkeypatch):
    from d2f.pusht import data
    from d2f.sim._png import write_png

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez_compressed", boom)
    with pytest.raises(OSError):
        data.save_transitions(tmp_path / "t.npz", {"push": np.zeros((1, 4))}, {})
    monkeypatch.setattr("d2f._atomic._fsync_file", boom)
    with pytest.raises(OSError):
        write_png(tmp_path / "a.png", np.zeros((2, 2), np.uint8))
    assert list(tmp_path.iterdir()) == []


# --- the command line: 0 ok, 1 task failed, 2 bad input (one line, nothing written), 3 internal ------

def _d2f(*args, cwd):
    return subprocess.run([str(D2F), *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=120,
                          env={**os.environ, "OMP_NUM_THREADS": "1"})


def _files(d: Path) -> None:
    import cv2

    (d / "afile").write_text("")
    np.save(d / "x.npy", np.zeros(3))
    np.save(d / "D0.npy", np.ones((3, 4), np.float32))
    cv2.imwrite(str(d / "I0.png"), np.zeros((3, 4, 3), np.uint8))
    for name, w in (("null", "null"), ("list", "[640]"), ("inf", "Infinity")):
        (d / f"cam_{name}.json").write_text(f'{{"width": {w}, "height": 3, "K": [[5,0,2],[0,5,1],[0,0,1]], '
                                            '"T_robot_cam": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}')


FROM_FILES = ["run", "--rgb", "I0.png", "--depth", "D0.npy", "--video", "x.npy", "--point", "1", "1"]
BAD_INPUT = [
    ("scene render --out at a file", ["scene", "render", "push_t", "--out", "afile"], "exists and is not a folder"),
    ("scene render --out unwritable", ["scene", "render", "push_t", "--out", "afile/sub"], "is a file, not a folder"),
    ("scene render --out in /proc", ["scene", "render", "push_t", "--out", "/proc/d2f_test"], "cannot write"),
    ("run --out at a file", ["run", "--task", "bread_in_bowl", "--out", "afile"], "exists and is not a folder"),
    ("eval --out at a file", ["eval", "--task", "bread_in_bowl", "--trials", "1", "--out", "afile"], "not a folder"),
    ("pusht collect --out unwritable", ["pusht", "collect", "--n", "1", "--out", "afile/t.npz"], "not a folder"),
    ("pusht collect --out at a folder", ["pusht", "collect", "--n", "1", "--out", "."], "to end in .npz"),
    ("--seed 2^64", ["scene", "render", "push_t", "--seed", str(2**64), "--out", "o"], "seed in"),
    ("--seed -1", ["run", "--task", "bread_in_bowl", "--seed", "-1", "--out", "o"], "seed in"),
    ("camera width null", [*FROM_FILES, "--camera", "cam_null.json", "--out", "o"], "camera width"),
    ("camera width list", [*FROM_FILES, "--camera", "cam_list.json", "--out", "o"], "camera width"),
    ("camera width inf", [*FROM_FILES, "--camera", "cam_inf.json", "--out", "o"], "camera width"),
    ("pusht train .npy", ["pusht", "train", "--model", "pose", "--data", "x.npy", "--out", "m.pt"], ".npz file"),
    ("pusht train into the shipped checkpoints", ["pusht", "train", "--model", "pose", "--out",
                                                  str(Path(d2f.__file__).parent / "pusht" / "checkpoints" / "pose.pt")],
     "inside the shipped checkpoints"),
    ("pusht score .npy", ["pusht", "score", "--data", "x.npy"], ".npz file"),
    ("run --num-points 0", ["run", "--task", "bread_in_bowl", "--num-points", "0", "--out", "o"], "num-points"),
    ("run --steps 0", ["run", "--task", "bread_in_bowl", "--steps", "0", "--out", "o"], "steps"),
    ("run --video with the sim generator", ["run", "--task", "bread_in_bowl", "--video-generator", "sim", "--video", "x.npy",
                                            "--out", "o"], "--video-generator file"),
    ("run --video missing", ["run", "--task", "bread_in_bowl", "--video", "nothere.mp4", "--out", "o"], "no video at"),
    ("run --video-generator file without --video", ["run", "--task", "bread_in_bowl", "--video-generator", "file",
                                                    "--out", "o"], "needs --video"),
    ("eval seed + trials too large", ["eval", "--task", "push_t", "--seed", str(2**32 - 1), "--trials", "3", "--out", "o"],
     "seed"),
    ("robot --q nan", ["robot", "--q", "nan"], "finite"),
    ("robot --q wrong length", ["robot", "--q", "1", "2"], "expected q with 7 values"),
    ("plan --steps 1", ["plan", "--flow", "f.npz", "--grasps", "g.json", "--steps", "1", "--out", "p.npz"], "steps"),
    ("plan missing flow", ["plan", "--flow", "f.npz", "--grasps", "g.json", "--out", "p.npz"], "flow file not found"),
    ("flow --fps inf", ["flow", "--video", "x.npy", "--depth", "D0.npy", "--camera", "cam_inf.json", "--fps", "inf",
                        "--out", "f.npz"], "finite"),
]


@pytest.fixture(scope="module")
def cli_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    _files(d)
    return d


@pytest.mark.parametrize("case, args, expect", BAD_INPUT, ids=[c[0] for c in BAD_INPUT])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(cli_dir, case, args, expect):
    before = sorted(p.name for p in cli_dir.iterdir())
    r = _d2f(*args, cwd=cli_dir)
    assert r.returncode == 2, (case, r.returncode, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr and expect in r.stderr, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 or (lines[0].startswith("usage:") and lines[-1].startswith("d2f")), r.stderr  # argparse: usage + error
    assert sorted(p.name for p in cli_dir.iterdir()) == before  # nothing half-written, no folder made
    assert not list(cli_dir.glob(".*tmp*"))


@pytest.fixture
def fake_command(monkeypatch):
    """``d2f robot`` made to raise what the test wants (in process)."""
    import d2f.cli.robots

    def use(exc):
        def run(args):
            raise exc

        monkeypatch.setattr(d2f.cli.robots, "run", run)

    return use


def test_exit_codes_by_exception(fake_command, capsys):
    from d2f.cli import main

    for exc, code in ((d2f.Error("the scene has no task"), 2), (ValueError("bad"), 2), (FileNotFoundError("gone"), 2),
                      (PermissionError("no"), 2), (RuntimeError("bug"), 3), (ZeroDivisionError("bug"), 3),
                      (KeyError("bug"), 3)):
        fake_command(exc)
        assert main(["robot"]) == code, exc
        err = capsys.readouterr().err
        assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    fake_command(RuntimeError("bug"))
    assert main(["robot", "--debug"]) == 3
    err = capsys.readouterr().err
    assert "Traceback" in err and "internal error: RuntimeError: bug" in err


def test_run_checks_everything_before_dreaming(cli_dir):
    """--num-points 0 and --steps 0 are refused at once (no dream, no video.mp4, no folder)."""
    import time

    for bad in (["--num-points", "0"], ["--steps", "0"], ["--frames", "1"]):
        t = time.perf_counter()
        r = _d2f("run", "--task", "bread_in_bowl", *bad, "--out", "run_o", cwd=cli_dir)
        assert r.returncode == 2 and time.perf_counter() - t < 30, r.stderr
        assert not (cli_dir / "run_o").exists()


# --- plans from files start at q0 ---------------------------------------------------------------------

def test_with_approach_starts_at_q0_and_keeps_the_plan(panda, tmp_path):
    from d2f import _core, robots
    from d2f.pipeline.plan import with_approach

    acc = np.asarray(robots.limits("franka_panda")["acceleration"])
    vel = np.asarray(panda.velocity_limits)
    rng = np.random.default_rng(0)
    qg = READY + rng.normal(0, 0.3, 7)
    W = np.vstack([qg, qg + rng.normal(0, 0.1, 7), qg + rng.normal(0, 0.2, 7)])
    jt = _core.JointTrajectory.time_parameterize(W, vel * 0.3, acc * 0.3)
    p = Plan(times=jt.times, waypoints=jt.positions, tcp_poses=np.stack([panda.fk(q) for q in jt.positions]),
             joint_names=list(panda.joint_names))
    pre = qg + rng.normal(0, 0.05, 7)
    a = with_approach(panda, p, READY, via=[pre], speed=0.3, acceleration_limits=acc)
    np.testing.assert_allclose(a.waypoints[0], READY, atol=0)
    info = a.metadata["approach"]
    t = np.linspace(0.0, a.duration, 20001)
    q, qd, _ = a.sample(t)
    assert np.abs(np.diff(q, axis=0)).max() < 0.01  # no jump anywhere
    rest = (t >= info["close_gripper_s"][0]) & (t <= info["close_gripper_s"][1])
    assert np.abs(q[rest] - qg).max() < 1e-3 and np.abs(qd[rest]).max() < 0.05  # at rest at the grasp
    follow = t >= info["follow_from_s"]
    q2, _, _ = p.sample(t[follow] - info["follow_from_s"])
    assert np.abs(q[follow] - q2).max() < 1e-3  # the plan itself, shifted in time
    v_ratio, a_ratio = a.trajectory.limit_ratios(vel, acc)
    assert v_ratio <= 0.31 and a_ratio <= 0.35
    assert with_approach(panda, p, qg) is p  # already there: unchanged
    with pytest.raises(ValueError, match="q0"):
        with_approach(panda, p, np.zeros(6))
    back = Plan.load(a.save(tmp_path / "approach.npz"))
    assert back.metadata["approach"]["follow_from_s"] == info["follow_from_s"]


def test_eval_push_t_uses_the_seed(monkeypatch, tmp_path):
    """`d2f eval --task push_t --seed S` was ignored; now the planner seeds start at S."""
    import d2f.pusht.dynamics as pd
    import d2f.pusht.eval as pe
    from d2f.cli import main

    seen = {}
    monkeypatch.setattr(pe, "run_ablation", lambda *a, **k: seen.update(k) or "table")
    assert main(["eval", "--task", "push_t", "--seed", "5", "--trials", "1", "--out", str(tmp_path / "o")]) == 0
    assert seen["seed"] == 5
    monkeypatch.undo()
    calls = []
    monkeypatch.setattr(pd, "load_model", lambda name, d=None: object())
    monkeypatch.setattr(pe, "ablation_table", lambda results: "table")
    monkeypatch.setattr(pe, "run_episode", lambda model, state, seed, **k: calls.append((state, seed)) or {
        "success": True, "pushes": 1, "position_error": 0.0, "angle_error": 0.0, "stop": "test"})
    pe.run_ablation(["heuristic"], len(pe.INITIAL_STATES) + 2, r=1, max_pushes=1, observation="rendered",
                    flow="scripted-sim-state", seed=7)
    assert [s for _, s in calls] == [7] * len(pe.INITIAL_STATES) + [8, 8]


def test_plan_functions_refuse_non_real_arrays(panda):
    """Found by the fuzz suite: np.asarray(q0, float) turned a datetime64 q0 into numbers."""
    from d2f.plan import make_joint_plan, optimize_rigid_grasp

    for bad in (np.zeros(7, "datetime64[s]"), np.zeros(7, complex), np.array(["0"] * 7), np.array([None] * 7)):
        with pytest.raises(ValueError, match="q0"):
            optimize_rigid_grasp(panda, bad, np.zeros((1, 3)), np.zeros((2, 1, 3)), np.ones((2, 1), bool))
        with pytest.raises(ValueError, match="q0"):
            make_joint_plan(panda, bad, np.tile(np.eye(4), (2, 1, 1)))
        with pytest.raises(ValueError, match="q0"):
            plan_rigid_grasp(panda, bad, np.zeros((3, 2, 3)), np.ones((3, 2), bool))
    with pytest.raises(ValueError, match="points"):
        plan_rigid_grasp(panda, READY, np.zeros((3, 2, 3), complex), np.ones((3, 2), bool))


def test_json_files_are_valid_json_with_null_for_a_non_finite_number(tmp_path):
    # json.dumps writes NaN and Infinity, which strict readers (a browser's JSON.parse, jq) refuse
    import json

    from d2f._json import write_json_atomic

    p = write_json_atomic(tmp_path / "s.json", {"err": float("nan"), "arr": np.array([1.0, np.inf]), "t": (np.float32(-np.inf), 2),
                                                "ok": np.float64(0.5), "n": np.int64(3)})
    text = p.read_text()
    assert "NaN" not in text and "Infinity" not in text
    assert json.loads(text, parse_constant=lambda c: pytest.fail(f"{c} in the file")) == \
        {"err": None, "arr": [1.0, None], "t": [None, 2], "ok": 0.5, "n": 3}
