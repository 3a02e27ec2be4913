"""``d2f scene``: list the shipped scenes, render a scene's cameras to files (`d2f.sim.views`), displace a
scene (`d2f.sim.displace`)."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from d2f.cli import check_out_dir, check_out_file, finite, seed


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("scene", help="simulation scenes: list them, render a camera view to files")
    ssub = p.add_subparsers(dest="scene_command", metavar="ACTION")
    ssub.required = True
    ls = ssub.add_parser("list", help="list the scenes shipped with d2f")
    ls.set_defaults(func=run_list)
    r = ssub.add_parser("render", help="render RGB, depth and segmentation of a scene's camera")
    r.add_argument("scene", help="a shipped scene's name (d2f scene list) or a YAML file")
    r.add_argument("--seed", type=seed, default=0, help="seed of the scene's randomisation")
    r.add_argument("--camera", help="camera name; default: the scene's first camera")
    r.add_argument("--out", required=True, type=Path, help="output folder (created)")
    r.set_defaults(func=run_render)
    d = ssub.add_parser("displace", help="the scene with everything (the robot's base too) moved by a translation and a yaw",
                        description="Writes a scene whose world frame differs from the robot's base frame while the task stays "
                                    "the same relative to the robot (the shipped scenes/frames/*_displaced.yaml are made so).")
    d.add_argument("scene", help="a shipped scene's name or a YAML file (not Push-T)")
    d.add_argument("--xyz", type=finite, nargs=3, default=None, help="translation [m] (default: the shipped 0.3 -0.2 0.1)")
    d.add_argument("--yaw-deg", type=finite, default=None, help="rotation about z [deg] (default: the shipped 30)")
    d.add_argument("--out", required=True, type=Path, help="the YAML file to write")
    d.set_defaults(func=run_displace)


def run_list(args: argparse.Namespace) -> int:
    import d2f.sim

    for name in d2f.sim.available_scenes():
        print(name)
    return 0


def run_render(args: argparse.Namespace) -> int:
    from d2f.sim.views import save_view

    out: Path = check_out_dir(args.out)
    meta = save_view(args.scene, out, seed=args.seed, camera=args.camera)
    print(f"wrote {out}/rgb.png, depth.npy, depth_mm.png, seg.png, camera.json ({meta['camera']}, "
          f"{meta['width']}x{meta['height']})")
    return 0


def run_displace(args: argparse.Namespace) -> int:
    from d2f._atomic import write_text_atomic
    from d2f.sim.displace import DISPLACEMENT, displaced_scene, dump

    check_out_file(args.out, suffixes=(".yaml", ".yml", ".json"))
    xyz = DISPLACEMENT["xyz"] if args.xyz is None else args.xyz
    yaw = DISPLACEMENT["yaw"] if args.yaw_deg is None else float(np.radians(args.yaw_deg))
    write_text_atomic(args.out, dump(displaced_scene(args.scene, xyz, yaw), args.scene))
    print(f"wrote {args.out}")
    return 0
