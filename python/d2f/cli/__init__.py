"""The ``d2f`` command line: this module dispatches, one module per command group parses.

``d2f.cli.<group>`` (``robots``: ``d2f robot``; ``flow``: ``d2f flow``; ``sim``: ``d2f scene``; ``tasks``:
``d2f run``, ``d2f eval``; ``pipeline``: ``d2f grasp``, ``d2f plan``; ``pusht``: ``d2f pusht``) and
``d2f.view.cli`` (``d2f view``), ``d2f.rl.cli`` (``d2f rl``) each expose ``register(subparsers)``, which
adds its parser and sets ``func=<callable(args) -> int>``. A command module parses and checks its
arguments, calls into the library and prints; the work itself lives in the library. Heavy imports
happen inside the command, not at start-up. ``python -m d2f.cli`` is the ``d2f`` script.

Exit codes (every subcommand): 0 success, 1 the task ran and failed (a verdict, a plan that is not
ok), 2 bad input (one line on stderr, no traceback, nothing written), 3 an internal error (a one-line
report; the traceback with ``--debug``). Every argument is checked before any work: the argument types
below (seeds, counts, finite numbers) at parse time, paths (``check_out_dir``/``check_out_file``) at
the top of each command.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import traceback
from pathlib import Path

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERNAL = 0, 1, 2, 3
SEED_MAX = 2**32 - 1  # every seed fits the C++ engine's and torch's seed types, with room for seed + trial

# Modules that register subcommands, imported only when the CLI runs.
_COMMANDS: list[str] = [
    "d2f.cli.robots",
    "d2f.cli.flow",
    "d2f.cli.sim",
    "d2f.cli.tasks",
    "d2f.cli.pipeline",
    "d2f.cli.pusht",
    "d2f.view.cli",
    "d2f.rl.cli",
]


# --- argument types (argparse ``type=``): a bad value is a usage error, exit 2 ---------------------

def seed(text: str) -> int:
    """A seed: an integer in [0, 2^32 − 1]."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer seed, got {text!r}") from None
    if not 0 <= v <= SEED_MAX:
        raise argparse.ArgumentTypeError(f"expected a seed in [0, {SEED_MAX}], got {text}")
    return v


def count(lo: int, hi: int | None = None):
    """An argument type: an integer in [lo, hi]."""
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if v < lo or (hi is not None and v > hi):
            raise argparse.ArgumentTypeError(f"expected an integer in [{lo}, {hi}], got {text}" if hi is not None
                                             else f"expected an integer >= {lo}, got {text}")
        return v

    parse.__name__ = "integer"
    return parse


def finite(text: str) -> float:
    """A finite real number (argparse's ``float`` takes "nan" and "inf")."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if v != v or v in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text}")
    return v


def positive(text: str) -> float:
    """A finite number > 0."""
    v = finite(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text}")
    return v


# --- output paths, checked before any work ----------------------------------------------------------

def _probe_folder(folder: Path, what: str) -> None:
    """ValueError unless a file can be created in ``folder`` (or in its nearest existing ancestor)."""
    from d2f._atomic import probe_folder

    probe_folder(folder, what)


def check_out_dir(path, what: str = "--out") -> Path:
    """An output folder: absent (it will be created) or a folder, and writable. ValueError otherwise."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{what} {path} exists and is not a folder")
    _probe_folder(path, what)
    return path


def check_out_file(path, what: str = "--out", suffixes: tuple[str, ...] = ()) -> Path:
    """An output file: not a folder, with one of ``suffixes`` (if given), in a writable folder."""
    path = Path(path)
    if suffixes and path.suffix.lower() not in suffixes:
        raise ValueError(f"expected {what} to end in {' or '.join(suffixes)}, got {path}")
    if path.is_dir():
        raise ValueError(f"{what} {path} is a folder; expected a file path")
    _probe_folder(path.parent, what)
    return path


def check_in_file(path, what: str, suffixes: tuple[str, ...] = ()) -> Path:
    """An input file that exists, with one of ``suffixes`` (if given)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{what} not found: {path}" if not path.exists() else f"{what} {path} is not a file")
    if suffixes and path.suffix.lower() not in suffixes:
        raise ValueError(f"expected {what} to be a {' or '.join(suffixes)} file, got {path}")
    return path


# --- the program ------------------------------------------------------------------------------------

def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="d2f", description="Dream2Flow: manipulation by following 3D object flow.",
                                     epilog="exit codes: 0 success, 1 task failed, 2 bad input, 3 internal error")
    parser.add_argument("--debug", action="store_true", help="print the traceback of an internal error")
    from d2f import __version__

    parser.add_argument("--version", action="version", version=f"d2f {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for module in _COMMANDS:
        importlib.import_module(module).register(sub)
    return parser


def _bad_input_types() -> tuple[type, ...]:
    from d2f._extras import MissingExtra

    # MissingExtra: an optional dependency the command needs is not installed (the message names the extra)
    types: list[type] = [ValueError, FileNotFoundError, NotADirectoryError, IsADirectoryError, PermissionError, MissingExtra]
    try:
        import d2f

        types.append(d2f.Error)
    except ImportError:  # the extension is missing: every command that needs it fails as an internal error
        pass
    return tuple(types)


def next_step(args: argparse.Namespace) -> str | None:
    """The line that ends a run: where to look next (``d2f view`` on what the command wrote), or None."""
    out = getattr(args, "out", None)
    if out is None or args.command not in ("run", "eval", "flow", "plan"):
        return None
    out = Path(out)
    if args.command == "eval":  # trial folders hold flows only with --artifacts
        trials = sorted(p.parent for p in out.glob("**/flow.npz")) if out.is_dir() else []
        return f"look at a trial in 3D: d2f view {trials[0]}" if trials else None
    if out.is_dir() and any(out.glob("*.npz")) or out.is_file() and out.suffix == ".npz":
        return f"look at it in 3D: d2f view {out}"
    return None


def main(argv: list[str] | None = None) -> int:
    program = argv is None  # the d2f program itself (the console script, python -m d2f.cli), not a caller in Python
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv  # also after the subcommand: d2f run ... --debug
    args = parser.parse_args([a for a in argv if a != "--debug"] if debug else argv)
    args.debug = debug
    if program and not debug and args.command != "view":  # d2f view serves until Ctrl-C: its output is its own
        from d2f.cli._quiet import quiet_stderr

        with quiet_stderr():
            return _run(args)
    return _run(args)


def _run(args: argparse.Namespace) -> int:
    """Runs the parsed command; maps its exceptions to the exit codes above."""
    name = " ".join(str(x) for x in (args.command, *(getattr(args, k, None) for k in ("scene_command", "pusht_command", "rl_command")))
                    if x)
    try:
        rc = int(args.func(args) or 0)
        if rc in (EXIT_OK, EXIT_FAILED):
            hint = next_step(args)
            if hint:
                sys.stdout.flush()
                print(hint, flush=True)
        return rc
    except KeyboardInterrupt:
        print(f"d2f {name}: interrupted", file=sys.stderr)
        return 130
    except _bad_input_types() as e:
        msg = " ".join(str(e).split()) or type(e).__name__
        print(f"d2f {name}: error: {msg}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as e:  # noqa: BLE001 - the last line of defence: a report, not a traceback
        if args.debug:
            traceback.print_exc()
        msg = " ".join(str(e).split())
        print(f"d2f {name}: internal error: {type(e).__name__}: {msg}" + ("" if args.debug else " (--debug for the traceback)"),
              file=sys.stderr)
        return EXIT_INTERNAL
