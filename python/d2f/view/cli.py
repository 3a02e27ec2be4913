"""``d2f view RUN_DIR | flow.npz | plan.npz``: argument parsing only; the viewer is `d2f.view`."""

from __future__ import annotations

import argparse
import sys

from d2f.cli import EXIT_BAD_INPUT, check_out_file, count


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("view", help="look at a run in 3D (viser): I0's cloud, the flow over time, grasps, plan, robot",
                       description="Shows a run folder (d2f run --out DIR), a flow.npz or a plan.npz in 3D with viser: "
                                   "the I0 point cloud in colour, the 3D object flow with a time slider, the thumb "
                                   "track, the grasp candidates and the chosen grasp, the planned TCP path, the robot "
                                   "following the plan and Push-T's pushes. Live in a browser (--port), or written "
                                   "as a .viser recording (--record) that viser's static client plays back.",
                       epilog="needs the view extra: pip install 'd2f[view]'")
    p.add_argument("path", metavar="RUN_DIR|flow.npz|plan.npz")
    p.add_argument("--record", metavar="FILE.viser", help="write a recording for viser's static client; "
                                                          "without --port, then exit")
    p.add_argument("--port", type=count(0, 65535), default=None,
                   help="serve live on this port (default 8080, or the next free one; 0: any free port)")
    p.add_argument("--host", default="127.0.0.1", help="address to serve on (0.0.0.0: every interface)")
    p.add_argument("--plain-lighting", action="store_true",
                   help="no environment map or shadows: flatter meshes, a much faster page in software WebGL")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    import d2f.view as view

    record = check_out_file(args.record, "--record", (".viser",)) if args.record else None
    data = view.load(args.path)
    try:
        view.require_viser()
    except ImportError as e:
        print(f"d2f view: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if record is not None:
        view.record(data, record, plain_lighting=args.plain_lighting)
        print(f"recording of {args.path} in {record} ({Path(record).stat().st_size} bytes): play it with viser's "
              f"static client (its index.html?playbackPath=<url of the file>)")
        if args.port is None:
            return 0
    import signal

    # Ctrl-C stops the server even when this process was started with SIGINT ignored (a parent that
    # ignores it, e.g. a test runner after a worker pool, passes that on: Python then raises no
    # KeyboardInterrupt and the command would never end)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    viewer = view.serve(data, host=args.host, port=8080 if args.port is None else args.port,
                        plain_lighting=args.plain_lighting)
    print(f"d2f view: {args.path} at {viewer.url} (Ctrl-C to stop)", flush=True)
    try:
        viewer.wait()
    except KeyboardInterrupt:
        pass
    finally:
        viewer.stop()
    return 0

