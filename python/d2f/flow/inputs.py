"""Stage 1, inputs: the video, the initial RGB-D observation and the camera, read and checked.

Images are H×W×3 uint8 RGB (BGR never leaves this file); depth is H×W float32 metres with 0 = invalid.
A video may be an ``.mp4`` (or any container PyAV reads), a folder of frames (sorted by name), an
``.npy`` array (T×H×W×3 uint8) or an array. A video whose size differs from I0 is resized to I0's size;
a camera calibrated at another resolution is scaled to I0's size (paper Sec. III-A: one projection Π).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from d2f.flow.camera import Camera

_IMAGE_EXT = {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp"}


@dataclass
class FlowInputs:
    """Everything the front end needs, checked and in the house conventions.

    ``frames`` (T×H×W×3 uint8 RGB), ``rgb0`` (H×W×3 uint8 RGB), ``depth0`` (H×W float32 [m], 0 = invalid),
    ``camera`` for H×W, ``fps`` [Hz], an optional ``depth_video`` (T×H×W float32 [m], 0 = invalid),
    the instruction ℓ and the object's name (the localiser's text prompt).
    """

    frames: np.ndarray
    rgb0: np.ndarray
    depth0: np.ndarray
    camera: Camera
    fps: float = 10.0
    instruction: str = ""
    object_name: str = ""
    depth_video: np.ndarray | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def size(self) -> tuple[int, int]:
        """(H, W) of every image here."""
        return self.rgb0.shape[:2]


# --- readers ----------------------------------------------------------------------------------------
def read_image(path: str | Path) -> np.ndarray:
    """An image file → H×W×3 uint8 RGB."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"image not found: {path}")
    bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if bgr is None:
        raise ValueError(f"cannot decode image {path}: not an image file or corrupt")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def read_depth(path: str | Path, scale: float | None = None) -> np.ndarray:
    """A depth file → H×W float32 [m], 0 = invalid.

    ``.npy`` holds metres (float) or millimetres (uint16); a 16-bit PNG holds millimetres unless
    ``scale`` (metres per unit) says otherwise. NaN, inf and negative values become 0 (invalid).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"depth file not found: {path}")
    if path.suffix == ".npy":
        d = np.load(path, allow_pickle=False)
    elif path.suffix == ".npz":
        with np.load(path, allow_pickle=False) as z:
            d = z["depth"] if "depth" in z else z[z.files[0]]
    else:
        d = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if d is None:
            raise ValueError(f"cannot decode depth image {path}")
    if d.ndim == 3 and d.shape[-1] == 1:
        d = d[..., 0]
    if d.ndim != 2:
        raise ValueError(f"expected depth as an H×W array, got shape {d.shape} from {path}")
    if scale is None:
        scale = 1e-3 if np.issubdtype(d.dtype, np.integer) else 1.0
    return clean_depth(d.astype(np.float64) * scale)


def clean_depth(d: np.ndarray) -> np.ndarray:
    """float32 copy with NaN, inf and values ≤ 0 set to 0 (invalid)."""
    d = np.array(d, dtype=np.float32)
    d[~np.isfinite(d) | (d <= 0)] = 0.0
    return d


def read_video(source) -> tuple[np.ndarray, float | None]:
    """A video (file, folder of frames, ``.npy`` or array) → (T×H×W×3 uint8 RGB, fps or None)."""
    if isinstance(source, np.ndarray):
        return _check_frames(source, "video array"), None
    path = Path(source)
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix.lower() in _IMAGE_EXT)
        if not files:
            raise ValueError(f"video folder {path} holds no image files ({', '.join(sorted(_IMAGE_EXT))})")
        frames = [read_image(p) for p in files]
        if len({f.shape for f in frames}) != 1:
            raise ValueError(f"frames in {path} differ in size: {sorted({f.shape for f in frames})}")
        return np.stack(frames), None
    if not path.is_file():
        raise FileNotFoundError(f"video not found: {path}")
    if path.suffix == ".npy":
        return _check_frames(np.load(path, allow_pickle=False), str(path)), None
    return _read_container(path)


def _read_container(path: Path) -> tuple[np.ndarray, float | None]:
    import av

    frames = []
    fps = None
    try:
        with av.open(str(path)) as box:
            if not box.streams.video:
                raise ValueError(f"{path} has no video stream")
            stream = box.streams.video[0]
            if stream.average_rate:
                fps = float(stream.average_rate)
            for frame in box.decode(stream):
                frames.append(frame.to_ndarray(format="rgb24"))
    except av.error.FFmpegError as e:
        raise ValueError(f"cannot decode video {path}: corrupt or not a video ({e})") from e
    if not frames:
        raise ValueError(f"cannot decode video {path}: no frames decoded (corrupt or empty file)")
    return np.stack(frames), fps


def _check_frames(a: np.ndarray, what: str) -> np.ndarray:
    a = np.asarray(a)
    if a.ndim != 4 or a.shape[-1] != 3:
        raise ValueError(f"expected {what} as T×H×W×3 RGB frames, got shape {a.shape}")
    if a.dtype != np.uint8:
        raise ValueError(f"expected {what} as uint8 (0–255), got {a.dtype}")
    return a


def write_video(path: str | Path, frames: np.ndarray, fps: float = 10.0) -> None:
    """T×H×W×3 uint8 RGB → an H.264 (or MPEG-4) file, written atomically."""
    frames = _check_frames(frames, "frames")
    with VideoWriter(path, fps) as w:
        for f in frames:
            w.write(f)


class VideoWriter:
    """Frames to an H.264 (or MPEG-4) file one at a time, in constant memory, written atomically (the
    file appears complete on success, nothing on error): ``with VideoWriter(path, fps) as w:
    w.write(rgb)``. Every frame H×W×3 uint8 RGB of the first frame's size (odd sizes lose their last
    row/column, as the codec needs); ValueError otherwise, or when no frame was written."""

    def __init__(self, path: str | Path, fps: float = 10.0):
        if not np.isfinite(fps) or fps <= 0:
            raise ValueError(f"expected fps > 0, got {fps}")
        self.path, self.fps = Path(path), float(fps)
        self.count = 0
        self._box = self._stream = None

    def __enter__(self) -> "VideoWriter":
        import contextlib

        from d2f._atomic import atomic_path

        self._stack = contextlib.ExitStack()
        self._tmp = self._stack.enter_context(atomic_path(self.path))
        return self

    def write(self, frame: np.ndarray) -> None:
        import av

        f = np.asarray(frame)
        if f.ndim != 3 or f.shape[2] != 3 or f.dtype != np.uint8:
            raise ValueError(f"expected a frame H×W×3 uint8 RGB, got shape {f.shape} and dtype {f.dtype}")
        if self._box is None:
            self._box = av.open(str(self._tmp), mode="w", format="mp4")
            try:
                self._stream = self._box.add_stream("libx264", rate=int(round(self.fps)))
            except Exception:  # noqa: BLE001 - codec availability differs between builds
                self._stream = self._box.add_stream("mpeg4", rate=int(round(self.fps)))
            h, w = f.shape[:2]
            self._stream.width, self._stream.height = w - w % 2, h - h % 2
            self._stream.pix_fmt = "yuv420p"
            self._size = f.shape[:2]
        elif f.shape[:2] != self._size:
            raise ValueError(f"expected every frame {self._size[0]}x{self._size[1]} like the first, got {f.shape[0]}x{f.shape[1]}")
        vf = _av_frame(f[: self._stream.height, : self._stream.width])
        for packet in self._stream.encode(vf):
            self._box.mux(packet)
        self.count += 1

    def __exit__(self, et, ev, tb):
        try:
            if self._box is not None:
                try:
                    if et is None:
                        for packet in self._stream.encode():
                            self._box.mux(packet)
                finally:
                    self._box.close()
            if et is None and self.count == 0:
                raise ValueError(f"no frame was written to {self.path}")
        except BaseException as e:
            if not self._stack.__exit__(type(e), e, e.__traceback__):
                raise
            return False
        return self._stack.__exit__(et, ev, tb)


def _av_frame(f: np.ndarray):
    import av

    return av.VideoFrame.from_ndarray(np.ascontiguousarray(f), format="rgb24")


# --- assembling and checking ------------------------------------------------------------------------
def make_inputs(
    video,
    rgb0,
    depth0,
    camera,
    *,
    fps: float | None = None,
    instruction: str = "",
    object_name: str = "",
    depth_video=None,
) -> FlowInputs:
    """Read (paths) or take (arrays) the inputs and check them; every mistake is a ``ValueError``.

    ``rgb0`` defaults to the video's first frame when None. ``camera`` is a :class:`Camera`, a dict or
    a JSON path.
    """
    frames, video_fps = read_video(video)
    if frames.shape[0] < 2:
        raise ValueError(f"expected a video of at least 2 frames to track motion, got {frames.shape[0]}")
    rgb0 = frames[0] if rgb0 is None else (read_image(rgb0) if isinstance(rgb0, (str, Path)) else np.asarray(rgb0))
    if rgb0.ndim != 3 or rgb0.shape[2] != 3 or rgb0.dtype != np.uint8:
        raise ValueError(f"expected I0 as H×W×3 uint8 RGB, got shape {rgb0.shape} and dtype {rgb0.dtype}")
    depth0 = read_depth(depth0) if isinstance(depth0, (str, Path)) else clean_depth(np.asarray(depth0))
    if depth0.ndim != 2:
        raise ValueError(f"expected D0 as an H×W array [m], got shape {depth0.shape}")
    h, w = rgb0.shape[:2]
    if depth0.shape != (h, w):
        raise ValueError(f"expected D0 of I0's size {h}x{w} (H×W), got {depth0.shape[0]}x{depth0.shape[1]}")
    if not np.any(depth0 > 0):
        raise ValueError("D0 has no valid pixel (all 0, NaN or negative): cannot lift the object")
    if isinstance(camera, Camera):
        cam = camera
    elif isinstance(camera, dict):
        cam = Camera.from_dict(camera)
    else:
        cam = Camera.load(camera)
    notes = []
    if (cam.width, cam.height) != (w, h):
        _same_aspect((cam.width, cam.height), (w, h), "the camera calibration", "I0")
        notes.append(f"camera scaled from {cam.width}x{cam.height} to I0's {w}x{h}")
        cam = cam.scaled(w, h)
    vh, vw = frames.shape[1:3]
    if (vw, vh) != (w, h):
        _same_aspect((vw, vh), (w, h), "the video", "I0")
        frames = np.stack([cv2.resize(f, (w, h), interpolation=cv2.INTER_AREA if vw > w else cv2.INTER_LINEAR) for f in frames])
        notes.append(f"video resized from {vw}x{vh} to I0's {w}x{h}")
    dv = None
    if depth_video is not None:
        dv = np.load(depth_video, allow_pickle=False) if isinstance(depth_video, (str, Path)) else depth_video
        dv = np.asarray(dv)
        if dv.ndim != 3 or dv.shape[0] != frames.shape[0]:
            raise ValueError(f"expected a depth video of {frames.shape[0]} frames (T×H×W) [m], got shape {dv.shape}")
        if dv.shape[1:] != (h, w):
            _same_aspect((dv.shape[2], dv.shape[1]), (w, h), "the depth video", "I0")
            dv = np.stack([cv2.resize(d.astype(np.float32), (w, h), interpolation=cv2.INTER_NEAREST) for d in dv])
        dv = clean_depth(dv)
    f = float(fps if fps is not None else (video_fps or 10.0))
    if not np.isfinite(f) or f <= 0:
        raise ValueError(f"expected a positive frame rate, got {f}")
    return FlowInputs(frames, rgb0, depth0, cam, f, instruction, object_name, dv, notes)


def _same_aspect(a: tuple[int, int], b: tuple[int, int], name_a: str, name_b: str) -> None:
    if abs(a[0] / a[1] - b[0] / b[1]) > 0.01 * b[0] / b[1]:
        raise ValueError(f"sizes do not match: {name_a} is {a[0]}x{a[1]} (W×H), {name_b} is {b[0]}x{b[1]}; "
                         "only a uniform resize is supported")
