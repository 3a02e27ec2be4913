"""A scene's camera view written to a folder as files (``d2f scene render``): rgb.png, depth.npy,
depth_mm.png, seg.png and camera.json (intrinsics, the camera-to-robot pose, the segmentation labels).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

__all__ = ["save_view"]


def save_view(scene, out, *, seed: int = 0, camera: str | None = None) -> dict:
    """Renders ``camera`` (default: the scene's first) of ``scene`` (a shipped scene's name or a YAML file)
    built with ``seed`` and writes rgb.png, depth.npy (float32 [m], 0 = no hit), depth_mm.png (uint16
    [mm]), seg.png (uint16 segmentation ids) and camera.json into the folder ``out`` (created), each
    atomically. Returns camera.json's content. ValueError for a scene without cameras or an unknown
    camera, before anything is written."""
    import d2f.sim
    from d2f._atomic import atomic_path, write_text_atomic
    from d2f.sim._png import write_png

    out = Path(out)
    world = d2f.sim.World.from_scene(scene, seed=seed)
    if not world.cameras:
        raise ValueError(f"scene {scene!r} has no cameras")
    cam = world.camera(camera) if camera else world.cameras[0]
    view = world.render(cam)
    out.mkdir(parents=True, exist_ok=True)
    write_png(out / "rgb.png", view.rgb)
    depth = np.asarray(view.depth, dtype=np.float32)
    with atomic_path(out / "depth.npy") as tmp:
        np.save(tmp, depth)
    write_png(out / "depth_mm.png", np.clip(np.round(depth * 1000.0), 0, 65535).astype(np.uint16))
    write_png(out / "seg.png", np.asarray(view.seg).astype(np.uint16))
    meta = {
        "width": cam.width,
        "height": cam.height,
        "K": np.asarray(cam.K).tolist(),
        "T_robot_cam": np.asarray(cam.T_robot_cam).tolist(),
        "camera": cam.name,
        "scene": world.scene_name,
        "seed": seed,
        "depth": "depth.npy: float32 metres, 0 = no hit; depth_mm.png: uint16 millimetres (scale 0.001 m per unit)",
        "segmentation": {str(i): label for i, label in enumerate(world.segmentation_labels)},
    }
    write_text_atomic(out / "camera.json", json.dumps(meta, indent=2))
    return meta
