"""The ``legvs`` command line: the top parser, the dispatch, and what every command shares.

Each command is one module of :mod:`legvs.cli` listed in :data:`COMMANDS` (in the order of
``legvs --help``), with

* ``NAME``: the sub-command's name,
* ``add_parser(subparsers) -> None``: its sub-parser, every argument documented,
* ``main(args) -> int``: its handler, returning the exit status,
* ``COMPILES``: whether it runs the servo (the dispatch then says what it compiled).

The command's work lives in its stage (``legvs run``'s in :mod:`legvs.runs`). This module
turns a :class:`~legvs.errors.LegvsError` into one line and its exit status, an interrupt
into 130, and reports what a servo command compiled.

Exit status: 0 converged (or valid), 1 ran but did not converge, 2 invalid input (one
line on stderr, no traceback), 3 internal failure (status ``failed``), 130 interrupted.
Each command imports what it needs when it runs, so ``legvs --help`` loads no simulator,
no plotting library and compiles nothing.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from types import ModuleType

from legvs import __version__
from legvs.cli import basin, bridge, compare, detect, features, replay, run, sweep, validate
from legvs.cli import options as opts
from legvs.cli.console import EXIT_BROKEN_PIPE, EXIT_INTERRUPTED, EXIT_INVALID, one_line
from legvs.errors import LegvsError
from legvs.records import signals

#: The command modules, in the order ``legvs --help`` lists them.
COMMANDS: tuple[ModuleType, ...] = (
    features,
    run,
    compare,
    sweep,
    basin,
    validate,
    detect,
    replay,
    bridge,
)


def build_parser() -> argparse.ArgumentParser:
    """The ``legvs`` argument parser (every argument documented, defaults shown)."""
    parser = opts.Parser(
        prog="legvs",
        description="Image-moment visual servoing with Legendre and geometric moments.",
        epilog="Exit status: 0 converged (or valid), 1 ran but did not converge, 2 invalid "
        "input, 3 internal failure, 130 interrupted.",
        formatter_class=opts.HelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"legvs {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for command in COMMANDS:
        command.add_parser(sub)
    return parser


def _compiling_note(name: str) -> None:
    """Say why a command pauses when it starts compiling (once per command)."""
    from legvs.core.kernel import cache_dir

    where = os.environ.get("NUMBA_CACHE_DIR") or str(cache_dir())
    print(
        f"legvs: compiling numeric kernels for this machine, starting with {name} (once: "
        f"cached in {where})",
        file=sys.stderr,
    )


def _compiled_note(log: object) -> None:
    """What compiling cost this command (measured), when it compiled anything."""
    outer, seconds = log.outer, log.seconds  # type: ignore[attr-defined]
    if outer:
        names = list(dict.fromkeys(outer))
        shown = ", ".join(names[:6]) + (f" and {len(names) - 6} more" if len(names) > 6 else "")
        count = len(set(log.kernels))  # type: ignore[attr-defined]
        print(
            f"legvs: compiled {count} numeric kernels in {seconds:.1f} s ({shown}; cached: "
            "later runs load them)",
            file=sys.stderr,
        )


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    with signals.terminate_as_interrupt():  # SIGTERM stops a command like Ctrl-C does
        return _main(argv)


def _dispatch(args: argparse.Namespace) -> int:
    """Run the parsed command (the servo commands say what they compiled)."""
    if not getattr(args, "view", False):
        from legvs.sim.gl import use_gl

        use_gl()  # headless off-screen rendering unless MUJOCO_GL says otherwise
    command = next(c for c in COMMANDS if c.NAME == args.command)
    if not command.COMPILES:
        return int(command.main(args))
    from legvs.core.kernel import compiling

    quiet = getattr(args, "quiet", False)  # --quiet: no progress and no compile notes
    with compiling((lambda name: None) if quiet else _compiling_note) as log:
        try:
            return int(command.main(args))
        finally:
            if not quiet:
                _compiled_note(log)


def _main(argv: list[str]) -> int:
    before = signals.received()
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if args.command is None:  # bare `legvs`: what it can do, not a usage error
            parser.print_help()
            return 0
        import numpy as np

        # NumPy's floating-point RuntimeWarnings (an overflow on coordinates of 1e20) would
        # print before the one line that says what is wrong: every result is checked for
        # finite numbers where it matters (features refused, statuses diverged or failed)
        with np.errstate(all="ignore"):
            return _dispatch(args)
    except LegvsError as exc:
        print(f"legvs: {one_line(str(exc))}", file=sys.stderr)
        return int(getattr(exc, "exit_status", EXIT_INVALID))  # a sweep's machine fault: 3
    except KeyboardInterrupt as exc:  # Ctrl-C or SIGTERM (legvs.records.signals)
        detail = f" {exc}" if str(exc) else ""
        print(f"legvs: interrupted{detail}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # e.g. `legvs features --json | head`: the reader has enough
        # Python flushes stdout again at exit: point it at /dev/null so that it is quiet
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except Exception:
        if signals.received() == before:
            raise
        # the interrupt landed in compiled code (Numba), which raised another error instead
        print("legvs: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
