"""d2f.video — video generators behind one interface (paper Sec. III-B "Video Generation").

A generator takes the instruction, the initial RGB image I0 (and, for Push-T, an optional goal image)
and returns the frames of the task being done. Backends: ``file`` (a user's video); the offline
``sim`` dreamer lives with the tasks, as it performs them in simulation. The paper's prompt template
and per-task prompts are built in for generators that take text.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

__all__ = ["PROMPT_TEMPLATE", "TASK_PROMPTS", "FileGenerator", "Video", "VideoGenerator", "prompt_for"]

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
    "sweep_pasta": "The brush with a green handle moves left to right to push the pasta into the compost bin",
    "recycle_can": "The can is grabbed and dropped into the recycling bin",
}
_FULL_PROMPTS = {
    "push_t": "The T-shaped block slides and rotates smoothly to the center of the wooden platform.",
    "open_door": "The door opens all the way by itself to the right. The camera holds a still pose, not zooming in or out.",
}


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
        self.frames = f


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
