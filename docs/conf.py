# Sphinx configuration of d2f's documentation (reStructuredText; `make docs` builds it with warnings as errors).
from __future__ import annotations

project = "d2f"
author = "the d2f authors"
copyright = "the d2f authors, Apache-2.0"  # noqa: A001 - Sphinx's name

extensions = ["sphinx.ext.autodoc"]
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False}
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # the docstrings state shapes and units; the signatures stay readable
autoclass_content = "both"

exclude_patterns = ["_build", "notes/*.md", "_generated/README.txt"]
templates_path: list[str] = []
html_theme = "alabaster"
html_static_path: list[str] = []
html_theme_options = {"description": "robots following the 3D object flow a video model imagines",
                      "fixed_sidebar": True}
nitpicky = False
suppress_warnings: list[str] = []


def _escape_bars(app, what, name, obj, options, lines):
    """Docstrings write |x| for a norm or an absolute value; reStructuredText would read a substitution."""
    for i, line in enumerate(lines):
        if "|" in line:
            lines[i] = line.replace("|", r"\|")


def setup(app):
    app.connect("autodoc-process-docstring", _escape_bars)
