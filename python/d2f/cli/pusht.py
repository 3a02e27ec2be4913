"""``d2f pusht``: the simulated Push-T domain (issue 7) — collect transitions, train a dynamics model,
score models on held-out transitions, evaluate the dynamics ablation (``d2f pusht eval`` is the same
as ``d2f eval --task push_t``; both go through `d2f.pusht.eval.run_ablation`). Argument parsing only: the
work is in `d2f.pusht` (`data`, `dynamics`, `eval`, `run`)."""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

from d2f.cli import EXIT_FAILED, EXIT_OK, check_in_file, check_out_dir, check_out_file, count, seed

DEFAULT_DATA = "build/pusht/transitions.npz"
DEFAULT_CHECKPOINTS = "build/pusht/checkpoints"  # d2f pusht train's output: never the shipped checkpoints
DYNAMICS = ("heuristic", "pose", "pose-block", "particle")  # d2f.pusht.dynamics.MODELS, without importing it at start-up


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("pusht", help="Push-T: collect random pushes, train dynamics, evaluate the ablation",
                       description="The simulated Push-T domain (paper Sec. III-C): random-push data, dynamics models, "
                                   "random-shooting planning on 3D object flow.")
    ps = p.add_subparsers(dest="pusht_command", metavar="ACTION")
    ps.required = True

    c = ps.add_parser("collect", help="random-push transitions with privileged sim-state particle tracking")
    c.add_argument("--n", type=count(1, 1_000_000), default=500, help="transitions (paper: 500)")
    c.add_argument("--seed", type=seed, default=1000,
                   help="episode k uses scene seed SEED + k; the default keeps clear of the eval's initial states (scene seeds 0-9)")
    c.add_argument("--pushes-per-episode", type=count(1, 10_000), default=5)
    c.add_argument("--no-particles", action="store_true", help="poses only (enough for the pose model)")
    c.add_argument("--out", default=DEFAULT_DATA)
    c.set_defaults(func=collect)

    t = ps.add_parser("train", help="train the pose (or particle) dynamics model on collected transitions")
    t.add_argument("--model", choices=["pose", "pose-block", "particle"], required=True,
                   help="pose: the paper's block pose + push inputs; pose-block: ours, the push in the block's frame")
    t.add_argument("--data", default=DEFAULT_DATA)
    t.add_argument("--seed", type=seed, default=0)
    t.add_argument("--epochs", type=count(1, 1_000_000), default=None, help="default: 300 (pose models), 30 (particle)")
    t.add_argument("--width", type=count(4, 4096), default=32, help="particle model: feature width")
    t.add_argument("--blocks", type=count(1, 64), default=2, help="particle model: attention blocks")
    t.add_argument("--out", default=None, help=f"checkpoint path (default: {DEFAULT_CHECKPOINTS}/MODEL.pt; the shipped "
                                               "checkpoints are never overwritten — evaluate yours with --checkpoint-dir)")
    t.set_defaults(func=train)

    s = ps.add_parser("score", help="held-out prediction error of each model on collected transitions")
    s.add_argument("--dynamics", nargs="+", choices=DYNAMICS, default=list(DYNAMICS))
    s.add_argument("--data", required=True, help="transitions not trained on, e.g. from `d2f pusht collect --seed 5000`")
    s.add_argument("--checkpoint-dir", default=None)
    s.set_defaults(func=score)

    e = ps.add_parser("eval", help="the dynamics ablation: 10 initial states x seeds (same as `d2f eval --task push_t`)")
    add_ablation_arguments(e)
    e.add_argument("--out", default=None, help="write results.json, table.md and flows/ here")
    e.add_argument("--quiet", action="store_true")
    e.set_defaults(func=evaluate)


def command_line() -> str:
    """The command as typed (recorded in what a command writes)."""
    return "d2f " + " ".join(shlex.quote(a) for a in sys.argv[1:])


def _log(quiet: bool = False):
    return None if quiet else (lambda m: print(m, file=sys.stderr))


def collect(args) -> int:
    from d2f.cli import SEED_MAX
    from d2f.pusht.data import collect_transitions, save_transitions

    check_out_file(args.out, suffixes=(".npz",))
    if args.seed + args.n > SEED_MAX:
        raise ValueError(f"episode k uses scene seed --seed + k: expected --seed + --n <= {SEED_MAX}, got {args.seed} + {args.n}")
    data = collect_transitions(args.n, args.seed, pushes_per_episode=args.pushes_per_episode,
                               particles=not args.no_particles, log=_log())
    save_transitions(args.out, data, {"seed": args.seed, "n": args.n, "command": command_line(),
                                      "tracking": "sim-state (privileged: particles moved by the simulator's T pose)"})
    print(f"wrote {len(data['push'])} transitions to {args.out}")
    return 0


def train(args) -> int:
    from d2f._atomic import write_text_atomic
    from d2f.pusht.data import load_transitions
    from d2f.pusht.dynamics import CHECKPOINT_DIR, TRAINING_KEYS, train_model

    out = Path(args.out) if args.out else Path(DEFAULT_CHECKPOINTS) / f"{args.model}.pt"
    if out.resolve().parent == CHECKPOINT_DIR:
        raise ValueError(f"--out {out} is inside the shipped checkpoints ({CHECKPOINT_DIR}); write elsewhere "
                         "(the default is build/pusht/checkpoints/) and evaluate with --checkpoint-dir")
    out.parent.mkdir(parents=True, exist_ok=True)
    out = check_out_file(out, suffixes=(".pt",))
    check_in_file(args.data, "--data", suffixes=(".npz",))
    data, meta = load_transitions(args.data, require=TRAINING_KEYS[args.model])
    model = train_model(args.model, data, seed=args.seed, epochs=args.epochs, width=args.width, blocks=args.blocks,
                        log=_log())
    model.meta.update({"command": command_line(), "data": str(args.data), "data_meta": meta})
    model.save(out)
    write_text_atomic(out.with_suffix(".json"), json.dumps({**model.meta, "final_loss": model.losses[-1]}, indent=2, default=str) + "\n")
    print(f"wrote {out} (final loss {model.losses[-1]:.4f})")
    return 0


def score(args) -> int:
    from d2f.pusht.data import load_transitions
    from d2f.pusht.dynamics import TRAINING_KEYS, load_model
    from d2f.pusht.eval import prediction_error

    check_in_file(args.data, "--data", suffixes=(".npz",))
    data, meta = load_transitions(args.data, require=TRAINING_KEYS["particle"])
    models = {name: load_model(name, args.checkpoint_dir) for name in args.dynamics}  # fail before any work
    print(f"held-out prediction error of the T's particles over {args.data} ({meta.get('command', '?')})\n")
    print("| dynamics | mean [mm] | median [mm] | no-motion mean [mm] |\n|---|---|---|---|")
    for name in args.dynamics:
        e = prediction_error(models[name], data)
        print(f"| {name} | {1000 * e['mean']:.2f} | {1000 * e['median']:.2f} | {1000 * e['no_motion']:.2f} |")
    return 0


def evaluate(args) -> int:
    if args.out is not None:
        check_out_dir(args.out)
    return run_ablation(args, seed=0)


def run_ablation(args, *, seed: int) -> int:
    """`d2f.pusht.eval.run_ablation` with the ablation's arguments (`add_ablation_arguments`); prints the table."""
    from d2f.pusht import eval as ev

    print(ev.run_ablation(args.dynamics, args.trials, r=args.r, max_pushes=args.max_pushes, observation=args.observation,
                          flow=args.flow, checkpoint_dir=args.checkpoint_dir, out=args.out, oracle=args.oracle, seed=seed,
                          command=command_line(), log=_log(args.quiet)))
    return EXIT_OK


def run_one(args, *, video: str | None) -> int:
    """`d2f.pusht.run.run_one` for ``d2f run --task push_t``: prints the verdict; 0 on success, 1 on failure."""
    import numpy as np

    from d2f.pusht import run as pr

    dyn = args.dynamics or ["particle"]
    if len(dyn) != 1:
        raise ValueError(f"d2f run takes one --dynamics model, got {len(dyn)}")
    s = pr.run_one(dyn[0], args.seed, planner_seed=args.planner_seed, r=args.r, max_pushes=args.max_pushes,
                   observation=args.observation, flow=args.flow, checkpoint_dir=args.checkpoint_dir, out=args.out,
                   video=video, oracle=args.oracle, command=command_line(), log=_log(args.quiet))
    source = f"flow from {video}" if video is not None else f"{args.flow} flow"
    print(f"{'SUCCESS' if s['success'] else 'FAILURE'}: Push-T (seed {args.seed}, {dyn[0]} dynamics, {args.observation} "
          f"observation, {source}, {'ORACLE' if args.oracle else 'non-oracle'} perception, stop: {s['stop']}), "
          f"{100 * s['position_error']:.1f} cm and {np.degrees(s['angle_error']):.1f} deg from the goal after "
          f"{s['pushes']} pushes, {s['total_s']:.1f} s")
    print(f"artefacts in {args.out}: " + ", ".join(s["artifacts"]))
    return EXIT_OK if s["success"] else EXIT_FAILED


def add_ablation_arguments(e, *, trials: bool = True) -> None:
    """The dynamics ablation's options (shared by ``d2f pusht eval`` and ``d2f eval --task push_t``)."""
    e.add_argument("--dynamics", nargs="+", choices=DYNAMICS, default=None,
                   help="models to compare (default: particle pose heuristic). pose: the paper's pose model (block pose "
                        "+ push -> pose change); pose-block: ours, the push given in the block's frame")
    if trials:
        e.add_argument("--trials", type=count(1, 100_000), default=100,
                       help="trials per model: initial state k %% 10, seed k // 10")
    e.add_argument("--r", type=count(1, 1_000_000), default=100, help="sampled pushes per planning step")
    e.add_argument("--max-pushes", type=count(1, 100_000), default=30)
    e.add_argument("--observation", choices=["rendered", "tracked", "sim-state"], default="rendered",
                   help="rendered: the T's pose registered to the four cameras' points after every push; tracked: "
                        "the flow's points tracked through every push in the task camera (the paper's way, slower); "
                        "sim-state: the simulator's T pose (needs --oracle)")
    e.add_argument("--flow", choices=["dreamed", "scripted-sim-state"], default="dreamed",
                   help="dreamed: flow extracted from the Push-T dream by d2f.flow; scripted-sim-state: scripted from the observed initial pose to the goal, no video")
    e.add_argument("--checkpoint-dir", default=None, help="learned models' checkpoints (default: the shipped ones)")
    e.add_argument("--oracle", action="store_true",
                   help="oracle perception, a named upper bound: the simulator's shortcuts instead of perception (the "
                        "tasks: segmentation mask and part labels, the dreamer's metric depth and pinch point; Push-T: "
                        "the renderer's segmentation of the T, the dream's metric depth and masks for the flow, the "
                        "simulator's success test as the replanning stop; allows --observation sim-state)")
