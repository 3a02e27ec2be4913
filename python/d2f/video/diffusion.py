"""Image-to-video diffusion models from local weights (issue 18): Wan, CogVideoX and LTX-Video through
Hugging Face ``diffusers`` (the optional extra ``pip install 'd2f[video]'``).

Paper Sec. III-B: the video model takes I0 and the instruction (for Push-T also the goal image as the
last frame) and imagines the task being done. Each model here is one `ModelSpec` — its folder under the
models directory (the layout is in `d2f.flow.models`), its diffusers pipeline class and the defaults of
its model card — and :class:`DiffusionGenerator` runs it: I0 (and the goal) cut centrally to the model's
aspect and resized to its size (`d2f.video.model_crop`), the paper's prompt, the negative prompt the
paper gave Kling 2.1 (`d2f.video.NEGATIVE_PROMPT`), a seeded ``torch.Generator``; the frames come back
as uint8 RGB resized to the crop, which ``Video.crop`` names, so the caller cuts I0, D0 and K the same
way (`d2f.observation.Observation.cropped`). Seed, steps, guidance, model and sizes are in
``Video.provenance``.

torch and diffusers are imported when a model is loaded, never with ``d2f.video``. Nothing is
downloaded: a missing folder is a `d2f.flow.models.MissingModelError` naming that model's layout.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from d2f.video import NEGATIVE_PROMPT, Video, model_crop

__all__ = ["FAMILIES", "MODELS", "DiffusionGenerator", "ModelSpec", "make_generator"]


@dataclass(frozen=True)
class ModelSpec:
    """A video model's defaults (from its model card / the diffusers docs, cited in docs/guide/video-models.rst):
    ``max_area`` [px²] of its frames (``fixed``: the one (w, h) it was trained at), ``frames`` per video,
    ``fps`` of its videos, denoising ``steps``, classifier-free ``guidance``; ``last_frame``: it takes
    a last frame (Wan FLF2V), ``family``: the ``--video-generator`` name it answers to."""

    name: str
    family: str
    max_area: int
    frames: int
    fps: float
    steps: int
    guidance: float
    fixed: tuple | None = None
    last_frame: bool = False


MODELS = {
    # Wan2.1 I2V 480P: 832 x 480 (max area 480*832), 81 frames at 16 fps, guidance 5.0 (diffusers' Wan docs)
    "wan2.1-i2v-14b": ModelSpec("wan2.1-i2v-14b", "wan", 480 * 832, 81, 16.0, 50, 5.0),
    # Wan2.1 FLF2V 720P: first and last frame, 1280 x 720, 81 frames at 16 fps, guidance 5.5 (diffusers' Wan docs)
    "wan2.1-flf2v-14b": ModelSpec("wan2.1-flf2v-14b", "wan", 720 * 1280, 81, 16.0, 50, 5.5, last_frame=True),
    # Wan2.2 TI2V-5B: 1280 x 704, 121 frames at 24 fps, guidance 5.0 (Wan2.2 README / model card)
    "wan2.2-ti2v-5b": ModelSpec("wan2.2-ti2v-5b", "wan", 704 * 1280, 121, 24.0, 50, 5.0),
    # CogVideoX-5B-I2V: 720 x 480 only, 49 frames (6 s at 8 fps), 50 steps, guidance 6 (model card)
    "cogvideox-5b-i2v": ModelSpec("cogvideox-5b-i2v", "cogvideox", 480 * 720, 49, 8.0, 50, 6.0, fixed=(720, 480)),
    # LTX-Video: 704 x 512 (the pipeline's default), 161 frames at 25 fps (frame_rate), guidance 3 (diffusers' LTX docs)
    "ltx-video": ModelSpec("ltx-video", "ltx", 512 * 704, 161, 25.0, 50, 3.0),
}
# --video-generator name -> the model it loads unless --video-model says otherwise
FAMILIES = {"wan": "wan2.1-i2v-14b", "cogvideox": "cogvideox-5b-i2v", "ltx": "ltx-video"}


class DiffusionGenerator:
    """``VideoGenerator`` for a `MODELS` entry, from ``<models_dir>/<model>/`` (a diffusers pipeline folder).

    ``seed``: the torch generator's seed (the same seed, inputs and settings give the same video on one
    device); ``steps``, ``guidance``, ``frames``, ``fps``: override the model's defaults (``frames`` is
    rounded to the model's rule, 4k + 1 or 8k + 1); ``max_area`` [px²]: a smaller frame size than the
    model's (memory); ``negative_prompt``: None for `d2f.video.NEGATIVE_PROMPT`; ``device``: "cuda" when
    available, else "cpu"; ``dtype``: bfloat16 on CUDA, float32 on the CPU; ``offload``: diffusers' model
    CPU offload (less GPU memory, slower). The folder is checked at construction (one clear error line);
    the weights load on the first ``generate``."""

    def __init__(self, model: str, models_dir: str | Path | None = None, *, seed: int = 0, steps: int | None = None,
                 guidance: float | None = None, frames: int | None = None, fps: float | None = None,
                 max_area: int | None = None, negative_prompt: str | None = None, device: str | None = None,
                 dtype: str | None = None, offload: bool = False):
        from d2f.flow.models import require_video_model

        if model not in MODELS:
            raise ValueError(f"unknown video model {model!r}; expected one of {', '.join(MODELS)}")
        self.spec = MODELS[model]
        self.name = self.spec.family
        self.path = require_video_model(model, models_dir)
        self.seed = int(seed)
        self.steps = int(steps if steps is not None else self.spec.steps)
        self.guidance = float(guidance if guidance is not None else self.spec.guidance)
        self.frames = int(frames if frames is not None else self.spec.frames)
        self.fps = float(fps if fps is not None else self.spec.fps)
        self.max_area = int(max_area if max_area is not None else self.spec.max_area)
        if self.steps < 1 or self.frames < 2 or not (np.isfinite(self.guidance) and self.guidance >= 0) or self.fps <= 0:
            raise ValueError(f"expected steps >= 1, frames >= 2, guidance >= 0 and fps > 0, got {self.steps}, "
                             f"{self.frames}, {self.guidance}, {self.fps}")
        self.negative_prompt = NEGATIVE_PROMPT if negative_prompt is None else negative_prompt
        self.device, self.dtype, self.offload = device, dtype, bool(offload)
        self._pipe = None

    # --- the pipeline -------------------------------------------------------------------------------
    def _load(self):
        if self._pipe is not None:
            return self._pipe
        from d2f._extras import require

        diffusers = require("diffusers", "video", f"the {self.spec.name} video generator")
        torch = require("torch", "video", f"the {self.spec.name} video generator")
        from d2f.flow.models import VIDEO_LAYOUT

        device = self.device or ("cuda" if torch.cuda.is_available() else "cpu")
        dtype = getattr(torch, self.dtype) if self.dtype else (torch.bfloat16 if device.startswith("cuda") else torch.float32)
        cls = getattr(diffusers, VIDEO_LAYOUT[self.spec.name][1])
        pipe = cls.from_pretrained(str(self.path), dtype=dtype, local_files_only=True)
        if self.spec.family == "wan" and dtype != torch.float32:
            # diffusers' Wan docs keep the VAE and the image encoder in float32 beside a bfloat16 transformer
            for part in (pipe.vae, getattr(pipe, "image_encoder", None)):
                if part is not None:
                    part.to(torch.float32)
        if self.offload and device.startswith("cuda"):
            pipe.enable_model_cpu_offload()
        else:
            pipe.to(device)
        pipe.set_progress_bar_config(disable=True)
        self._pipe, self._device, self._torch_dtype = pipe, device, dtype
        return pipe

    def _geometry(self, pipe) -> tuple[int, int, tuple | None, int]:
        """(spatial multiple [px], temporal step, the fixed (w, h) or None, the text length) of the loaded
        pipeline, read from its components' configs."""
        tr = pipe.transformer if getattr(pipe, "transformer", None) is not None else pipe.transformer_2
        c = tr.config
        fam = self.spec.family
        if fam == "wan":
            return pipe.vae_scale_factor_spatial * c.patch_size[1], pipe.vae_scale_factor_temporal, None, 512
        if fam == "cogvideox":
            s = pipe.vae_scale_factor_spatial
            fixed = (c.sample_width * s, c.sample_height * s) if c.use_learned_positional_embeddings else None
            return s * c.patch_size, pipe.vae_scale_factor_temporal, fixed, c.max_text_seq_length
        # LTX's pipeline asks for multiples of 32 whatever its VAE compresses by
        return int(np.lcm(32, pipe.vae_spatial_compression_ratio * c.patch_size)), pipe.vae_temporal_compression_ratio, None, 128

    def generate(self, instruction: str, rgb0: np.ndarray, goal: np.ndarray | None = None) -> Video:
        """The video of ``instruction`` from I0 ``rgb0`` (H, W, 3) uint8 (and the ``goal`` image as the last
        frame, for a model that takes one). Frames (T, h, w, 3) uint8 of the central crop ``Video.crop``
        of I0 with the model's aspect, at I0's scale."""
        import cv2

        rgb0 = _rgb(rgb0, "I0")
        if goal is not None:
            goal = _rgb(goal, "the goal image")
            if goal.shape != rgb0.shape:
                raise ValueError(f"expected the goal image of I0's size {rgb0.shape[1]}x{rgb0.shape[0]}, got "
                                 f"{goal.shape[1]}x{goal.shape[0]}")
            if not self.spec.last_frame:
                takes = [m for m, s in MODELS.items() if s.last_frame]
                raise ValueError(f"{self.spec.name} takes no last frame; for a goal image use {', '.join(takes)} (Wan FLF2V)")
        if not instruction:
            raise ValueError("a video model needs the instruction as its prompt, got an empty one")
        pipe = self._load()
        import torch
        from PIL import Image

        multiple, t_step, fixed, text_len = self._geometry(pipe)
        H, W = rgb0.shape[:2]
        (w, h), box = model_crop(W, H, self.max_area, multiple, fixed)
        x0, y0, x1, y1 = box
        n = max(1, (self.frames - 1) // t_step) * t_step + 1   # 4k + 1 (Wan, CogVideoX) or 8k + 1 (LTX)
        if fixed is not None and n > pipe.transformer.config.sample_frames:  # learned positional embeddings end there
            raise ValueError(f"{self.spec.name} makes at most {pipe.transformer.config.sample_frames} frames, "
                             f"asked for {self.frames}")

        def model_image(img):
            return Image.fromarray(cv2.resize(img[y0:y1, x0:x1], (w, h), interpolation=cv2.INTER_AREA))

        kw = dict(image=model_image(rgb0), prompt=instruction, negative_prompt=self.negative_prompt, height=h, width=w,
                  num_frames=n, num_inference_steps=self.steps, guidance_scale=self.guidance,
                  generator=torch.Generator(device="cpu").manual_seed(self.seed), output_type="np",
                  max_sequence_length=text_len)
        if goal is not None:
            kw["last_image"] = model_image(goal)
        if self.spec.family == "ltx":
            kw["frame_rate"] = int(round(self.fps))
        t = time.perf_counter()
        with torch.inference_mode():
            out = pipe(**kw).frames[0]
        seconds = time.perf_counter() - t
        video = np.asarray(out, dtype=np.float32)
        if video.ndim != 4 or video.shape[-1] != 3:
            raise RuntimeError(f"{self.spec.name}: expected frames (T, h, w, 3) from the pipeline, got {video.shape}")
        video = (np.clip(video, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
        cw, ch = x1 - x0, y1 - y0
        interp = cv2.INTER_AREA if cw * ch < video.shape[1] * video.shape[2] else cv2.INTER_CUBIC
        frames = np.stack([cv2.resize(f, (cw, ch), interpolation=interp) for f in video])
        prov = {"generator": self.spec.family, "model": self.spec.name, "weights": str(self.path),
                "pipeline": type(pipe).__name__, "seed": self.seed, "steps": self.steps, "guidance": self.guidance,
                "negative_prompt": self.negative_prompt, "frames": int(frames.shape[0]), "frames_asked": self.frames,
                "fps": self.fps, "model_size": [int(video.shape[2]), int(video.shape[1])], "crop": [int(v) for v in box],
                "initial_image_size": [int(W), int(H)], "last_frame": goal is not None, "device": self._device,
                "dtype": str(self._torch_dtype).replace("torch.", ""), "seconds": round(seconds, 3),
                "crop_note": "the frames show I0's box `crop` at I0's scale: K's principal point moves by (x0, y0)"}
        return Video(frames=frames, fps=self.fps, prompt=instruction, provenance=prov, crop=tuple(box))


def make_generator(generator: str, models_dir: str | Path | None = None, *, model: str | None = None,
                   **kw) -> DiffusionGenerator:
    """The `DiffusionGenerator` of a ``--video-generator`` name (wan, cogvideox, ltx) and ``--video-model``
    (a `MODELS` key of that family; default `FAMILIES`)."""
    if generator not in FAMILIES:
        raise ValueError(f"unknown video model generator {generator!r}; expected one of {', '.join(FAMILIES)}")
    model = model or FAMILIES[generator]
    if model not in MODELS:
        raise ValueError(f"unknown video model {model!r}; expected one of {', '.join(MODELS)}")
    if MODELS[model].family != generator:
        ours = [m for m, s in MODELS.items() if s.family == generator]
        raise ValueError(f"--video-model {model} is not a {generator} model; expected one of {', '.join(ours)}")
    return DiffusionGenerator(model, models_dir, **kw)


def _rgb(img, what: str) -> np.ndarray:
    a = np.asarray(img)
    if a.ndim != 3 or a.shape[2] != 3 or a.dtype != np.uint8:
        raise ValueError(f"expected {what} as an (H, W, 3) uint8 RGB image, got shape {a.shape} dtype {a.dtype}")
    return np.ascontiguousarray(a)
