"""The simulator's truth, and the line the pipeline may not cross (issue 12, "perception boundary").

A robot sees an RGB-D image, its camera calibration, its joints and its gripper: that is an
:class:`d2f.observation.Observation`, and it is all that localisation, flow, grasping, planning and
re-observation may read. Everything else the simulator knows — segmentation, body and link poses,
joint positions of the scene's articulations, the task's success — is *truth*, and only three sides
may hold it, each inside a named role of a :class:`SimOracle`:

- ``"dreamer"``: the stand-in for a video model, which may know the scene (`d2f.tasks.dreamer`,
  `d2f.pusht.dream`);
- ``"judge"``: success and diagnostics after execution;
- ``"user"``: the one click a person gives the robot (`SimOracle.click`), named so in every summary;
- ``"oracle"``: the named upper bound (``--oracle``): today's shortcuts, for ablations only;
- ``"data"``: Push-T's training-data collection, which the paper's appendix does with simulator poses.

:func:`enforce` makes the line checkable: inside it, every truth accessor of `d2f.sim.World` (and
the ``seg`` of every rendered image) raises :class:`OracleAccessError` unless some oracle has a role
open. The tests run every task and a Push-T episode inside it.
"""

from __future__ import annotations

import contextlib
import threading
from typing import Iterator

import numpy as np

__all__ = ["OracleAccessError", "ROLES", "SimOracle", "active_role", "enforce", "role"]

ROLES = ("dreamer", "judge", "user", "oracle", "data")

_state = threading.local()


class OracleAccessError(RuntimeError):
    """Simulator truth was read outside the dreamer, the judge, the user's click or ``--oracle``."""


def _stack() -> list[str]:
    if not hasattr(_state, "roles"):
        _state.roles = []
    return _state.roles


def active_role() -> str | None:
    """The innermost open role of any oracle on this thread (None: the pipeline's side)."""
    s = _stack()
    return s[-1] if s else None


@contextlib.contextmanager
def _open(role: str) -> Iterator[None]:
    if role not in ROLES:
        raise ValueError(f"unknown oracle role {role!r}; expected one of {', '.join(ROLES)}")
    _stack().append(role)
    try:
        yield
    finally:
        _stack().pop()


def role(name: str):
    """A context in which the simulator's truth may be read as ``name`` (one of `ROLES`), for code
    that holds a world of its own (the dreamer's copy of the scene, data collection)."""
    return _open(name)


class SimOracle:
    """The simulator's truth about one world, handed only to the dreamer and the judge.

    Every accessor needs an open role (``with oracle.role("judge"): ...``); called outside one it
    raises :class:`OracleAccessError`, always — not only under :func:`enforce`.
    """

    def __init__(self, world, camera: str = "front"):
        self._world = world
        self.camera = camera
        self.reads: dict[str, int] = {}  # role -> number of truth reads (for the summary)

    def role(self, name: str):
        """A context in which this oracle (and the world's truth accessors) may be read as ``name``."""
        return _open(name)

    def _need(self, what: str) -> None:
        role = active_role()
        if role is None:
            raise OracleAccessError(f"simulator truth ({what}) read by the pipeline: only the dreamer, the judge, "
                                    f"the user's click and --oracle may read it (d2f.sim.oracle)")
        self.reads[role] = self.reads.get(role, 0) + 1

    # --- truth --------------------------------------------------------------------------------------
    @property
    def world(self):
        """The simulated world itself (the dreamer copies its sampled state)."""
        self._need("the world")
        return self._world

    def labels(self) -> list[str]:
        self._need("segmentation labels")
        return list(self._world.segmentation_labels)

    def ids(self, name: str, link: str | None = None) -> list[int]:
        """Segmentation ids of an object (a body, or every link of an articulation / one link)."""
        labels = self.labels()
        if link is not None:
            return [i for i, lab in enumerate(labels) if lab == f"{name}/{link}"]
        return [i for i, lab in enumerate(labels) if lab == name or lab.startswith(name + "/")]

    def mask(self, name: str, camera: str | None = None, link: str | None = None, view=None) -> np.ndarray:
        """(H, W) bool: the object's (or one link's) pixels in the camera's view (robot hidden)."""
        self._need("segmentation")
        if view is None:
            view = self.render(camera)
        return np.isin(np.asarray(view.seg), self.ids(name, link))

    def render(self, camera: str | None = None):
        """The task camera's image with segmentation, the robot hidden (what the dreamer starts from)."""
        self._need("segmentation")
        w = self._world
        w.set_visible("robot", False)
        try:
            return w.render(w.camera(camera or self.camera))
        finally:
            w.set_visible("robot", True)

    def click(self, name: str, camera: str | None = None, link: str | None = None, view=None) -> tuple[int, int]:
        """The user's click, as a stand-in: the pixel of the object's (or one link's) visible region
        farthest from its border (its visible centre), in ``camera``'s view or a given ``view``.
        Nothing else of the mask leaves the oracle."""
        import cv2

        with self.role("user"):
            m = self.mask(name, camera, link=link, view=view)
        if not m.any():
            raise ValueError(f"the {name} is not in the camera's view: nowhere to click")
        dist = cv2.distanceTransform(np.pad(m, 1).astype(np.uint8), cv2.DIST_L2, 5)[1:-1, 1:-1]
        v, u = np.unravel_index(int(np.argmax(dist)), dist.shape)
        return int(u), int(v)

    def body_pose(self, name: str) -> np.ndarray:
        self._need(f"the pose of {name}")
        return np.asarray(self._world.body_pose(name))

    def link_pose(self, name: str, link: str) -> np.ndarray:
        self._need(f"the pose of {name}/{link}")
        return np.asarray(self._world.link_pose(name, link))

    def joint_positions(self, name: str) -> np.ndarray:
        self._need(f"the joints of {name}")
        return np.asarray(self._world.joint_positions(name))

    def success(self):
        """The task's success test (paper thresholds)."""
        self._need("success")
        return self._world.success()


# --- enforcement: the world's truth accessors raise outside a role ------------------------------------
_TRUTH_METHODS = ("body_pose", "link_pose", "joint_positions", "success", "segmentation_id",
                  "cloth_nodes", "cloth_velocities", "cloth_pose", "cloth_anchored")
_TRUTH_PROPERTIES = ("segmentation_labels",)


class _GatedImage:
    """A rendered image whose segmentation needs an open role (rgb and depth are what a camera gives)."""

    def __init__(self, image):
        self._image = image
        self.rgb, self.depth = image.rgb, image.depth

    @property
    def seg(self):
        if active_role() is None:
            raise OracleAccessError("the renderer's segmentation read by the pipeline (d2f.sim.oracle)")
        return self._image.seg

    def __getattr__(self, name):
        return getattr(self._image, name)


@contextlib.contextmanager
def enforce() -> Iterator[None]:
    """Inside: every truth accessor of `d2f.sim.World` raises OracleAccessError unless an oracle role is
    open on this thread (body/link poses, articulation joints, success, segmentation ids and labels,
    the ``seg`` of a rendered image). Not thread-safe against other users of `World`; for tests."""
    from d2f.sim import World

    saved = {}

    def gate(name, fn):
        def gated(self, *a, **k):
            if active_role() is None:
                raise OracleAccessError(f"World.{name} read by the pipeline: simulator truth (d2f.sim.oracle)")
            return fn(self, *a, **k)
        gated.__name__ = name
        return gated

    base = World.__mro__[1]
    for name in _TRUTH_METHODS:
        saved[name] = World.__dict__.get(name)
        setattr(World, name, gate(name, getattr(base, name)))
    for name in _TRUTH_PROPERTIES:
        saved[name] = World.__dict__.get(name)
        prop = getattr(base, name)
        setattr(World, name, property(gate(name, lambda self, _p=prop: _p.fget(self))))
    saved["render"] = World.__dict__.get("render")
    render = base.render
    setattr(World, "render", lambda self, *a, **k: _GatedImage(render(self, *a, **k)))
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                delattr(World, name)
            else:
                setattr(World, name, value)
