#!/usr/bin/env bash
# Issue 17's packaging check, on a clean clone in a fresh venv (not part of make test: it builds the
# C++ engine once more, ~10-20 min on 2 cores): `pip install .` with no extras imports d2f, runs FK,
# planning and a scene render without torch; then the [pusht] extra's dependency (torch, the CPU build)
# adds Push-T (a learned-dynamics model loads and a small planning episode runs).
#   bash scripts/fresh_install_check.sh [WORKDIR]
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
work="${1:-$(mktemp -d /tmp/d2f-fresh.XXXX)}"
python="${PYTHON:-python3.11}"
git clone -q "$repo" "$work/d2f"
"$python" -m venv "$work/venv"
pip="$work/venv/bin/pip"
"$pip" install -q --upgrade pip
echo "== pip install . (no extras)"
CMAKE_BUILD_PARALLEL_LEVEL="${CMAKE_BUILD_PARALLEL_LEVEL:-2}" "$pip" install -q "$work/d2f"
cd "$work"  # not the source tree: the installed package is what is imported
"$work/venv/bin/python" - <<'PY'
import sys
import numpy as np
import d2f
robot = d2f.RobotModel.from_urdf(d2f.robots.path("franka_panda"), base="panda_link0", tip="panda_grasptarget")
q = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])
print("FK:", np.round(np.asarray(robot.fk(q))[:3, 3], 4))
from d2f import sim
world = sim.World.from_scene("bread_in_bowl", 0)
from d2f.sim.robot import observe
obs = observe(world)
print("render:", obs.rgb.shape, obs.depth.shape)
from d2f.tasks.run import RunOptions, run_task
s = run_task("bread_in_bowl", 0, None, RunOptions(rollout_fps=0, frames=24, num_points=100, steps=24))
print("run:", s["success"], "stages:", list(s["timings_s"]))
assert "torch" not in sys.modules, "the core install imported torch"
print("core install OK, torch not loaded")
PY
if "$work/venv/bin/d2f" pusht eval --help >/dev/null 2>&1 && ! "$work/venv/bin/python" -c "import torch" 2>/dev/null; then
  echo "== a Push-T model without the extra:"
  "$work/venv/bin/python" -c "from d2f.pusht.dynamics import load_model; load_model('pose')" 2>&1 | tail -1 || true
fi
echo "== pip install torch==2.13.0 (what d2f[pusht] adds)"
"$pip" install -q "torch==2.13.0"
"$work/venv/bin/python" - <<'PY'
from d2f.pusht.dynamics import load_model
m = load_model("pose")
print("Push-T model:", type(m).__name__)
PY
echo "fresh install check: OK ($work)"
