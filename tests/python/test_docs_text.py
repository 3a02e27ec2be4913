"""The README and the docs stay what a newcomer can follow: a short README, no issue numbers outside the
dated notes and the changelog, no citation of a document that is not in the repository."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _tracked() -> list[Path]:
    out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:  # not a git checkout (an sdist): every file under the root
        return [p for p in ROOT.rglob("*") if p.is_file() and ".git" not in p.parts]
    return [ROOT / f for f in out.stdout.splitlines() if (ROOT / f).is_file()]


def test_readme_is_short():
    assert len((ROOT / "README.md").read_text().splitlines()) <= 150


def test_no_issue_numbers_in_user_facing_text():
    pages = [ROOT / "README.md", *(p for p in (ROOT / "docs").rglob("*") if p.is_file() and p.suffix in (".rst", ".md", ".py"))]
    for p in pages:
        if "notes" in p.relative_to(ROOT).parts:
            continue
        hits = re.findall(r"issue [0-9]+", p.read_text(encoding="utf-8"), flags=re.I)
        assert not hits, (p, hits)


# Citations of the design and style notes by their old names, or of documents beside the repository:
# none may appear (the notes are docs/design.rst and docs/style.rst).
PENDING: set[str] = set()
ABSENT = re.compile(r"\b(?:DESIGN|STYLE)\.md\b|\.\./shared/(?:DESIGN|STYLE|paper)")


def test_no_file_cites_a_document_that_is_not_in_the_repository():
    me = Path(__file__).resolve()
    found = set()
    for p in _tracked():
        if p.resolve() == me or p.suffix in (".npz", ".png", ".pt", ".zip", ".npy", ".mp4", ".so"):
            continue
        try:
            text = p.read_text(encoding="utf-8")
        except (UnicodeDecodeError, OSError):
            continue
        if ABSENT.search(text):
            found.add(p.relative_to(ROOT).as_posix())
    assert found <= PENDING, sorted(found - PENDING)
    for name in ("docs/design.rst", "docs/style.rst"):
        assert (ROOT / name).is_file()
