"""The one resolver for robot assets (docs/style.rst 17).

``path("franka_panda")`` is the URDF of a robot shipped with d2f; ``directory(name)`` its folder.
Assets are looked up in the installed package data first (``d2f/_robots`` in a wheel), then in the
source checkout's ``robots/`` folder.
"""

from __future__ import annotations

import json
from pathlib import Path

__all__ = ["available", "directory", "path", "limits"]


def _roots() -> list[Path]:
    here = Path(__file__).resolve().parent
    return [here / "_robots", here.parent.parent / "robots"]


def available() -> list[str]:
    """Names of the robots that can be resolved."""
    names: set[str] = set()
    for root in _roots():
        if root.is_dir():
            names.update(p.name for p in root.iterdir() if (p / f"{p.name}.urdf").is_file())
    return sorted(names)


def directory(name: str) -> Path:
    """Folder of robot ``name``. Raises ValueError for an unknown robot, listing the known ones."""
    for root in _roots():
        candidate = root / name
        if (candidate / f"{name}.urdf").is_file():
            return candidate
    raise ValueError(f"unknown robot {name!r}; available robots: {', '.join(available()) or 'none'}")


def path(name: str) -> Path:
    """URDF file of robot ``name``, e.g. ``path("franka_panda")``."""
    return directory(name) / f"{name}.urdf"


def limits(name: str) -> dict:
    """Limits that URDF cannot hold (acceleration, jerk, gripper), from ``limits.json``."""
    file = directory(name) / "limits.json"
    if not file.is_file():
        raise ValueError(f"robot {name!r} has no limits.json in {file.parent}")
    return json.loads(file.read_text())
