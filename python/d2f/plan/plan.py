"""`Plan`: an executable joint plan with its provenance, saved and loaded as one ``.npz`` file."""

from __future__ import annotations

import json
import os
import io
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from d2f import _core
from d2f._arrays import json_object, read_npz, real_array
from d2f._atomic import write_bytes_atomic

__all__ = ["Plan", "FORMAT_VERSION"]

FORMAT_VERSION = 1
_OPT_ARRAYS = ("q", "tcp_poses", "mean_point_error")


@dataclass
class Plan:
    """Joint waypoints with times, TCP poses, the optimisation that produced them, and a status.

    ``status`` is ``"ok"`` when the optimisation converged (or hit its iteration limit with a usable
    result) and every waypoint has an IK solution; otherwise ``"optimisation_failed"`` or
    ``"ik_failed"``, with ``message`` saying why.
    """

    times: np.ndarray  # (K,) [s]
    waypoints: np.ndarray  # (K, N) [rad]
    tcp_poses: np.ndarray  # (K, 4, 4)
    joint_names: list[str]
    status: str = "ok"
    message: str = ""
    optimisation: dict[str, Any] = field(default_factory=dict)
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.times = real_array(self.times, "times")
        self.waypoints = real_array(self.waypoints, "waypoints")
        self.tcp_poses = real_array(self.tcp_poses, "tcp_poses")
        k = self.times.shape[0] if self.times.ndim == 1 else -1
        if k < 1 or self.waypoints.ndim != 2 or self.waypoints.shape[0] != k or self.tcp_poses.shape != (k, 4, 4):
            raise ValueError(f"inconsistent plan: times {self.times.shape}, waypoints {self.waypoints.shape}, "
                             f"tcp_poses {self.tcp_poses.shape}")
        for name in ("times", "waypoints", "tcp_poses"):
            if not np.isfinite(getattr(self, name)).all():
                raise ValueError(f"expected finite plan {name}, got NaN or inf")
        if isinstance(self.joint_names, (str, bytes)) or not all(isinstance(n, str) for n in self.joint_names):
            raise ValueError(f"expected joint_names as a list of strings, got {self.joint_names!r}")
        self.joint_names = list(self.joint_names)
        if len(self.joint_names) != self.waypoints.shape[1]:
            raise ValueError(f"{len(self.joint_names)} joint names for {self.waypoints.shape[1]} joints")
        if not isinstance(self.status, str) or not isinstance(self.message, str):
            raise ValueError(f"expected status and message as strings, got {self.status!r}, {self.message!r}")
        if not isinstance(self.optimisation, dict) or not isinstance(self.metadata, dict):
            raise ValueError("expected optimisation and metadata as dicts")
        self._trajectory = _core.JointTrajectory(self.times, self.waypoints)

    @property
    def success(self) -> bool:
        return self.status == "ok"

    @property
    def duration(self) -> float:
        return float(self.times[-1] - self.times[0])

    @property
    def trajectory(self) -> _core.JointTrajectory:
        """The C++ sampler of this plan (the one the simulator and the controller use)."""
        return self._trajectory

    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qd, qdd) at times t [s], each (len(t), N); before/after the plan it holds the ends at rest."""
        return self._trajectory.sample(np.atleast_1d(np.asarray(t, dtype=np.float64)))

    @classmethod
    def from_results(cls, robot, q0, result, joint_plan, metadata: dict | None = None) -> "Plan":
        ok_opt = result.status in (_core.RigidGraspStatus.converged, _core.RigidGraspStatus.iteration_limit)
        if not ok_opt:
            status, message = "optimisation_failed", result.message
        elif not joint_plan.success:
            status, message = "ik_failed", joint_plan.message
        else:
            status, message = "ok", ""
        optimisation = {
            "status": result.status.name,
            "message": result.message,
            "iterations": int(result.iterations),
            "solve_time": float(result.solve_time),
            "cost": {k: float(getattr(result.cost, k)) for k in ("flow", "reachability", "smoothness", "manipulability", "total")},
            "initial_cost": float(result.initial_cost.total),
            "q0": np.asarray(q0, dtype=np.float64).tolist(),
            "q": np.asarray(result.q),
            "tcp_poses": np.asarray(result.tcp_poses),
            "mean_point_error": np.asarray(result.mean_point_error),
        }
        return cls(times=joint_plan.trajectory.times, waypoints=joint_plan.waypoints, tcp_poses=joint_plan.tcp_poses,
                   joint_names=list(robot.joint_names), status=status, message=message, optimisation=optimisation,
                   metadata=dict(metadata or {}))

    # --- files ---------------------------------------------------------------------------------

    def save_controller(self, path: str | os.PathLike, lower=None, upper=None, pull: dict | None = None) -> Path:
        """Writes the trajectory file a controller loads with ``d2f_trajectory_load`` (d2f/control.h),
        through the C library's own writer (``d2f_trajectory_save``: atomic): little-endian "D2FTRAJ\\0",
        u32 version, u32 dof, u64 count, f64 times, f64 positions (waypoint-major), f64 lower, f64 upper,
        u32 CRC-32 (zlib) of the bytes before it. ``lower`` / ``upper`` are the position limits the
        controller clamps to (default: none). ``pull``: a compliant pull about a joint for the arm to
        make after this trajectory (`d2f.plan.compliance.controller_pull`), written as version 2.
        ValueError (nothing written) for limits of the wrong size or a pull out of range."""
        k, n = self.waypoints.shape
        lo = np.full(n, -np.inf) if lower is None else np.asarray(lower, dtype=np.float64)
        hi = np.full(n, np.inf) if upper is None else np.asarray(upper, dtype=np.float64)
        if lo.shape != (n,) or hi.shape != (n,):
            raise ValueError(f"expected lower and upper with {n} values, got {lo.shape} and {hi.shape}")
        traj = _core.ControllerTrajectory.from_arrays(np.asarray(self.times, dtype=np.float64),
                                                      np.ascontiguousarray(self.waypoints, dtype=np.float64), lo, hi)
        if pull is not None:
            traj = traj.with_pull(**pull)
        path = Path(path)
        traj.save(path)
        return path

    def save(self, path: str | os.PathLike) -> Path:
        """Writes ``path`` (.npz) atomically: a temporary file in the same folder, then a rename."""
        path = Path(path)
        arrays = {"times": self.times, "waypoints": self.waypoints, "tcp_poses": self.tcp_poses}
        opt_meta = {}
        for key, value in self.optimisation.items():
            if key in _OPT_ARRAYS:
                arrays[f"optimisation/{key}"] = np.asarray(value, dtype=np.float64)
            else:
                opt_meta[key] = value
        meta = {"format": "d2f.plan", "format_version": FORMAT_VERSION, "joint_names": self.joint_names,
                "status": self.status, "message": self.message, "optimisation": opt_meta, "metadata": self.metadata}
        arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
        buffer = io.BytesIO()
        np.savez(buffer, **arrays)
        return write_bytes_atomic(path, buffer.getvalue())

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Plan":
        """Reads a plan written by `save`; checks the format version, the types and the shapes.
        ValueError naming the file and the problem for a missing file and for anything wrong in it."""
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"no plan file at {path}")
        arrays = read_npz(path, "a readable d2f plan file")
        if "meta" not in arrays:
            raise ValueError(f"{path}: not a d2f plan file (no 'meta' entry)")
        meta = json_object(arrays.pop("meta"), path, "plan")
        if meta.get("format") != "d2f.plan":
            raise ValueError(f"{path}: not a d2f plan file (format {meta.get('format')!r})")
        if meta.get("format_version") != FORMAT_VERSION:
            raise ValueError(f"{path} has plan format version {meta.get('format_version')!r}, this d2f reads {FORMAT_VERSION}")
        names = meta.get("joint_names")
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise ValueError(f"{path}: expected joint_names as a list of strings, got {names!r}")
        for key, kind in (("status", str), ("message", str), ("optimisation", dict), ("metadata", dict)):
            if key == "status" and key not in meta:
                raise ValueError(f"{path}: the plan has no status")
            if key in meta and not isinstance(meta[key], kind):
                raise ValueError(f"{path}: expected the plan's {key} as a JSON {'string' if kind is str else 'object'}, "
                                 f"got {type(meta[key]).__name__}")
        optimisation = dict(meta.get("optimisation", {}))
        for key in _OPT_ARRAYS:
            if f"optimisation/{key}" in arrays:
                optimisation[key] = arrays[f"optimisation/{key}"]
        for key in ("times", "waypoints", "tcp_poses"):
            if key not in arrays:
                raise ValueError(f"{path} lacks the array {key!r}")
        try:
            return cls(times=arrays["times"], waypoints=arrays["waypoints"], tcp_poses=arrays["tcp_poses"],
                       joint_names=names, status=meta["status"], message=meta.get("message", ""),
                       optimisation=optimisation, metadata=meta.get("metadata", {}))
        except ValueError as e:
            raise ValueError(f"{path}: {e}") from None
