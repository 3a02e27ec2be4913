"""Where learned backends find their weights — never on the network (docs/design.rst: no code downloads).

The models folder is ``--models-dir`` or ``$D2F_MODELS_DIR``, laid out as:

    <models>/grounding-dino/      config.json, model.safetensors, tokenizer files   (e.g. IDEA-Research/grounding-dino-tiny)
    <models>/sam2/                config.json, model.safetensors                    (e.g. facebook/sam2.1-hiera-small, transformers format)
    <models>/depth-anything-v2/   config.json, model.safetensors                    (e.g. depth-anything/Depth-Anything-V2-Small-hf)
    <models>/co-tracker/          a clone of github.com/facebookresearch/co-tracker (hubconf.py)
    <models>/cotracker3/          scaled_offline.pth and/or scaled_online.pth        (facebook/cotracker3)

and the video models of `d2f.video.diffusion` (``d2f run --video-generator wan|cogvideox|ltx``), each a
diffusers-format pipeline folder (``model_index.json`` and its component folders, as
``hf download <repo> --local-dir <models>/<name>`` leaves it):

    <models>/wan2.1-i2v-14b/      Wan-AI/Wan2.1-I2V-14B-480P-Diffusers    (WanImageToVideoPipeline)
    <models>/wan2.1-flf2v-14b/    Wan-AI/Wan2.1-FLF2V-14B-720P-diffusers  (WanImageToVideoPipeline, first + last frame)
    <models>/wan2.2-ti2v-5b/      Wan-AI/Wan2.2-TI2V-5B-Diffusers          (WanImageToVideoPipeline)
    <models>/cogvideox-5b-i2v/    THUDM/CogVideoX-5b-I2V                   (CogVideoXImageToVideoPipeline)
    <models>/ltx-video/           Lightricks/LTX-Video                     (LTXImageToVideoPipeline)

A missing folder or file raises :class:`MissingModelError` naming what to put where.
"""

from __future__ import annotations

import os
from pathlib import Path

ENV = "D2F_MODELS_DIR"

LAYOUT = {
    "grounding-dino": "config.json, model.safetensors and the tokenizer files of a Grounding DINO checkpoint in transformers format "
                      "(e.g. IDEA-Research/grounding-dino-tiny)",
    "sam2": "config.json and model.safetensors of a SAM 2 checkpoint in transformers format (e.g. facebook/sam2.1-hiera-small)",
    "depth-anything-v2": "config.json and model.safetensors of Depth Anything V2 in transformers format "
                         "(e.g. depth-anything/Depth-Anything-V2-Small-hf)",
    "co-tracker": "a clone of the facebookresearch/co-tracker repository (with hubconf.py)",
    "cotracker3": "scaled_offline.pth / scaled_online.pth from the facebook/cotracker3 model page",
}
# the video generators' folders: name -> (the Hugging Face repository in diffusers format, its pipeline class)
VIDEO_LAYOUT = {
    "wan2.1-i2v-14b": ("Wan-AI/Wan2.1-I2V-14B-480P-Diffusers", "WanImageToVideoPipeline"),
    "wan2.1-flf2v-14b": ("Wan-AI/Wan2.1-FLF2V-14B-720P-diffusers", "WanImageToVideoPipeline"),
    "wan2.2-ti2v-5b": ("Wan-AI/Wan2.2-TI2V-5B-Diffusers", "WanImageToVideoPipeline"),
    "cogvideox-5b-i2v": ("THUDM/CogVideoX-5b-I2V", "CogVideoXImageToVideoPipeline"),
    "ltx-video": ("Lightricks/LTX-Video", "LTXImageToVideoPipeline"),
}


class MissingModelError(FileNotFoundError):
    """A learned backend's weights are not where they must be."""


def models_dir(path: str | Path | None = None, for_model: str | None = None) -> Path:
    """The models folder: ``path``, else ``$D2F_MODELS_DIR``; a clear error when neither is set (naming
    the layout of ``for_model`` only, when given: a `VIDEO_LAYOUT` name)."""
    p = path if path is not None else os.environ.get(ENV)
    if not p:
        if for_model is not None:
            raise MissingModelError(f"no models folder: pass --models-dir or set {ENV} to a folder holding "
                                    f"{video_layout(for_model)}")
        raise MissingModelError(f"no models folder: pass --models-dir or set {ENV} to a folder laid out as "
                                + "; ".join(f"<models>/{k}/: {v}" for k, v in LAYOUT.items()))
    return Path(p)


def video_layout(name: str) -> str:
    """One line: what ``<models>/<name>/`` must hold for the video model ``name`` (a `VIDEO_LAYOUT` key)."""
    repo, pipeline = VIDEO_LAYOUT[name]
    return (f"{name}/ with the diffusers-format {pipeline} of {repo} (model_index.json and its component folders: "
            f"hf download {repo} --local-dir <models>/{name})")


def require_video_model(name: str, path: str | Path | None = None) -> Path:
    """``<models>/<name>`` when it holds a diffusers pipeline (``model_index.json``) of the expected class;
    otherwise a MissingModelError (one line, this model's layout only)."""
    import json

    if name not in VIDEO_LAYOUT:
        raise ValueError(f"unknown video model {name!r}; expected one of {', '.join(VIDEO_LAYOUT)}")
    p = models_dir(path, for_model=name) / name
    index = p / "model_index.json"
    if not index.is_file():
        what = "folder missing" if not p.is_dir() else "no model_index.json in it"
        raise MissingModelError(f"{name} weights not found at {p} ({what}): expected <models>/{video_layout(name)}. "
                                "Nothing is downloaded.")
    try:
        cls = json.loads(index.read_text()).get("_class_name")
    except (ValueError, OSError) as e:
        raise MissingModelError(f"{index}: not a readable diffusers model_index.json ({e})") from None
    want = VIDEO_LAYOUT[name][1]
    if cls != want:
        raise MissingModelError(f"{index} is a {cls} pipeline, expected {want}: <models>/{video_layout(name)}")
    return p


def model_path(name: str, path: str | Path | None = None) -> Path:
    """``<models>/<name>`` (name one of ``LAYOUT``)."""
    if name not in LAYOUT:
        raise ValueError(f"unknown model {name!r}; expected one of {', '.join(LAYOUT)}")
    return models_dir(path) / name


def require_model_dir(path: str | Path, what: str, hint: str) -> Path:
    """``path`` when it is a folder with ``config.json`` and weights; otherwise a MissingModelError."""
    p = Path(path)
    weights = ["model.safetensors", "pytorch_model.bin", "model.safetensors.index.json"]
    if not p.is_dir() or not (p / "config.json").is_file() or not any((p / w).is_file() for w in weights):
        have = sorted(x.name for x in p.iterdir()) if p.is_dir() else None
        raise MissingModelError(f"{what} weights not found in {p} ({'folder missing' if have is None else f'it holds {have}'}): "
                                f"put {hint} there (config.json + model.safetensors), or point --models-dir / {ENV} at the "
                                "folder that holds it. Nothing is downloaded.")
    return p


def require_file(path: str | Path, what: str, must_contain: str | None = None) -> Path:
    """``path`` when it exists (and, for a folder, holds ``must_contain``); otherwise a MissingModelError."""
    p = Path(path)
    ok = p.is_dir() and (p / must_contain).is_file() if must_contain else p.is_file()
    if not ok:
        raise MissingModelError(f"{what} not found at {p}: put it there, or point --models-dir / {ENV} at the folder "
                                "that holds it. Nothing is downloaded.")
    return p
