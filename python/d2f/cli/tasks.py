"""``d2f run`` and ``d2f eval``: the paper's tasks end to end on the offline default (issue 6); the work is
`d2f.tasks.run`, `d2f.tasks.eval`, `d2f.pipeline.run` (from files) and, for ``--task push_t``, `d2f.cli.pusht`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from d2f.cli import check_out_dir, count, finite, seed

MAX_FRAMES = 10_000
MAX_POINTS = 100_000


INTERFACE_HELP = ("how the video becomes motion (the paper's comparison of intermediate representations): flow, the "
                  "3D object flow tracked by the rigid-grasp optimisation (default); avdc: dense optical flow + video "
                  "depth -> rigid transforms played back; rigvid: rigid transforms of the 3D object flow played back")


def register(sub: argparse._SubParsersAction) -> None:
    from d2f.pipeline.plan import INTERFACES
    from d2f.cli.pusht import add_ablation_arguments
    from d2f.tasks.specs import TASKS

    p = sub.add_parser("run", help="one task end to end: dreamed video → flow → grasp → plan → Bullet → success; "
                                   "or a real robot's files → flow, grasps and a plan",
                       description="With --task: dream the task (sim dreamer) or read a video, extract the 3D object flow, "
                                   "choose a grasp, plan the rigid-grasp motion and execute it in Bullet; writes video.mp4, "
                                   "flow.npz, grasps.json, plan.npz, rollout.mp4 and summary.json into --out and prints a "
                                   "one-line verdict. Without --task (a real robot's files): --rgb, --depth, --camera, --video "
                                   "and one of --point/--box/--mask give flow.npz, grasps.json, plan.npz, plan.d2ftraj and "
                                   "summary.json (\"executed\": false); no simulator is involved.")
    p.add_argument("--task", choices=sorted([*TASKS, "push_t"]))
    _common(p)
    p.add_argument("--interface", choices=INTERFACES, default="flow", help=INTERFACE_HELP)
    t = p.add_argument_group("perception (--task; --oracle, with the Push-T options below, for every task)")
    t.add_argument("--dream-depth", choices=["auto", "rigid", "video"], default="auto",
                   help="the dream's depth: its relative depth video aligned to D0 (auto, video) or rigid PnP against D0")
    t.add_argument("--scene", help="a scene file instead of the task's (e.g. scenes/frames/*.yaml)")
    t.add_argument("--dream-failure", choices=["morph", "hallucinate", "camera", "wrong_axis"],
                   help="the sim dreamer's video goes wrong on purpose from its middle (for the flow's health check)")
    p.add_argument("--force", action="store_true", help="plan even from a flow its health check calls unusable")
    p.add_argument("--deformable", action="store_true", help="the object deforms: the health check does not test rigidity")
    f = p.add_argument_group("a real robot's files (no --task)")
    f.add_argument("--rgb", help="I0: the robot camera's RGB image (PNG/JPEG)")
    f.add_argument("--depth", dest="depth_image", help="D0: depth registered to I0 (.npy [m] or 16-bit PNG [mm])")
    f.add_argument("--camera", help="camera JSON: width, height, K, T_robot_cam (camera to the robot base)")
    f.add_argument("--instruction", default="", help="the language instruction")
    add_object_arguments(f)
    f.add_argument("--depth-video", help="a relative depth video of --video (T×H×W .npy), aligned to D0")
    f.add_argument("--robot", default="franka_panda")
    f.add_argument("--q0", type=finite, nargs="+", help="the robot's joint positions at the start [rad] (default: ready)")
    f.add_argument("--no-hand", action="store_true", help="do not look for the hand (mediapipe) in the video")
    p.add_argument("--video-generator", choices=["sim", "file", "wan", "cogvideox", "ltx"], default=None,
                   help="where the task's video comes from (default: file with --video, else sim); wan, cogvideox, ltx: "
                        "an image-to-video model from --models-dir (pip install 'd2f[video]'; docs/guide/video-models.rst)")
    add_video_model_arguments(p.add_argument_group("video models and candidates (--task)"))
    p.add_argument("--video", help="the video (mp4, folder of frames, .npy): --video-generator file, or a run from files")
    p.add_argument("--out", required=True, help="output folder")
    g = p.add_argument_group("Push-T (--task push_t; --seed is the scene seed, --frames/--num-points/--steps do not apply)")
    add_ablation_arguments(g, trials=False)
    g.add_argument("--planner-seed", type=seed, default=0, help="the random shooting's seed")
    p.set_defaults(func=run)

    e = sub.add_parser("eval", help="N randomised trials of a task; a table in the paper's shape",
                       description="Runs --trials randomised initial states drawn from --seed (trial k uses seed S + k), "
                                   "writes DIR/trials/<k>/summary.json and DIR/table.md, prints the table. "
                                   "--task push_t runs the Push-T dynamics ablation instead (10 fixed initial states x "
                                   "seeds, the paper's protocol; see the Push-T options).")
    e.add_argument("--task", required=True, nargs="+", choices=sorted([*TASKS, "push_t"]))
    e.add_argument("--trials", type=count(1, 100_000), default=10)
    _common(e)
    e.add_argument("--interface", choices=INTERFACES, nargs="+", default=["flow"],
                   help=INTERFACE_HELP + "; several: one table column each (the paper's comparison table)")
    e.add_argument("--out", required=True, help="output folder")
    e.add_argument("--artifacts", action="store_true", help="also write each trial's videos, flow and plan")
    e.add_argument("--workers", type=count(1, 256), default=1,
                   help="trials run in this many processes at once (the table is the same for any number)")
    e.add_argument("--resume", action="store_true", help="do not run again the trials whose summary.json is complete")
    e.add_argument("--backend", choices=["process", "ray"], default="process",
                   help="where the --workers run: a local process pool, or Ray (pip install 'd2f[ray]')")
    add_ablation_arguments(e.add_argument_group("Push-T (--task push_t)"), trials=False)
    e.set_defaults(func=evaluate)


def add_video_model_arguments(g) -> None:
    """--video-model, its settings, and --candidates (K seeded videos, the best usable one kept)."""
    from d2f.video.diffusion import MODELS

    g.add_argument("--video-model", choices=sorted(MODELS),
                   help="which weights of the --video-generator family (default: wan2.1-i2v-14b, cogvideox-5b-i2v, ltx-video)")
    g.add_argument("--video-seed", type=seed, help="the first candidate's video seed (default: the scene seed for sim, 0 for a model)")
    g.add_argument("--candidates", type=count(1, 64), default=1,
                   help="generate K videos (seeds --video-seed + k), check each one's flow health, keep the best usable one")
    g.add_argument("--video-steps", type=count(1, 1000), help="denoising steps (default: the model's)")
    g.add_argument("--video-guidance", type=finite, help="classifier-free guidance scale (default: the model's)")
    g.add_argument("--video-max-area", type=count(256, 4096 * 4096),
                   help="the model's frame area [px^2] (default: the model's; smaller needs less memory)")
    g.add_argument("--dream-failure-candidates", type=count(0, 63), nargs="+", metavar="K",
                   help="the candidates (from 0) whose dream --dream-failure spoils (default: every one)")


def add_object_arguments(g) -> None:
    """How the user shows the robot the object: one click, a box, a mask, or a detector."""
    g.add_argument("--point", type=finite, nargs=2, metavar=("U", "V"), help="one pixel on the object (grown over D0)")
    g.add_argument("--box", type=finite, nargs=4, metavar=("X0", "Y0", "X1", "Y1"), help="a box around the object [px]")
    g.add_argument("--mask", help="the object's mask on I0 (PNG or .npy, nonzero = object)")
    g.add_argument("--localizer", choices=["grounded-sam"], help="Grounding DINO → SAM 2 from --models-dir instead")
    g.add_argument("--models-dir", help="local model weights (see d2f.flow.models)")


def _common(p) -> None:
    from d2f.plan.align import MAX_STEPS

    p.add_argument("--seed", type=seed, default=0, help="the scene's seed (d2f eval: trial k uses seed + k; "
                                                         "--task push_t: the scene seed of d2f run, the first planner seed of d2f eval)")
    p.add_argument("--frames", type=count(2, MAX_FRAMES), default=40, help="dreamed video length")
    p.add_argument("--num-points", type=count(1, MAX_POINTS), default=600, help="flow query points")
    p.add_argument("--steps", type=count(2, MAX_STEPS), default=48, help="plan steps")
    p.add_argument("--tracker", choices=["motion", "lk", "dis"], default=None,
                   help="the 2D tracker of the flow: motion, the real-video tracker (default; cover_bowl: dis, "
                        "its task's own); lk: Lucas-Kanade; dis: chained DIS")
    p.add_argument("--optimizer", choices=["lm", "lbfgs", "slsqp", "mma", "truncated_newton", "variable_metric"],
                   default="lm", help="the flow-tracking solver: lm, the structured Levenberg-Marquardt (default); "
                                      "or an NLopt algorithm (lbfgs: the earlier default)")
    p.add_argument("--quiet", action="store_true")


def _generator(args) -> str:
    """--video-generator, checked against --video: file needs a video, sim and the models take none."""
    gen = getattr(args, "video_generator", None) or ("file" if getattr(args, "video", None) else "sim")
    if gen == "file" and not args.video:
        raise ValueError("the 'file' video generator needs --video PATH")
    if gen == "sim" and getattr(args, "video", None):
        raise ValueError("--video is read by --video-generator file; the sim generator dreams its own video")
    if gen in ("wan", "cogvideox", "ltx") and getattr(args, "video", None):
        raise ValueError(f"--video is read by --video-generator file; the {gen} model generates its own video")
    if gen == "file" and not Path(args.video).exists():
        raise FileNotFoundError(f"no video at {args.video}")
    return gen


def _options(args):
    from d2f.tasks.run import RunOptions

    return RunOptions(generator=_generator(args), video=getattr(args, "video", None),
                      frames=args.frames, num_points=args.num_points, steps=args.steps, oracle=bool(getattr(args, "oracle", False)),
                      depth=getattr(args, "dream_depth", "auto"), scene=getattr(args, "scene", None),
                      force=bool(getattr(args, "force", False)), dream_failure=getattr(args, "dream_failure", None),
                      tracker=getattr(args, "tracker", None), video_seed=getattr(args, "video_seed", None),
                      candidates=getattr(args, "candidates", 1) or 1,
                      dream_failure_candidates=getattr(args, "dream_failure_candidates", None),
                      video_model=getattr(args, "video_model", None), models_dir=getattr(args, "models_dir", None),
                      video_steps=getattr(args, "video_steps", None), video_guidance=getattr(args, "video_guidance", None),
                      video_max_area=getattr(args, "video_max_area", None),
                      optimizer=getattr(args, "optimizer", "lm"),
                      interface=args.interface if isinstance(getattr(args, "interface", None), str) else "flow")


def verdict(s: dict) -> str:
    head = "SUCCESS" if s["success"] else "FAILURE"
    metric = f"{s['metric_name']} = {s['metric']}" if s.get("metric") is not None else ""
    why = "" if s["success"] else f" — {s['stage']}: {s['reason']}"
    return f"{head}: {s['title']} (seed {s['seed']}), {metric}, {s['timings_s'].get('total', 0):.1f} s{why}"


def run(args) -> int:
    if args.interface != "flow" and args.task in (None, "push_t"):
        raise ValueError(f"--interface {args.interface} applies to the grasping tasks (--task bread_in_bowl, open_oven, ...)")
    if args.task is None:
        return run_files_cli(args)
    given = [n for n in ("rgb", "depth_image", "camera", "point", "box", "mask", "localizer", "depth_video", "q0")
             if getattr(args, n, None) is not None]
    if given:
        raise ValueError(f"--{given[0].replace('_image', '').replace('_', '-')} is for a run from files; it does not combine with --task")
    check_out_dir(args.out)
    if args.task == "push_t":
        from d2f.cli.pusht import run_one

        gen = _generator(args)
        if gen not in ("sim", "file") or args.candidates != 1:
            raise ValueError("d2f run --task push_t takes --video-generator sim or file, one candidate (the video models "
                             "run with the other tasks; d2f.video.diffusion's wan2.1-flf2v-14b takes Push-T's goal image)")
        return run_one(args, video=args.video if gen == "file" else None)
    if args.dynamics is not None:
        raise ValueError("--dynamics applies to --task push_t only")
    opts = _options(args)
    from d2f.tasks.run import run_task

    log = None if args.quiet else (lambda m: print(m, file=sys.stderr))
    s = run_task(args.task, args.seed, args.out, opts, log=log)
    print(verdict(s))
    print(f"artefacts in {args.out}: " + ", ".join(sorted(p.split("/")[-1] for p in s["artifacts"].values())) + ", summary.json")
    return 0 if s["success"] else 1


def evaluate(args) -> int:
    from d2f.cli import SEED_MAX

    if args.seed + args.trials - 1 > SEED_MAX:
        raise ValueError(f"trial k uses seed --seed + k: expected --seed + --trials - 1 <= {SEED_MAX}, got "
                         f"{args.seed} + {args.trials} - 1")
    check_out_dir(args.out)
    if "push_t" in args.task and args.interface != ["flow"]:
        raise ValueError("--interface avdc|rigvid applies to the grasping tasks, not to push_t")
    if "push_t" in args.task:
        if len(args.task) > 1:
            raise ValueError("--task push_t runs the Push-T dynamics ablation; evaluate it on its own")
        from d2f.cli.pusht import run_ablation

        return run_ablation(args, seed=args.seed)
    from d2f.tasks.eval import evaluate_tasks

    if args.dynamics is not None:
        raise ValueError("--dynamics applies to --task push_t only")
    opts = _options(args)
    opts.write_artifacts = bool(args.artifacts)
    interfaces = list(dict.fromkeys(args.interface))
    if len(interfaces) > 1:
        from d2f.tasks.eval import evaluate_interfaces

        table = evaluate_interfaces(args.task, interfaces, args.trials, args.seed, args.out, opts, progress=not args.quiet,
                                    workers=args.workers, resume=args.resume, backend=args.backend)
        print(table)
        return 0
    opts.interface = interfaces[0]
    table = evaluate_tasks(args.task, args.trials, args.seed, args.out, opts, progress=not args.quiet,
                           workers=args.workers, resume=args.resume, backend=args.backend)
    print(table)
    return 0


def run_files_cli(args) -> int:
    from d2f.pipeline.run import run_files

    missing = [f"--{n}" for n, v in (("rgb", args.rgb), ("depth", args.depth_image), ("camera", args.camera),
                                     ("video", args.video)) if v is None]
    if missing:
        raise ValueError(f"a run from files needs {', '.join(missing)} (or --task for a simulated task)")
    if args.video_generator == "sim":
        raise ValueError("--video-generator sim dreams a simulated task: it needs --task")
    if args.video_generator in ("wan", "cogvideox", "ltx") or args.candidates != 1:
        raise ValueError("a run from files reads its --video; the video models and --candidates run with --task")
    for name in ("dream_failure", "scene", "dynamics"):
        if getattr(args, name, None) is not None:
            raise ValueError(f"--{name.replace('_', '-')} applies to --task runs only")
    check_out_dir(args.out)
    log = None if args.quiet else (lambda m: print(m, file=sys.stderr))
    s = run_files(rgb=args.rgb, depth=args.depth_image, camera=args.camera, video=args.video, instruction=args.instruction,
                  point=args.point, box=args.box, mask=args.mask, localizer=args.localizer, models_dir=args.models_dir,
                  depth_video=args.depth_video, robot=args.robot, q0=args.q0, out=args.out, num_points=args.num_points,
                  steps=args.steps, hand=not args.no_hand, force=args.force, deformable=args.deformable,
                  tracker=args.tracker, log=log)
    if s["stage"] is None:
        print(f"PLANNED: {s['plan']['waypoints']} waypoints, {s['plan']['duration_s']:.2f} s, mean point error "
              f"{1000 * s['plan']['mean_point_error_m']:.1f} mm (not executed); {s['timings_s']['total']:.1f} s")
    else:
        print(f"NOT PLANNED — {s['stage']}: {s['reason']}")
    print(f"artefacts in {args.out}: " + ", ".join(sorted(Path(p).name for p in s["artifacts"].values())) + ", summary.json")
    return 0 if s["stage"] is None else 1
