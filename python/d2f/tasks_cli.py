"""``d2f run`` and ``d2f eval``: the paper's tasks end to end on the offline default (issue 6)."""

from __future__ import annotations

import argparse
import sys


def register(sub: argparse._SubParsersAction) -> None:
    from d2f.pusht_cli import add_ablation_arguments
    from d2f.tasks.specs import TASKS

    p = sub.add_parser("run", help="one task end to end: dreamed video → flow → grasp → plan → Bullet → success",
                       description="Dream the task (sim dreamer) or read a video, extract the 3D object flow, choose a grasp, "
                                   "plan the rigid-grasp motion and execute it in Bullet; writes video.mp4, flow.npz, plan.npz, "
                                   "rollout.mp4 and summary.json into --out and prints a one-line verdict.")
    p.add_argument("--task", required=True, choices=sorted([*TASKS, "push_t"]))
    _common(p)
    p.add_argument("--video-generator", choices=["sim", "file"], default="sim")
    p.add_argument("--video", help="the video for --video-generator file (mp4, folder of frames, .npy)")
    p.add_argument("--out", required=True, help="output folder")
    g = p.add_argument_group("Push-T (--task push_t; --seed is the scene seed, --frames/--num-points/--steps do not apply)")
    add_ablation_arguments(g, trials=False)
    g.add_argument("--planner-seed", type=int, default=0, help="the random shooting's seed")
    p.set_defaults(func=run)

    e = sub.add_parser("eval", help="N randomised trials of a task; a table in the paper's shape",
                       description="Runs --trials randomised initial states drawn from --seed (trial k uses seed S + k), "
                                   "writes DIR/trials/<k>/summary.json and DIR/table.md, prints the table. "
                                   "--task push_t runs the Push-T dynamics ablation instead (10 fixed initial states x "
                                   "seeds, the paper's protocol; see the Push-T options).")
    e.add_argument("--task", required=True, nargs="+", choices=sorted([*TASKS, "push_t"]))
    e.add_argument("--trials", type=int, default=10)
    _common(e)
    e.add_argument("--out", required=True, help="output folder")
    e.add_argument("--artifacts", action="store_true", help="also write each trial's videos, flow and plan")
    add_ablation_arguments(e.add_argument_group("Push-T (--task push_t)"), trials=False)
    e.set_defaults(func=evaluate)


def _common(p) -> None:
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--frames", type=int, default=40, help="dreamed video length")
    p.add_argument("--num-points", type=int, default=600, help="flow query points")
    p.add_argument("--steps", type=int, default=48, help="plan steps")
    p.add_argument("--quiet", action="store_true")


def _options(args):
    from d2f.tasks.run import RunOptions

    if args.seed < 0:
        raise ValueError(f"expected --seed >= 0, got {args.seed}")
    return RunOptions(generator=getattr(args, "video_generator", "sim"), video=getattr(args, "video", None),
                      frames=args.frames, num_points=args.num_points, steps=args.steps)


def verdict(s: dict) -> str:
    head = "SUCCESS" if s["success"] else "FAILURE"
    metric = f"{s['metric_name']} = {s['metric']}" if s.get("metric") is not None else ""
    why = "" if s["success"] else f" — {s['stage']}: {s['reason']}"
    return f"{head}: {s['title']} (seed {s['seed']}), {metric}, {s['timings_s'].get('total', 0):.1f} s{why}"


def run(args) -> int:
    from d2f.tasks.run import run_task

    if args.task == "push_t":
        from d2f.pusht_cli import run_one

        if args.video_generator == "file" and not args.video:
            raise ValueError("the 'file' video generator needs --video PATH")
        dyn = args.dynamics or ["particle"]
        if len(dyn) != 1:
            raise ValueError(f"d2f run takes one --dynamics model, got {len(dyn)}")
        return run_one(dyn[0], args.seed, planner_seed=args.planner_seed, r=args.r, max_pushes=args.max_pushes,
                       observation=args.observation, flow=args.flow, checkpoint_dir=args.checkpoint_dir, out=args.out,
                       quiet=args.quiet, video=args.video if args.video_generator == "file" else None)
    if args.dynamics is not None:
        raise ValueError("--dynamics applies to --task push_t only")
    log = None if args.quiet else (lambda m: print(m, file=sys.stderr))
    s = run_task(args.task, args.seed, args.out, _options(args), log=log)
    print(verdict(s))
    print(f"artefacts in {args.out}: " + ", ".join(sorted(p.split("/")[-1] for p in s["artifacts"].values())) + ", summary.json")
    return 0 if s["success"] else 1


def evaluate(args) -> int:
    from d2f.tasks.eval import evaluate_tasks

    if args.trials < 1:
        raise ValueError(f"expected --trials >= 1, got {args.trials}")
    if "push_t" in args.task:
        if len(args.task) > 1:
            raise ValueError("--task push_t runs the Push-T dynamics ablation; evaluate it on its own")
        from d2f.pusht_cli import run_ablation

        return run_ablation(args.dynamics, args.trials, r=args.r, max_pushes=args.max_pushes, observation=args.observation,
                            flow=args.flow, checkpoint_dir=args.checkpoint_dir, out=args.out, quiet=args.quiet)
    if args.dynamics is not None:
        raise ValueError("--dynamics applies to --task push_t only")
    opts = _options(args)
    opts.write_artifacts = bool(args.artifacts)
    table = evaluate_tasks(args.task, args.trials, args.seed, args.out, opts, progress=not args.quiet)
    print(table)
    return 0
