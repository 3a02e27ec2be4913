"""``ObjectFlow``: the 3D object flow P_{1:T} with visibilities (paper Sec. III-B), saved and loaded.

File format: one ``.npz`` (written atomically) holding the arrays and a ``meta`` entry with JSON
metadata (format version, camera, fps, provenance). Loading checks the version and every shape.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from d2f._arrays import json_object, read_npz, real_array
from d2f._atomic import atomic_path
from d2f.flow.camera import Camera

FORMAT = "d2f.ObjectFlow"
FORMAT_VERSION = 1


@dataclass
class ObjectFlow:
    """3D trajectories of n points on the task object over T frames.

    - ``points`` (T×n×3) float64 [m], robot frame; an invisible entry's value is undefined (NaN here).
    - ``visible`` (T×n) bool: tracked ∧ valid depth ∧ no depth discontinuity ∧ kept by the filters.
    - ``tracks_2d`` (T×n×2) float64 [px] (u, v) in the video, ``track_visible`` (T×n) bool (tracker's own).
    - ``query_px`` (n×2) [px], the sampled pixels at t = 0; ``mask`` (H×W) bool, the object mask on I0.
    - ``movable`` (n,) bool: the movable-part filter's verdict (paper appendix).
    - ``camera``; ``fps`` [Hz]; ``thumb`` (T×3) [m, robot frame] and ``thumb_2d`` (T×2) [px], NaN
      where no hand was found, or None without a hand backend.
    - ``provenance``: backends, versions, parameters, seed, timings.
    """

    points: np.ndarray
    visible: np.ndarray
    tracks_2d: np.ndarray
    track_visible: np.ndarray
    query_px: np.ndarray
    mask: np.ndarray
    movable: np.ndarray
    camera: Camera
    fps: float
    thumb: np.ndarray | None = None
    thumb_2d: np.ndarray | None = None
    provenance: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.points = np.ascontiguousarray(real_array(self.points, "points"))
        self.visible = real_array(self.visible, "visible", bool)
        self.tracks_2d = real_array(self.tracks_2d, "tracks_2d")
        self.track_visible = real_array(self.track_visible, "track_visible", bool)
        self.query_px = real_array(self.query_px, "query_px")
        self.mask = real_array(self.mask, "mask", bool)
        self.movable = real_array(self.movable, "movable", bool)
        if not isinstance(self.camera, Camera):
            raise ValueError(f"expected camera as a d2f.flow.Camera, got {type(self.camera).__name__}")
        if not isinstance(self.provenance, dict):
            raise ValueError(f"expected provenance as a dict, got {type(self.provenance).__name__}")
        if self.points.ndim != 3 or self.points.shape[2] != 3:
            raise ValueError(f"expected points with shape (T, n, 3), got {self.points.shape}")
        if self.points.shape[0] < 1:
            raise ValueError("expected a flow of at least one frame, got 0 frames")
        T, n = self.points.shape[:2]
        for name, shape in (("visible", (T, n)), ("tracks_2d", (T, n, 2)), ("track_visible", (T, n)),
                            ("query_px", (n, 2)), ("movable", (n,)),
                            ("mask", (self.camera.height, self.camera.width))):
            got = getattr(self, name).shape
            if got != shape:
                raise ValueError(f"expected {name} with shape {shape}, got {got}")
        for name in ("thumb", "thumb_2d"):
            v = getattr(self, name)
            if v is not None:
                v = real_array(v, name)
                k = 3 if name == "thumb" else 2
                if v.shape != (T, k):
                    raise ValueError(f"expected {name} with shape ({T}, {k}), got {v.shape}")
                setattr(self, name, v)
        if isinstance(self.fps, (bool, np.bool_)) or not isinstance(self.fps, (int, float, np.integer, np.floating)) \
                or not np.isfinite(self.fps) or self.fps <= 0:
            raise ValueError(f"expected a positive fps, got {self.fps}")

    @property
    def num_frames(self) -> int:
        return self.points.shape[0]

    @property
    def num_points(self) -> int:
        return self.points.shape[1]

    @property
    def articulation(self):
        """The moving part's joint model (`d2f.flow.articulation.Articulation`) from provenance, or
        None when the flow has none (not fitted, or the fit was refused: provenance says why)."""
        from d2f.flow.articulation import Articulation

        rec = self.provenance.get("articulation")
        if not isinstance(rec, dict) or rec.get("status") != "ok":
            return None
        return Articulation.from_dict(rec)

    def visible_points(self, t: int) -> np.ndarray:
        """(k×3) points visible at frame t."""
        return self.points[t, self.visible[t]]

    # --- save / load ----------------------------------------------------------------------------
    def save(self, path: str | Path) -> None:
        """Write ``path`` (.npz) atomically: a failed write leaves no file behind."""
        meta = {"format": FORMAT, "version": FORMAT_VERSION, "camera": self.camera.to_dict(), "fps": self.fps,
                "provenance": self.provenance}
        arrays = {"points": self.points, "visible": self.visible, "tracks_2d": self.tracks_2d,
                  "track_visible": self.track_visible, "query_px": self.query_px, "mask": self.mask,
                  "movable": self.movable, "meta": np.array(json.dumps(meta, default=_json_default))}
        if self.thumb is not None:
            arrays["thumb"] = self.thumb
        if self.thumb_2d is not None:
            arrays["thumb_2d"] = self.thumb_2d
        with atomic_path(path, suffix=".npz") as tmp:
            np.savez_compressed(tmp, **arrays)

    @classmethod
    def load(cls, path: str | Path) -> "ObjectFlow":
        """Reads a flow written by `save`. FileNotFoundError when there is no file; ValueError naming the
        file and the problem for anything wrong in it (not an .npz, corrupt, wrong version, types, shapes)."""
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"flow file not found: {path}")
        z = read_npz(path, "a d2f flow file (.npz)")
        if "meta" not in z:
            raise ValueError(f"{path} is not a d2f flow file: no 'meta' entry")
        meta = json_object(z["meta"], path, "flow")
        if meta.get("format") != FORMAT:
            raise ValueError(f"{path} is not a d2f flow file: format {meta.get('format')!r}")
        if meta.get("version") != FORMAT_VERSION:
            raise ValueError(f"{path} has flow format version {meta.get('version')!r}, this d2f reads version {FORMAT_VERSION}")
        need = ["points", "visible", "tracks_2d", "track_visible", "query_px", "mask", "movable"]
        missing = [k for k in need + ["camera", "fps"] if k not in (meta if k in ("camera", "fps") else z)]
        if missing:
            raise ValueError(f"{path} lacks {', '.join(missing)}")
        fps = meta["fps"]
        if isinstance(fps, bool) or not isinstance(fps, (int, float)):
            raise ValueError(f"{path}: expected fps as a number, got {fps!r}")
        try:
            return cls(**{k: z[k] for k in need}, camera=Camera.from_dict(meta["camera"]), fps=float(fps),
                       thumb=z.get("thumb"), thumb_2d=z.get("thumb_2d"), provenance=meta.get("provenance", {}))
        except ValueError as e:
            raise ValueError(f"{path}: {e}") from None


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"cannot store {type(o).__name__} in flow provenance")
