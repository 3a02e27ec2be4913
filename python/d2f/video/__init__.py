"""d2f.video — video generators behind one interface (paper Sec. III-B "Video Generation").

A generator takes the instruction, the initial RGB image I0 (and, for Push-T, an optional goal image)
and returns the frames of the task being done. Backends: ``file`` (a user's video); the offline
``sim`` dreamer lives with the tasks, as it performs them in simulation; image-to-video diffusion
models from local weights (Wan, CogVideoX, LTX-Video through Hugging Face ``diffusers``, the optional
extra ``d2f[video]``) in `d2f.video.diffusion`. The paper's prompt template and per-task prompts are
built in for generators that take text, and the negative prompt the paper gave Kling 2.1.

A model generates at its own resolution; its frames come back showing a central crop of I0 with the
model's aspect, pixel for pixel at I0's scale (``Video.crop``, the box in I0), so that the flow reads
D0 and K of the same pixels: `crop_K` / `d2f.observation.Observation.cropped` adjust the camera.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

__all__ = ["NEGATIVE_PROMPT", "PROMPT_TEMPLATE", "TASK_PROMPTS", "FileGenerator", "Video", "VideoGenerator", "crop_K",
           "model_crop", "prompt_for"]

# Paper appendix "Video Generation Prompts": the template, and <TASK> per task. "by one hand" lets the
# hand pick the grasp; "the camera holds a still pose" keeps the depth pipeline's still-camera
# assumption. Push-T and Open Door use their own full prompts.
PROMPT_TEMPLATE = "{task} by one hand. The camera holds a still pose, not zooming in or out."
TASK_PROMPTS = {
    "bread_in_bowl": "The bread is grabbed and placed into the green bowl",
    "open_oven": "The toaster oven is opened",
    "cover_bowl": ("The scarf is lifted by a corner and directly dragged over the blue bowl in one smooth motion "
                   "without flinging the cloth or any dynamic / fast motions"),
    "pull_out_chair": "The chair is pulled out straight from under the table to the right by grabbing the middle",
    "open_drawer": "The partially opened drawer is opened all the way out",
    # issue 28's side-hinged cupboard door, in the template's words for the oven (not a paper task)
    "open_cabinet": "The cabinet door is swung open by its handle",
    "sweep_pasta": "The brush with a green handle moves left to right to push the pasta into the compost bin",
    "recycle_can": "The can is grabbed and dropped into the recycling bin",
}
_FULL_PROMPTS = {
    "push_t": "The T-shaped block slides and rotates smoothly to the center of the wooden platform.",
    "open_door": "The door opens all the way by itself to the right. The camera holds a still pose, not zooming in or out.",
}


# Paper appendix "Video Generation Prompts": "For Kling 2.1, a relevance value of 0.7 and a negative
# prompt of 'fast motion, morphing, camera motion' are added." Given to every model that takes one.
NEGATIVE_PROMPT = "fast motion, morphing, camera motion"


def prompt_for(task: str) -> str:
    """The paper's prompt for a task name (``bread_in_bowl``, ``open_oven``, ``push_t``, ...)."""
    if task in _FULL_PROMPTS:
        return _FULL_PROMPTS[task]
    if task in TASK_PROMPTS:
        return PROMPT_TEMPLATE.format(task=TASK_PROMPTS[task])
    known = sorted(set(TASK_PROMPTS) | set(_FULL_PROMPTS))
    raise ValueError(f"no prompt for task {task!r}; known tasks: {', '.join(known)}")


@dataclass
class Video:
    """Frames (T, H, W, 3) uint8 RGB at ``fps``, with where they came from."""

    frames: np.ndarray
    fps: float
    prompt: str = ""
    provenance: dict[str, Any] = field(default_factory=dict)
    thumb: np.ndarray | None = None  # (T, 3) [m] robot frame, NaN where unknown — reported by the sim dreamer
    crop: tuple | None = None  # (x0, y0, x1, y1) [px]: the box of I0 the frames show at I0's scale; None: all of I0

    def __post_init__(self) -> None:
        f = np.asarray(self.frames)
        if f.ndim != 4 or f.shape[-1] != 3 or f.dtype != np.uint8:
            raise ValueError(f"expected frames (T, H, W, 3) uint8 RGB, got {f.shape} {f.dtype}")
        if f.shape[0] < 2:
            raise ValueError(f"a video needs at least 2 frames, got {f.shape[0]}")
        if not (np.isfinite(self.fps) and self.fps > 0):
            raise ValueError(f"fps must be > 0, got {self.fps}")
        if self.thumb is not None and np.asarray(self.thumb).shape != (f.shape[0], 3):
            raise ValueError(f"expected thumb of shape ({f.shape[0]}, 3), got {np.asarray(self.thumb).shape}")
        if self.crop is not None:
            box = tuple(int(v) for v in self.crop)
            if len(box) != 4 or (box[2] - box[0], box[3] - box[1]) != (f.shape[2], f.shape[1]) or min(box) < 0:
                raise ValueError(f"expected crop (x0, y0, x1, y1) the frames' size {f.shape[2]}x{f.shape[1]}, got {self.crop}")
            self.crop = box
        self.frames = f


def model_crop(width: int, height: int, max_area: int, multiple: int, fixed: tuple | None = None) -> tuple:
    """A model's frame size for a ``width`` × ``height`` camera, and the central box of the camera's image
    with that aspect: ``((w, h), (x0, y0, x1, y1))``. (w, h) are multiples of ``multiple`` [px] of the aspect
    nearest the camera's with w·h <= ``max_area`` (the rule of diffusers' Wan image-to-video example),
    or ``fixed`` (w, h) for a model trained at one size only (CogVideoX-5B-I2V: 720 × 480)."""
    if width < 2 or height < 2 or max_area < multiple * multiple or multiple < 1:
        raise ValueError(f"expected a camera of at least 2x2 px and max_area >= multiple^2, got {width}x{height}, "
                         f"max_area {max_area}, multiple {multiple}")
    if fixed is not None:
        w, h = int(fixed[0]), int(fixed[1])
    else:
        aspect = height / width
        h = max(multiple, int(round(np.sqrt(max_area * aspect))) // multiple * multiple)
        w = max(multiple, int(round(np.sqrt(max_area / aspect))) // multiple * multiple)
        while w * h > max_area and (w > multiple or h > multiple):  # rounding may overshoot the area by a step
            if w / h > width / height and w > multiple:
                w -= multiple
            else:
                h -= multiple
    # the largest central box of the image with the aspect w / h
    if width * h > height * w:   # the camera is wider: keep its height
        ch, cw = height, min(width, int(round(height * w / h)))
    else:
        cw, ch = width, min(height, int(round(width * h / w)))
    x0, y0 = (width - cw) // 2, (height - ch) // 2
    return (w, h), (x0, y0, x0 + cw, y0 + ch)


def crop_K(K, crop) -> np.ndarray:
    """The intrinsics of the box ``crop`` (x0, y0, x1, y1) of an image with intrinsics ``K`` (3×3): the
    principal point moves by (x0, y0); the focal lengths stay (the frames are at the image's scale)."""
    K2 = np.array(K, dtype=np.float64, copy=True)
    if K2.shape != (3, 3):
        raise ValueError(f"expected K of shape (3, 3), got {K2.shape}")
    K2[0, 2] -= float(crop[0])
    K2[1, 2] -= float(crop[1])
    return K2


class VideoGenerator(Protocol):
    """instruction + I0 (+ goal image) → the task being done, as a `Video`."""

    name: str

    def generate(self, instruction: str, rgb0: np.ndarray, goal: np.ndarray | None = None) -> Video: ...


class FileGenerator:
    """A user's video (mp4, a folder of frames, or an array), read as RGB; the instruction is recorded."""

    name = "file"

    def __init__(self, source: str | Path | np.ndarray, fps: float | None = None):
        self.source = source
        self.fps = fps

    def generate(self, instruction: str, rgb0: np.ndarray, goal: np.ndarray | None = None) -> Video:
        from d2f.flow.inputs import read_video

        frames, fps = read_video(self.source)
        fps = self.fps or fps or 10.0
        h, w = np.asarray(rgb0).shape[:2]
        return Video(frames=frames, fps=float(fps), prompt=instruction,
                     provenance={"generator": "file", "source": str(self.source) if not isinstance(self.source, np.ndarray)
                                 else "array", "initial_image_size": [int(w), int(h)]})
