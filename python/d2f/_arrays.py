"""Numpy values that come from a caller or a file: one conversion that refuses what is not a real number,
and one ``.npz`` reader whose every failure is a ValueError naming the file."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

__all__ = ["real_array", "read_npz", "json_object", "count"]


def real_array(value, name: str, dtype=np.float64) -> np.ndarray:
    """``value`` as an array of ``dtype``; ValueError for complex, string, bytes, object or datetime data
    (numpy would drop an imaginary part or parse a string), and for anything not convertible."""
    a = value if isinstance(value, np.ndarray) else None
    if a is None:
        try:
            a = np.asarray(value)
        except (TypeError, ValueError, OverflowError) as e:
            raise ValueError(f"expected {name} as an array of numbers, got {type(value).__name__}: {e}") from None
    if a.dtype.kind not in "biuf":
        raise ValueError(f"expected {name} as real numbers, got dtype {a.dtype}")
    if np.dtype(dtype) == np.bool_:  # bool from bool or integer (nonzero = True), never from floats
        if a.dtype.kind not in "biu":
            raise ValueError(f"expected {name} as bool, got dtype {a.dtype}")
        return np.asarray(a, dtype=bool)
    return np.asarray(a, dtype=dtype)


def count(value, name: str, lo: int = 0, hi: int | None = None) -> int:
    """``value`` as an int in [lo, hi]; ValueError for bools, floats, and anything out of range."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"expected {name} as an integer, got {value!r}")
    v = int(value)
    if v < lo or (hi is not None and v > hi):
        raise ValueError(f"expected {name} in [{lo}, {hi if hi is not None else '∞'}], got {v}")
    return v


def read_npz(path: str | os.PathLike, what: str) -> dict[str, np.ndarray]:
    """Every array of the ``.npz`` file ``path``, read now. ValueError "<path> is not <what>: …" for
    anything that goes wrong (no such file, not a zip, truncated, corrupt deflate data, a pickled object
    array, a bad header); ``what`` reads like "a d2f plan file"."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path} is not {what}: no such file")
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except AttributeError:
        raise ValueError(f"{path} is not {what}: a single .npy array, not an .npz archive") from None
    except MemoryError:
        raise ValueError(f"{path} is not {what}: it holds an array too large to read") from None
    except Exception as e:  # noqa: BLE001 - the bytes are untrusted: zlib, zipfile, EOF, pickle, header errors
        raise ValueError(f"{path} is not {what}: {type(e).__name__}: {e}") from None


def json_object(text, path, what: str) -> dict:
    """The JSON object (dict) in ``text`` (str, bytes or a 0-d / 1-d uint8 array); ValueError otherwise."""
    try:
        if isinstance(text, np.ndarray):
            if text.dtype == np.uint8 and text.ndim == 1:
                text = text.tobytes()
            elif text.ndim == 0 and text.dtype.kind in "US":
                text = text.item()
            else:
                raise ValueError(f"a {text.dtype} array of shape {text.shape}")
        if isinstance(text, bytes):
            text = text.decode("utf-8")
        value = json.loads(text)
    except (ValueError, UnicodeDecodeError, RecursionError) as e:
        raise ValueError(f"{path}: the {what} metadata is not valid JSON ({e})") from None
    if not isinstance(value, dict):
        raise ValueError(f"{path}: the {what} metadata is a JSON {type(value).__name__}, expected an object")
    return value
