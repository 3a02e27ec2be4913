"""``d2f flow``: video + RGB-D + camera + object → ObjectFlow (.npz), an overlay video and a 3D plot
(`d2f.flow.inputs`, `d2f.flow.pipeline`, `d2f.flow.health`, `d2f.flow.viz`)."""

from __future__ import annotations

import argparse

from d2f.cli import check_in_file, check_out_file, count, finite, positive, seed


def register(sub: argparse._SubParsersAction) -> None:
    from d2f.flow.track import DEFAULT_TRACKER, TRACKERS

    p = sub.add_parser("flow", help="extract the 3D object flow of a video (paper Sec. III-B)",
                       description="Localise the object on I0, sample query points, track them through the video, "
                                   "lift them to 3D in the robot frame and filter them; writes an ObjectFlow .npz, "
                                   "an overlay video of the 2D tracks and a PNG plot of the 3D flow.")
    p.add_argument("--video", required=True, help="video file (.mp4, …), folder of frames or .npy (T×H×W×3 uint8 RGB)")
    p.add_argument("--rgb", help="I0 image (default: the video's first frame)")
    p.add_argument("--depth", required=True, help="D0: .npy [m] (float) or 16-bit PNG [mm]; 0 = invalid")
    p.add_argument("--camera", required=True, help='camera JSON {"width","height","K","T_robot_cam"} (OpenCV, camera-to-robot)')
    p.add_argument("--object", default="", help="the object's name (the detector's prompt)")
    p.add_argument("--instruction", default="", help="the task instruction ℓ (recorded in provenance)")
    # without --mask, --box or --points: Grounding DINO + SAM 2 from --models-dir, prompted with --object
    loc = p.add_mutually_exclusive_group()
    loc.add_argument("--mask", help="object mask image or .npy (nonzero = object)")
    loc.add_argument("--box", type=finite, nargs=4, metavar=("X0", "Y0", "X1", "Y1"), help="object box [px], refined with GrabCut")
    loc.add_argument("--points", type=finite, nargs="+", metavar="UV", help="positive point prompts u v [u v …] [px], refined with GrabCut")
    p.add_argument("--tracker", choices=list(TRACKERS), default=DEFAULT_TRACKER,
                   help="motion: the real-video tracker (default); lk: Lucas-Kanade; dis: chained DIS; "
                        "cotracker3[-online]: from --models-dir")
    p.add_argument("--depth-video", help="per-frame depth .npy (T×H×W) [m]; without it: --depth-model, else rigid mode")
    p.add_argument("--align-depth", action="store_true", help="the depth video is relative: align it to D0 (scale and shift)")
    p.add_argument("--depth-model", choices=["none", "depth-anything-v2"], default="none")
    p.add_argument("--models-dir", help="folder of local model weights (default $D2F_MODELS_DIR); see d2f.flow.models")
    p.add_argument("--hand", action="store_true", help="also track the thumb tip (mediapipe)")
    p.add_argument("-n", "--num-points", type=count(1, 100_000), help="query points (default min(ceil(1%% of the mask), 1024))")
    p.add_argument("--seed", type=seed, default=0)
    p.add_argument("--fps", type=positive, help="frame rate (default: the video's, else 10)")
    p.add_argument("--movable-only", action="store_true", help="keep only tracks moving ≥ 1 px/frame (paper appendix)")
    p.add_argument("--part-masks", help="per-frame part masks .npy (T×H×W bool): a point outside its frame's mask is invalid "
                                        "there (paper appendix)")
    p.add_argument("--parts", help="rigid mode: a part label image on I0 (.npy H×W int or PNG); one PnP pose per part")
    p.add_argument("--smooth", type=count(1, 1000), default=1, help="temporal smoothing window [frames] (1: none)")
    p.add_argument("--out", required=True, help="output ObjectFlow .npz (its health verdict: <out>.health.json)")
    p.add_argument("--deformable", action="store_true", help="the object deforms: the health check does not test rigidity")
    p.add_argument("--no-overlay", action="store_true", help="skip the overlay video and the 3D plot")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from d2f.flow.inputs import make_inputs
    from d2f.flow.pipeline import FlowOptions, extract_flow, make_stages

    out = check_out_file(args.out, suffixes=(".npz",))
    if args.points and len(args.points) % 2:
        raise ValueError(f"expected --points as pairs u v, got {len(args.points)} numbers")
    points = [args.points[i:i + 2] for i in range(0, len(args.points), 2)] if args.points else None
    for name in ("part_masks", "parts", "mask", "depth_video", "rgb"):
        if getattr(args, name):
            check_in_file(getattr(args, name), "--" + name.replace("_", "-"))
    inputs = make_inputs(args.video, args.rgb, args.depth, args.camera, fps=args.fps, instruction=args.instruction,
                         object_name=args.object, depth_video=args.depth_video)
    stages = make_stages(inputs, mask=args.mask or None, box=args.box or None, points=points, tracker=args.tracker,
                         models_dir=args.models_dir, depth_model=args.depth_model, align_depth=args.align_depth,
                         hand=args.hand, part_masks=args.part_masks or None, parts=args.parts or None)
    opts = FlowOptions(n=args.num_points, seed=args.seed, movable_only=args.movable_only, smooth_window=args.smooth)
    flow = extract_flow(inputs, stages, opts, progress=not args.quiet)
    from d2f.flow.health import assess, joint_axis_check, tracker_evidence

    health = assess(inputs.frames, flow.tracks_2d, flow.track_visible, flow.mask, deformable=args.deformable,
                    **tracker_evidence(stages.tracker))
    health.checks["joint_axis"] = joint_axis_check(flow, args.deformable)  # as d2f run's flow stage judges it
    flow.provenance["health"] = health.to_dict()
    flow.save(out)
    health.save(out.with_name(out.stem + ".health.json"))
    print(f"health: {'usable' if health.usable else 'UNUSABLE — ' + '; '.join(health.reasons())} → "
          f"{out.with_name(out.stem + '.health.json')}")
    T, n = flow.points.shape[:2]
    print(f"flow: {T} frames × {n} points, {100 * flow.visible.mean():.1f}% visible, "
          f"{int(flow.movable.sum())} movable → {out}")
    times = flow.provenance.get("timings_s", {})
    print("  stages [s]: " + ", ".join(f"{k} {v:.2f}" for k, v in times.items()))
    if not args.no_overlay:
        from d2f.flow.viz import plot_flow_3d, write_overlay

        video = out.with_name(out.stem + "_tracks.mp4")
        png = out.with_name(out.stem + "_3d.png")
        write_overlay(video, inputs.frames, flow)
        plot_flow_3d(png, flow)
        print(f"  overlay → {video}, 3D plot → {png}")
    return 0
