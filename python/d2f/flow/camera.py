"""The calibrated camera of the observation: intrinsics ``K`` and extrinsics ``T_robot_cam``.

Conventions (``docs/design.rst``): OpenCV camera frame (x right, y down, z forward); ``K`` is 3×3
in pixels for an image of ``width``×``height``; ``T_robot_cam`` is the 4×4 camera-to-robot transform
(a point ``p_cam`` maps to ``T_robot_cam @ [p_cam, 1]``). The JSON form is
``{"width": W, "height": H, "K": [[...] ×3], "T_robot_cam": [[...] ×4]}``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from d2f._atomic import write_text_atomic


def _matrix(value, shape: tuple[int, int], name: str) -> np.ndarray:
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as e:
        raise ValueError(f"expected {name} as a {shape[0]}x{shape[1]} matrix of numbers, got {value!r}") from e
    if a.shape != shape:
        raise ValueError(f"expected {name} with shape {shape}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"expected {name} with finite entries, got NaN or inf: {a.tolist()}")
    return a


MAX_SIDE = 65536  # [px] a bound on width and height: larger is a unit mistake, not a camera


def _side(value, name: str) -> int:
    """A camera width or height: an integer (or an integral float) in [1, MAX_SIDE]; ValueError otherwise
    (None, lists, bools, strings, NaN, inf, fractions, 0, negatives, huge values)."""
    ok = not isinstance(value, (bool, np.bool_)) and isinstance(value, (int, float, np.integer, np.floating))
    if ok and isinstance(value, (float, np.floating)):
        ok = bool(np.isfinite(value)) and float(value).is_integer()
    if not ok or not 1 <= int(value) <= MAX_SIDE:
        raise ValueError(f"expected the camera {name} as a positive integer number of pixels (at most {MAX_SIDE}), got {value!r}")
    return int(value)


@dataclass(frozen=True)
class Camera:
    """A pinhole camera: image size [px], intrinsics ``K`` (3×3) and ``T_robot_cam`` (4×4, camera-to-robot)."""

    width: int
    height: int
    K: np.ndarray
    T_robot_cam: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "width", _side(self.width, "width"))
        object.__setattr__(self, "height", _side(self.height, "height"))
        K = _matrix(self.K, (3, 3), "K")
        if K[0, 0] <= 0 or K[1, 1] <= 0 or not np.allclose(K[2], [0, 0, 1]) or abs(K[1, 0]) > 1e-9:
            raise ValueError(f"expected K = [[fx, s, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0, got {K.tolist()}")
        T = _matrix(self.T_robot_cam, (4, 4), "T_robot_cam")
        R = T[:3, :3]
        if not np.allclose(T[3], [0, 0, 0, 1]) or not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
            raise ValueError(f"expected T_robot_cam as a rigid transform (rotation, translation, last row 0 0 0 1), got {T.tolist()}")
        K.setflags(write=False)
        T.setflags(write=False)
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "T_robot_cam", T)

    # --- construction and I/O -------------------------------------------------------------------
    @classmethod
    def of(cls, camera) -> "Camera":
        """From any object with ``width``, ``height``, ``K`` and ``T_robot_cam`` (e.g. a `d2f.sim` camera)."""
        return cls(camera.width, camera.height, np.asarray(camera.K), np.asarray(camera.T_robot_cam))

    @classmethod
    def from_dict(cls, d: dict) -> "Camera":
        if not isinstance(d, dict):
            raise ValueError(f"expected a camera object {{width, height, K, T_robot_cam}}, got {type(d).__name__}")
        missing = [k for k in ("width", "height", "K", "T_robot_cam") if k not in d]
        if missing:
            raise ValueError(f"camera JSON lacks {', '.join(missing)}; expected keys width, height, K, T_robot_cam")
        return cls(d["width"], d["height"], d["K"], d["T_robot_cam"])

    @classmethod
    def load(cls, path: str | Path) -> "Camera":
        from d2f._json import read_json

        d = read_json(path, "camera file")
        try:
            return cls.from_dict(d)
        except ValueError as e:
            raise ValueError(f"{path}: {e}") from None

    def to_dict(self) -> dict:
        return {"width": self.width, "height": self.height, "K": self.K.tolist(), "T_robot_cam": self.T_robot_cam.tolist()}

    def save(self, path: str | Path) -> None:
        write_text_atomic(path, json.dumps(self.to_dict(), indent=2))

    # --- geometry ---------------------------------------------------------------------------------
    def scaled(self, width: int, height: int) -> "Camera":
        """The same camera for an image resized to ``width``×``height`` (intrinsics scaled, pixel centres kept)."""
        sx, sy = width / self.width, height / self.height
        K = self.K.copy()
        K[0, :] *= sx
        K[1, :] *= sy
        # Pixel centres: u' + 0.5 = sx (u + 0.5)
        K[0, 2] += 0.5 * sx - 0.5
        K[1, 2] += 0.5 * sy - 0.5
        return Camera(width, height, K, self.T_robot_cam)

    def backproject(self, uv: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Pixels ``uv`` (...×2) [px] at depths ``z`` (...) [m] → points (...×3) [m] in the camera frame."""
        uv = np.asarray(uv, dtype=np.float64)
        z = np.asarray(z, dtype=np.float64)
        fx, fy, cx, cy, s = self.K[0, 0], self.K[1, 1], self.K[0, 2], self.K[1, 2], self.K[0, 1]
        y = (uv[..., 1] - cy) / fy
        x = (uv[..., 0] - cx - s * y) / fx
        return np.stack([x * z, y * z, z], axis=-1)

    def project(self, p_cam: np.ndarray) -> np.ndarray:
        """Points (...×3) [m] in the camera frame → pixels (...×2) [px]."""
        p = np.asarray(p_cam, dtype=np.float64)
        q = p @ self.K.T
        return q[..., :2] / q[..., 2:3]

    def cam_to_robot(self, p_cam: np.ndarray) -> np.ndarray:
        """Points (...×3) in the camera frame → the robot frame, by ``T_robot_cam``."""
        p = np.asarray(p_cam, dtype=np.float64)
        return p @ self.T_robot_cam[:3, :3].T + self.T_robot_cam[:3, 3]

    def robot_to_cam(self, p_robot: np.ndarray) -> np.ndarray:
        p = np.asarray(p_robot, dtype=np.float64)
        R, t = self.T_robot_cam[:3, :3], self.T_robot_cam[:3, 3]
        return (p - t) @ R
