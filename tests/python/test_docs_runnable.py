"""The docs run: every shell block marked runnable (``:class: runnable``) in the getting-started page and
every Python example in docs/ is executed, at the small sizes the blocks themselves use."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
BLOCK = re.compile(r"^\.\. code-block:: (\w+)\n((?:[ \t]+:[\w-]+:.*\n)*)\n((?:(?:[ \t]+.*)?\n)+)", re.M)


def blocks(page: Path, language: str) -> list[tuple[str, str]]:
    """(options, code) of each ``.. code-block:: language`` on the page, code dedented."""
    out = []
    for lang, options, body in BLOCK.findall(page.read_text(encoding="utf-8")):
        if lang != language:
            continue
        lines = body.rstrip("\n").split("\n")
        indent = min(len(x) - len(x.lstrip()) for x in lines if x.strip())
        out.append((options, "\n".join(x[indent:] for x in lines) + "\n"))
    return out


def test_the_parser_finds_the_blocks():
    runnable = [c for o, c in blocks(DOCS / "getting-started.rst", "sh") if ":class: runnable" in o]
    assert len(runnable) >= 2 and "d2f run" in runnable[0] and "d2f view" in runnable[1]
    assert any("import d2f" in c for _, c in blocks(DOCS / "getting-started.rst", "python"))


def test_getting_started_shell_blocks_run(tmp_path):
    """The demo at small sizes, then its recording for viser's static client (about 20 s)."""
    if importlib.util.find_spec("viser") is None:
        pytest.skip("the view extra (viser) is not installed: d2f view cannot run")
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    script = "set -euo pipefail\n" + "".join(c for o, c in blocks(DOCS / "getting-started.rst", "sh")
                                             if ":class: runnable" in o)
    r = subprocess.run(["bash", "-c", script], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    assert (tmp_path / "out" / "demo" / "plan.npz").is_file() and (tmp_path / "out" / "demo.viser").is_file()
    assert "look at it in 3D: d2f view out/demo" in r.stdout.splitlines(), r.stdout
    # make demo prints only d2f's own lines: no TensorFlow Lite or absl log line reached stderr
    from d2f.cli._quiet import is_noise

    assert not [line for line in r.stderr.splitlines() if is_noise(line.encode())], r.stderr


PAGES = sorted(p for p in DOCS.rglob("*.rst") if blocks(p, "python"))


@pytest.mark.parametrize("page", PAGES, ids=[p.relative_to(DOCS).as_posix() for p in PAGES])
def test_python_examples_run(page, tmp_path):
    """A page's Python blocks, in order, in one fresh interpreter."""
    code = "\n".join(c for _, c in blocks(page, "python"))
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
