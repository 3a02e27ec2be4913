"""The generated pages are current: the CLI reference against the argparse parsers, the results tables
(docs and README) against bench/data/results/."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _check(script: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / "scripts" / script), "--check"], capture_output=True, text=True,
                          cwd=ROOT)


def test_cli_reference_is_current():
    r = _check("cli_reference.py")
    assert r.returncode == 0, r.stderr


def test_cli_reference_fails_when_a_parser_changes(monkeypatch):
    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        import cli_reference
        import d2f.cli

        real = d2f.cli.build_parser

        def changed():
            import argparse

            p = real()
            sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
            sub.choices["robot"].add_argument("--a-new-option", default=3, help="a new option [m]")
            return p

        monkeypatch.setattr(d2f.cli, "build_parser", changed)
        assert "--a-new-option" in cli_reference.page() and cli_reference.page() != cli_reference.PAGE.read_text()
        assert cli_reference.main(["--check"]) == 1
    finally:
        sys.path.remove(str(ROOT / "scripts"))


def test_every_option_of_every_command_is_on_the_page():
    import argparse

    from d2f.cli import build_parser

    page = (ROOT / "docs" / "_generated" / "cli.rst").read_text()

    def walk(p, prog):
        assert f"\n{prog}\n" in page or prog == "d2f", prog
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                for name, sub in a.choices.items():
                    walk(sub, f"{prog} {name}")
            elif a.option_strings and not isinstance(a, (argparse._HelpAction, argparse._VersionAction)) and prog != "d2f":
                assert any(f"``{o}" in page for o in a.option_strings), (prog, a.option_strings)

    walk(build_parser(), "d2f")


def test_results_tables_are_current():
    r = _check("results_tables.py")
    assert r.returncode == 0, r.stderr


def test_every_result_file_says_how_where_and_when():
    files = sorted((ROOT / "bench" / "data" / "results").glob("*.json"))
    assert files
    for f in files:
        d = json.loads(f.read_text())
        for key in ("title", "date", "commit", "machine"):
            assert d.get(key), (f.name, key)
        assert d["date"] in f.stem, f.name
        assert d.get("commands") or d.get("source"), f.name


def test_the_headline_keeps_the_open_oven_report_with_its_command():
    readme = (ROOT / "README.md").read_text()
    row = next(line for line in readme.splitlines() if line.startswith("| Open Oven |"))
    # the doors' report file gives the row: its result and its command, with the file's date
    doors = sorted((ROOT / "bench" / "data" / "results").glob("doors_*.json"))[-1]
    d = json.loads(doors.read_text())
    oven = next(h for h in d["headline"] if h[0] == "Open Oven")
    assert oven[1] in row and oven[3] in row and d["date"] in row, (row, oven)
    assert "d2f eval --task open_oven" in row
