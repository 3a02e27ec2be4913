"""The core install and its extras (issue 17): with every optional dependency made unimportable, d2f
imports, runs FK, planning and a scene render, and a feature that needs an extra says which one
("install d2f[pusht]") — one line, exit 2 on the CLI — instead of a ModuleNotFoundError; pyproject's
core dependencies hold none of them and every extra the messages name exists."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
OPTIONAL = ("torch", "transformers", "mediapipe", "diffusers", "accelerate", "viser", "yourdfpy", "ray", "gymnasium",
            "stable_baselines3")

# Installed before anything else in the child interpreter: the optional packages cannot be imported.
BLOCKER = f"""
import importlib.abc, sys
class _Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name.split(".")[0] in {OPTIONAL!r}:
            raise ModuleNotFoundError(f"No module named {{name!r}} (blocked by test_extras)")
sys.meta_path.insert(0, _Block())
"""


def _env(tmp_path) -> dict:
    (tmp_path / "sitecustomize.py").write_text(BLOCKER)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), env.get("PYTHONPATH", "")])
    return env


def _python(tmp_path, code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_env(tmp_path), timeout=300)


def test_the_core_runs_fk_planning_and_a_render_without_any_extra(tmp_path):
    code = """
import sys
import numpy as np
import d2f, d2f.flow, d2f.tasks, d2f.pusht, d2f.video, d2f.cli
from d2f import plan, sim
from d2f.plan.synthetic import rigid_flow
try:
    import torch
    raise SystemExit("the blocker did not block torch")
except ImportError:
    pass
r = d2f.RobotModel.from_urdf(d2f.robots.path("franka_panda"), "panda_link0", "panda_grasptarget")
assert np.isfinite(r.fk(np.zeros(7))).all()
f = rigid_flow(r, frames=24, n=30)
p = plan.plan_rigid_grasp(r, f.q[0], f.points, f.visible, steps=8)
assert p.status == "ok", p.message
view = sim.World.from_scene("bread_in_bowl", seed=0).render("front")
assert view.rgb.std() > 1.0
loaded = sorted(m for m in sys.modules if m.split(".")[0] in %r)
assert not loaded, loaded
print("core ok")
""" % (OPTIONAL,)
    r = _python(tmp_path, code)
    assert r.returncode == 0 and "core ok" in r.stdout, r.stdout + r.stderr


def test_a_missing_extra_names_the_extra(tmp_path):
    code = """
import numpy as np
from d2f._extras import MissingExtra
from d2f.pusht.dynamics import PoseModel
try:
    PoseModel.train_on(np.zeros((4, 3)), np.zeros((4, 3)), np.zeros((4, 5)), epochs=1)
except MissingExtra as e:
    print("MSG", e)
"""
    r = _python(tmp_path, code)
    assert r.returncode == 0, r.stderr
    msg = r.stdout.split("MSG ", 1)[1].strip()
    assert "install d2f[pusht]" in msg and "torch" in msg and "\n" not in msg


def test_the_cli_says_which_extra_and_exits_2(tmp_path):
    out = tmp_path / "eval"
    r = subprocess.run([sys.executable, "-m", "d2f.cli", "eval", "--task", "bread_in_bowl", "--trials", "1",
                        "--backend", "ray", "--out", str(out)], capture_output=True, text=True, env=_env(tmp_path), timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "install d2f[ray]" in lines[0], r.stderr
    assert "Traceback" not in r.stderr and not out.exists()


def test_a_learned_push_t_model_without_torch_names_the_extra(tmp_path):
    r = subprocess.run([sys.executable, "-m", "d2f.cli", "pusht", "eval", "--dynamics", "pose", "--trials", "1",
                        "--flow", "scripted-sim-state"], capture_output=True, text=True, env=_env(tmp_path), timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("d2f pusht eval: error: ") and "install d2f[pusht]" in lines[0], r.stderr
    assert "cannot read" not in lines[0] and "Traceback" not in r.stderr  # a missing extra, not a bad checkpoint


def test_pyproject_core_holds_no_optional_dependency_and_every_named_extra_exists():
    from d2f._extras import EXTRAS

    p = tomllib.loads((ROOT / "pyproject.toml").read_text())
    core = " ".join(p["project"]["dependencies"]).lower()
    for name in ("torch", "transformers", "mediapipe", "diffusers", "viser", "ray"):
        assert name not in core, f"{name} is a core dependency"
    extras = p["project"]["optional-dependencies"]
    assert set(EXTRAS) <= set(extras), set(EXTRAS) - set(extras)
    assert any(r.startswith("torch") for r in extras["pusht"]) and any(r.startswith("torch") for r in extras["learned"])
    assert (ROOT / "LICENSE").read_text().lstrip().startswith("Apache License")
    assert p["project"]["license"]["text"] == "Apache-2.0"
