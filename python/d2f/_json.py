"""JSON files of the package: one reader with the package's errors, one atomic writer that takes numpy
values (arrays as lists, numpy scalars as numbers)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from d2f._atomic import write_text_atomic

__all__ = ["dumps", "finite", "plain", "read_json", "write_json_atomic"]


def plain(o):
    """``json.dumps``'s ``default`` for numpy values (anything else: its ``str``)."""
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer, np.bool_)):
        return o.item()
    return str(o)


def finite(o):
    """``o`` with every non-finite number (NaN, ±inf; Python or numpy, in dicts, lists, tuples and
    arrays) replaced by None: JSON has no NaN, and ``json.dumps`` writes one that strict readers
    (a browser's ``JSON.parse``, ``jq``) refuse."""
    if isinstance(o, dict):
        return {k: finite(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [finite(v) for v in o]
    if isinstance(o, np.ndarray):
        return finite(o.tolist())
    if isinstance(o, (float, np.floating)):
        return float(o) if np.isfinite(o) else None
    return o


def dumps(obj, **kwargs) -> str:
    """``json.dumps`` of ``obj`` as valid JSON: numpy values allowed (`plain`), a non-finite number
    null (`finite`); ``kwargs`` as ``json.dumps``'s (``indent``)."""
    return json.dumps(finite(obj), default=plain, allow_nan=False, **kwargs)


def write_json_atomic(path: str | Path, obj) -> Path:
    """Writes ``obj`` as indented, valid JSON (`dumps`) to ``path`` atomically; returns the path."""
    return write_text_atomic(path, dumps(obj, indent=2))


def read_json(path: str | Path, what: str):
    """The JSON value in ``path``; FileNotFoundError "<what> not found: <path>", ValueError
    "<what> <path> is not valid JSON: …" (also for unreadable files, non-UTF-8 bytes, nesting too deep)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{what} not found: {path}")
    try:
        return json.loads(path.read_bytes().decode("utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as e:
        raise ValueError(f"{what} {path} is not valid JSON: {type(e).__name__}: {e}") from None
    except OSError as e:
        raise ValueError(f"cannot read {what} {path}: {e.strerror or e}") from None
