"""Atomic writes: the package's one writer (docs/style.rst 11).

A file is written to a temporary file beside its destination, flushed to disk (``fsync``), given the
mode a plain ``open(path, "w")`` would give it (0666 less the umask, typically 0644 — not mkstemp's
0600), renamed onto the destination, and the folder's entry is flushed too. On any failure, an
interrupt included, the temporary file is removed and the destination is left as it was.
"""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

__all__ = ["atomic_path", "write_bytes_atomic", "write_text_atomic", "file_mode", "probe_folder"]


def _umask() -> int:
    try:  # Linux: read it without changing it (os.umask sets it, racing other threads)
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def file_mode() -> int:
    """0666 less the process's umask: the mode ``open(path, "w")`` gives a new file."""
    return 0o666 & ~_umask()


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:  # a folder that cannot be opened (some platforms): the rename itself is done
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _prepare(path: Path) -> None:
    if path.is_dir():
        raise ValueError(f"cannot write {path}: it is a folder")
    parent = path.parent
    if parent.exists() and not parent.is_dir():
        raise ValueError(f"cannot write {path}: {parent} is a file, not a folder")
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise ValueError(f"cannot write {path}: a part of {parent} is a file, not a folder") from None
    except OSError as e:
        raise ValueError(f"cannot create the folder {parent}: {e.strerror or e}") from None


def probe_folder(folder: str | os.PathLike, what: str = "output") -> None:
    """ValueError unless a file can be created in ``folder``, or, where it does not exist yet, in its
    nearest existing ancestor (which must be a folder): a command checks its outputs so before any work.
    Creates nothing that stays."""
    folder = Path(folder)
    probe = folder
    while not probe.exists() and probe.parent != probe:
        probe = probe.parent
    if not probe.is_dir():
        raise ValueError(f"{what} {folder}: {probe} is a file, not a folder")
    try:
        fd, tmp = tempfile.mkstemp(prefix=".d2f-probe-", dir=probe)
    except OSError as e:
        raise ValueError(f"{what} {folder}: cannot write in {probe} ({e.strerror or e})") from None
    os.close(fd)
    os.unlink(tmp)


@contextmanager
def atomic_path(path: str | os.PathLike, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` for a writer to fill; on success it is flushed, given the
    umask's mode and renamed onto ``path``; on error (or interrupt) it is removed.

    ``suffix`` (default: ``path``'s own) keeps writers that choose a format by extension working.
    A folder that cannot be created or written raises ValueError naming it.
    """
    path = Path(path)
    _prepare(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp" + (suffix if suffix is not None else path.suffix),
                                   dir=path.parent)
    except OSError as e:
        raise ValueError(f"cannot write in {path.parent}: {e.strerror or e}") from None
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        if not tmp.is_file():
            raise RuntimeError(f"the writer of {path} left no file at {tmp}")
        os.chmod(tmp, file_mode())
        _fsync_file(tmp)
        os.replace(tmp, path)
    except BaseException:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:
            pass
        raise
    _fsync_dir(path.parent)


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> Path:
    """Writes ``data`` to ``path`` atomically; returns the path."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(data)
    return Path(path)


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """Writes ``text`` (UTF-8) to ``path`` atomically; returns the path."""
    return write_bytes_atomic(path, text.encode("utf-8"))
