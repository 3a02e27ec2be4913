"""``d2f rl train|eval``: argument parsing only; the work is `d2f.rl.train`."""

from __future__ import annotations

import argparse
import shlex
import sys

from d2f.cli import EXIT_OK, check_out_dir, count, seed


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("rl", help="Open Door with SAC: 3D object flow (or the object state) as the reward",
                       description="Reinforcement learning on Open Door (paper, 'How effective is 3D object flow as a "
                                   "reward'): SAC with the appendix's hyperparameters, on the Franka, Spot (planar "
                                   "floating base) or GR1 (right arm and hand), rewarded by the 3D object flow of a "
                                   "dreamed video of the door opening by itself, or by the object state.",
                       epilog="needs the rl extra: pip install 'd2f[rl]'")
    rs = p.add_subparsers(dest="rl_command", metavar="{train,eval}")
    rs.required = True
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--embodiment", required=True, help="franka_panda, spot_arm or gr1_arm")
    common.add_argument("--reward", required=True, help="flow (3D object flow) or state (object state)")
    common.add_argument("--seed", type=seed, default=0)
    common.add_argument("--out", required=True, metavar="DIR")
    common.add_argument("--flow", metavar="FILE.npz", default=None,
                        help="the reference flow (d2f.rl.ReferenceFlow .npz); default: dream and extract it now "
                             "(eval: the policy's own)")
    common.add_argument("--horizon", type=count(1), default=500, help="control steps per episode (paper: 500)")
    common.add_argument("--no-progress", action="store_true", help="no progress bar")
    t = rs.add_parser("train", parents=[common], help="train a SAC policy",
                      description="Trains SAC for --steps environment steps; writes DIR/policy.zip, DIR/policy.json "
                                  "(command, seed, versions), DIR/progress.csv (per episode: return, success, success "
                                  "rate over the last 10).")
    t.add_argument("--steps", type=count(1), required=True, help="environment steps (one gradient step each)")
    t.add_argument("--learning-starts", type=count(0), default=1000, help="random steps before learning")
    t.add_argument("--save-every", type=count(0), default=0, metavar="N",
                   help="also write the policy every N steps (0: at the end only)")
    t.add_argument("--validate-every", type=count(0), default=0, metavar="N",
                   help="model selection: every N steps and at the end, roll the policy out on validation doors and "
                        "keep the best as DIR/actor.npz (0: the last)")
    t.add_argument("--validate-episodes", type=count(1), default=50, metavar="K", help="validation doors (default 50)")
    t.add_argument("--validate-seed", type=seed, default=2,
                   help="the evaluation seed whose doors validate (default 2; evaluate on another)")
    t.set_defaults(func=run_train)
    e = rs.add_parser("eval", parents=[common], help="evaluate a policy on unseen door poses",
                      description="Rolls a policy out deterministically on --episodes door poses training never draws; "
                                  "writes DIR/results.json and DIR/rollout.mp4 (the first episodes).")
    e.add_argument("--policy", metavar="DIR", default=None,
                   help="a d2f rl train folder, or 'shipped': the policy that ships with d2f for this embodiment and "
                        "reward (default: the zero action)")
    e.add_argument("--episodes", type=count(1), default=100)
    e.set_defaults(func=run_eval)


def _check(args) -> None:
    from d2f.rl.embodiments import embodiment

    embodiment(args.embodiment)  # ValueError naming the known ones
    if args.reward not in ("flow", "state"):
        raise ValueError(f"expected --reward flow or state, got {args.reward!r}")
    check_out_dir(args.out)
    if args.flow is not None:
        from d2f.rl.reference import ReferenceFlow

        ReferenceFlow.load(args.flow)  # not a reference, or one for another scene: one line, exit 2


def run_train(args: argparse.Namespace) -> int:
    _check(args)
    from d2f.rl.train import train

    meta = train(args.embodiment, args.reward, args.steps, args.seed, args.out, flow=args.flow, horizon=args.horizon,
                 progress=not args.no_progress, learning_starts=args.learning_starts, save_every=args.save_every,
                 validate_every=args.validate_every, validate_episodes=args.validate_episodes,
                 validate_seed=args.validate_seed, command="d2f " + " ".join(shlex.quote(a) for a in sys.argv[1:]))
    print(f"trained {args.embodiment}/{args.reward} for {meta['steps']} steps in {meta['wall_s']} s "
          f"({meta['episodes']} episodes, success rate over the last 10: {meta['final_success_rate_10']})"
          + (f", kept the policy of step {meta['selection']['chosen_steps']} (validation)" if meta["selection"] else "")
          + f": {args.out}")
    return EXIT_OK


def run_eval(args: argparse.Namespace) -> int:
    _check(args)
    from d2f.rl.train import evaluate, load_policy

    if args.policy == "shipped":
        from d2f.rl.policy import shipped

        args.policy = str(shipped(args.embodiment, args.reward))  # none ships for it: one line, exit 2
    if args.policy is not None:
        load_policy(args.policy, args.embodiment)  # a policy for another embodiment: one line, exit 2
    else:  # said out loud: a table of the zero action is easy to take for a trained policy's
        print("d2f rl eval: no --policy given: rolling out the zero action (a do-nothing baseline, "
              "not a trained policy); pass --policy DIR or --policy shipped", flush=True)
    res = evaluate(args.embodiment, args.reward, args.episodes, args.seed, args.out, policy=args.policy, flow=args.flow,
                   horizon=args.horizon, progress=not args.no_progress)
    print(f"{res['successes']}/{res['episodes']} opened (mean final hinge {res['mean_hinge_deg']:.1f} deg"
          + (", zero action" if args.policy is None else "") + f"): {args.out}/results.json")
    return EXIT_OK
