"""``d2f grasp`` and ``d2f plan``: the real robot's stages on their own (issue 12), each reading and
writing saved values (grasps.json, flow.npz, plan.npz, plan.d2ftraj); the work is
`d2f.pipeline.run.grasps_from_files` and `plan_from_files`."""

from __future__ import annotations

import argparse

from d2f.cli import EXIT_FAILED, EXIT_OK, check_out_file, count, finite


def register(sub: argparse._SubParsersAction) -> None:
    from d2f.cli.tasks import add_object_arguments

    g = sub.add_parser("grasp", help="grasp candidates on the object in a calibrated RGB-D view, in the order to try them",
                       description="D0 back-projected inside the object's mask (from --point/--box/--mask), obstacles D0 minus "
                                   "the object minus the RANSAC table plane; up to 20 + 20 parallel-jaw candidates, ordered by "
                                   "the paper's rule (with --flow: its thumb, else its movable part). Writes grasps.json.")
    g.add_argument("--rgb", required=True)
    g.add_argument("--depth", required=True, help="D0 (.npy [m] or 16-bit PNG [mm])")
    g.add_argument("--camera", required=True, help="camera JSON: width, height, K, T_robot_cam")
    add_object_arguments(g)
    g.add_argument("--flow", help="the object's flow (flow.npz): the moving part and the thumb decide")
    g.add_argument("--robot", default="franka_panda")
    g.add_argument("--out", required=True, help="grasps.json to write")
    g.set_defaults(func=grasp)

    p = sub.add_parser("plan", help="the rigid-grasp plan that makes the grasped part follow a flow",
                       description="IK of the grasp (and its pre-grasp, 10 cm back) from --q0, then the paper's rigid-grasp "
                                   "trajectory optimisation from the grasp configuration; writes plan.npz (and --controller "
                                   "plan.d2ftraj for <d2f/control.h>). Exit 1 when no plan is ok.")
    p.add_argument("--flow", required=True, help="flow.npz (robot base frame)")
    p.add_argument("--grasps", required=True, help="grasps.json (d2f grasp)")
    p.add_argument("--robot", default="franka_panda")
    p.add_argument("--q0", type=finite, nargs="+", help="joint positions at the start [rad] (default: ready)")
    p.add_argument("--steps", type=count(2, 10_000), default=48)
    p.add_argument("--out", required=True, help="plan.npz to write")
    p.add_argument("--controller", help="also write the controller's trajectory file (plan.d2ftraj)")
    p.set_defaults(func=plan)


def grasp(args) -> int:
    from d2f.pipeline.run import grasps_from_files

    check_out_file(args.out, suffixes=(".json",))
    gs = grasps_from_files(rgb=args.rgb, depth=args.depth, camera=args.camera, flow=args.flow, point=args.point,
                           box=args.box, mask=args.mask, localizer=args.localizer, models_dir=args.models_dir,
                           robot=args.robot)
    gs.save(args.out)
    print(f"{len(gs)} grasp candidates, chosen #{gs.chosen} ({gs.reasons[0]}); written to {args.out}")
    return EXIT_OK


def plan(args) -> int:
    from d2f.pipeline.run import plan_from_files

    check_out_file(args.out, suffixes=(".npz",))
    if args.controller:
        check_out_file(args.controller, "--controller")
    gp = plan_from_files(flow=args.flow, grasps=args.grasps, out=args.out, controller=args.controller, robot=args.robot,
                         q0=args.q0, steps=args.steps)
    if gp is None:
        print("NOT PLANNED — no grasp in the order is reachable from q0")
        return EXIT_FAILED
    p = gp.plan
    print(("PLANNED" if p.success else f"NOT PLANNED ({p.status}: {p.message})") + f": grasp #{gp.index}, {len(p.times)} waypoints, "
          f"{p.duration:.2f} s (from --q0: {p.metadata.get('approach', {}).get('follow_from_s', 0.0):.2f} s of approach and grasp, "
          f"then the flow); written to {args.out}" + (f" and {args.controller}" if p.success and args.controller else ""))
    return EXIT_OK if p.success else EXIT_FAILED
