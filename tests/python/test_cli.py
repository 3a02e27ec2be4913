"""The d2f command line: subcommands register, errors are messages with exit code 2."""

from __future__ import annotations

import subprocess
import sys

from d2f import cli


def test_robot_command(capsys):
    assert cli.main(["robot", "franka_panda", "--q", "0", "-0.785", "0", "-2.356", "0", "1.571", "0.785"]) == 0
    out = capsys.readouterr().out
    assert "franka_panda: 7 joints" in out and "panda_joint7" in out


def test_bad_input_is_a_message(capsys):
    assert cli.main(["robot", "franka_panda", "--q", "0", "1"]) == 2
    assert "expected q with 7 values, got 2" in capsys.readouterr().err


def test_console_script_installed():
    out = subprocess.run([sys.executable, "-m", "d2f.cli", "--help"], capture_output=True, text=True, check=True)
    assert "robot" in out.stdout


def test_version():
    import d2f

    out = subprocess.run([sys.executable, "-m", "d2f.cli", "--version"], capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.strip() == f"d2f {d2f.__version__}"
