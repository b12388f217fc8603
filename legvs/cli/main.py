"""The ``legvs`` command line: the parser and the dispatch.

* ``legvs run FILE``: run a scenario, print a summary, write ``summary.json``, the time
  series, the resolved scenario and plots (and videos) into the output directory.
* ``legvs compare FILE``: the same scenario with several feature sets, overlaid.
* ``legvs sweep FILE``: many random starts x feature sets x noise levels.
* ``legvs validate FILE...``: check scenarios (schema, reachability) without running them.
* ``legvs features --json``: feature sets on JSON requests (``docs/features-cli.md``).
* ``legvs detect``: the target measured in images, videos or a camera (:mod:`legvs.cli.detect`).
* ``legvs replay``: recorded frames (a ROS 2 bag) through the servo (:mod:`legvs.cli.replay`).
* ``legvs bridge``: a live ROS 2 robot over Zenoh (:mod:`legvs.cli.bridge`).

Exit status: 0 converged (or valid), 1 ran but did not converge, 2 invalid input (one
line on stderr, no traceback), 3 internal failure (status ``failed``), 130 interrupted.
Each command imports what it needs when it runs, so ``legvs --help`` loads no simulator,
no plotting library and compiles nothing.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from legvs import __version__
from legvs.cli.console import (
    EXIT_BROKEN_PIPE,
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_INVALID,
    Progress,
    exit_code,
    exit_code_of_many,
    one_line,
)
from legvs.errors import LegvsError
from legvs.features.registry import FEATURE_SETS
from legvs.records import signals

if TYPE_CHECKING:
    from legvs.runs import execute
    from legvs.scenario.spec import Scenario
    from legvs.sim.base import Backend


def cmd_features(args: argparse.Namespace) -> int:
    """``legvs features --json``: requests on stdin, responses on stdout."""
    from legvs.cli.features_json import serve

    return serve()


def _load(
    path: str,
    overrides: Sequence[str],
    features: str | None = None,
    backend: str | None = None,
    out: str | None = None,
) -> Scenario:
    from legvs.scenario import spec

    return spec.load(path, overrides, features=features, backend=backend, out=out)


def _run_one(
    sc: Scenario,
    source: str,
    directory: Path | None,
    video: bool,
    sinks: Sequence[Callable[[Backend], execute.FrameSink]] = (),
    quiet: bool = False,
    label: str = "",
) -> execute.RunResult:
    from legvs.runs import build, execute

    exp = build.prepare(sc, source)
    bar = Progress(f"{label}{exp.name}/{exp.feature_spec}", quiet)
    try:
        return execute.execute(exp, directory or execute.default_directory(exp), bar, video, sinks)
    finally:
        bar.done()


def cmd_run(args: argparse.Namespace) -> int:
    """``legvs run FILE``."""
    from legvs.cli.console import print_summary

    sc = _load(args.file, args.set, args.features, args.backend, args.out)
    sinks = []
    if args.view:
        from legvs.output.viewer import prepare_viewer, viewer_sink

        prepare_viewer(sc.backend)
        sinks.append(viewer_sink())
    from legvs.cli.recording import Recordings  # --bag, --rerun

    with Recordings(args, sc) as rec:
        res = rec.finish(
            _run_one(sc, args.file, None, args.video, [*sinks, *rec.sinks], args.quiet)
        )
    print_summary(res.summary, res.directory)
    return exit_code(str(res.summary["status"]))


def cmd_compare(args: argparse.Namespace) -> int:
    """``legvs compare FILE``."""
    from legvs.output.plots import plot_comparison
    from legvs.output.report import comparison_table
    from legvs.records import files as records

    names = [n.strip() for n in args.features.split(",") if n.strip()]
    base = _load(args.file, args.set)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    root = (
        Path(args.out)
        if args.out
        else Path("runs") / records.folder_name(f"{base.name}-compare-{stamp}")
    )
    runs = {}
    rows = []
    # one writer, and a folder of no other kind of record (a run's, a sweep's)
    with records.FolderLock(root, "comparison folder", kind="compare"):
        for i, name in enumerate(names):
            sc = _load(args.file, args.set, features=name)
            label = f"compare {i + 1}/{len(names)} "  # runs done, then this run's iterations
            from legvs.cli.recording import Recordings  # --bag, --rerun: one per feature set

            folder = root / records.folder_name(name)
            with Recordings(args, sc, name) as rec:
                res = rec.finish(
                    _run_one(sc, args.file, folder, False, rec.sinks, args.quiet, label)
                )
            if res.trajectory.iterations:  # a run stopped before its first iteration
                runs[name] = res.trajectory
            rows.append(res.summary)
            if res.summary["status"] == "interrupted":  # Ctrl-C / SIGTERM stops it
                break
        if runs:
            plot_comparison(runs, root / "comparison", f"{base.name}: " + " vs ".join(names))
        records.write_json(root / "comparison.json", rows)  # atomic (legvs.records.files)
        records.write_text(root / "comparison.md", comparison_table(rows))
    print(comparison_table(rows))
    print(f"written    {root}/")
    return exit_code_of_many([str(r["status"]) for r in rows])


def cmd_sweep(args: argparse.Namespace) -> int:
    """``legvs sweep FILE --runs N``."""
    from concurrent.futures.process import BrokenProcessPool

    from legvs.features.registry import parse_feature_spec
    from legvs.output.report import summary_markdown
    from legvs.runs import build, sweep

    sc = _load(args.file, args.set)
    build.prepare(sc, args.file)  # reject a bad scenario before any worker starts
    names = [n.strip() for n in args.features.split(",") if n.strip()]
    for n in names:
        parse_feature_spec(n)
    noises = list(args.noise)  # finite, bounded (legvs.cli.options)
    starts = None
    if args.starts is not None:
        from legvs.runs.jobs import read_starts

        starts = read_starts(args.starts)
    runs = args.runs if args.runs is not None else (len(starts) if starts else None)
    if runs is None:
        raise LegvsError("--runs: expected the number of random starts (or --starts FILE)")
    from legvs.records.files import resumable_folder

    out = (
        Path(args.out)
        if args.out
        else resumable_folder(Path("runs"), f"{sc.name}-sweep-{args.seed}")
    )
    bar = Progress(f"sweep {sc.name}", args.quiet, unit="runs")
    dask = None
    if args.executor == "dask" or args.scheduler or args.scheduler_file:
        import logging

        from legvs.runs.cluster import DaskOptions

        logging.getLogger("distributed").setLevel(logging.CRITICAL)  # failures: one line below
        dask = DaskOptions(args.scheduler, args.scheduler_file, retries=args.retries,
                           dashboard=args.dashboard)  # fmt: skip
    try:
        rows = sweep.run_sweep(
            sc, out, runs, names, noises, args.seed, args.workers, args.executor, None,
            lambda k, n: bar(k - 1, max(n, 1)), starts, dask=dask,
        )  # fmt: skip
    except sweep.SweepFault as exc:  # the machines, not the input: resumable
        bar.done()
        print(
            f"legvs sweep: {one_line(str(exc))}; the finished rows are in {out}/sweep.csv; run "
            "the same command again to resume",
            file=sys.stderr,
        )
        return EXIT_FAILED
    except KeyboardInterrupt:
        bar.done()
        print(
            f"legvs sweep: interrupted; the finished rows are in {out}/sweep.csv; run the "
            "same command again to resume",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    except BrokenProcessPool:  # a worker was killed (SIGKILL, out of memory)
        bar.done()
        print(
            f"legvs sweep: a worker process died; the finished rows are in {out}/sweep.csv; "
            "run the same command again to resume",
            file=sys.stderr,
        )
        return EXIT_FAILED
    bar.done()
    print(summary_markdown(sweep.summarize(rows)))
    print(f"written    {out}/ (sweep.csv, summary.md, summary.json)")
    return 0


def cmd_validate(args: argparse.Namespace) -> int:
    """``legvs validate FILE...``: exit 0 when every file is valid, else 2."""
    from legvs.runs import build

    status = 0
    for path in args.files:
        try:
            sc = _load(path, args.set)
            build.prepare(sc, path)
            print(f"{path}: ok ({sc.backend}, {sc.features.set})")
        except LegvsError as exc:
            print(f"legvs: {one_line(str(exc))}", file=sys.stderr)
            status = EXIT_INVALID
    return status


class _Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Shows the defaults that are values (not None, False or an empty list, which the help
    text words itself), keeps the descriptions' line breaks."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        if action.default in (None, False, []) or "default" in (action.help or ""):
            return action.help
        return super()._get_help_string(action)


def build_parser() -> argparse.ArgumentParser:
    """The ``legvs`` argument parser (every argument documented, defaults shown)."""
    from legvs.cli import options as opts
    from legvs.sim.base import BACKENDS

    parser = opts.Parser(
        prog="legvs",
        description="Image-moment visual servoing with Legendre and geometric moments.",
        epilog="Exit status: 0 converged (or valid), 1 ran but did not converge, 2 invalid "
        "input, 3 internal failure, 130 interrupted.",
        formatter_class=_Formatter,
    )
    parser.add_argument("--version", action="version", version=f"legvs {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sets = sorted(FEATURE_SETS)
    p = sub.add_parser(
        "features",
        help="evaluate feature sets (s, s*, L, L*) on JSON requests",
        description="Read one JSON request object (or an array of them) on stdin and print "
        "the response(s) on stdout. Request: {set, kind, points, plane, desired: {points, "
        "plane, z}, options}. See docs/features-cli.md.",
        formatter_class=_Formatter,
    )
    p.add_argument(
        "--json", action="store_true", required=True, help="JSON in, JSON out (the only format)"
    )
    p.set_defaults(func=cmd_features)

    p = sub.add_parser(
        "run",
        help="run a scenario and record it",
        description="Run a scenario headless; print a summary; write "
        "summary.json, trajectory.npz/.csv, scenario.yaml, plots (and videos) "
        "into the output directory (default runs/<scenario>-<features>-<time>/).",
        epilog="Exit status: 0 converged, 1 not converged, 2 invalid input, 3 failed, "
        "130 interrupted.",
        formatter_class=_Formatter,
    )
    p.add_argument("file", help="scenario YAML file (docs/scenarios.md)")
    p.add_argument(
        "--features",
        help=f"feature set, one of {sets}, optionally with options: "
        "NAME:key=value[:key=value] (e.g. geometric:invariants=pxpy); default: the "
        "scenario's features.set",
    )
    p.add_argument(
        "--backend", choices=sorted(BACKENDS), help="simulator (default: the scenario's)"
    )
    p.add_argument("--out", help="output directory (default: the scenario's output.directory)")
    opts.add_set_option(p)
    p.add_argument(
        "--video",
        action="store_true",
        help="write camera.mp4 (the camera's frames, annotated), camera_raw.mp4 (the frames "
        "as measured, for replays) and arm.mp4 (mujoco)",
    )
    p.add_argument(
        "--view", action="store_true", help="open MuJoCo's interactive viewer (needs a display)"
    )
    from legvs.cli.recording import add_arguments as add_recordings

    add_recordings(p)
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser(
        "compare",
        help="run a scenario with several feature sets, overlaid",
        description="Run the same scenario (same noise seed) with each feature "
        "set; write comparison.png/.pdf, comparison.md and comparison.json.",
        formatter_class=_Formatter,
    )
    p.add_argument("file", help="scenario YAML file")
    p.add_argument(
        "--features",
        default="legendre,geometric",
        help=f"comma-separated feature specs (sets: {sets})",
    )
    p.add_argument("--out", help="output directory (default runs/<scenario>-compare-<time>/)")
    opts.add_set_option(p)
    add_recordings(p)  # FILE-<set>.rrd, DIR-<set>: one per feature set
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser(
        "sweep",
        help="many random starts x feature sets x noise levels",
        description="Run the scenario from --runs random starts (within its sweep ranges) for "
        "each feature set and noise level, in parallel; write sweep.csv (one row a run), "
        "summary.md and summary.json. Rerunning the same command resumes an interrupted sweep.",
        formatter_class=_Formatter,
    )
    p.add_argument("file", help="scenario YAML file")
    p.add_argument(
        "--runs",
        type=opts.integer(1, opts.MAX_RUNS),
        help="random starts (with --starts: the first RUNS)",
    )
    p.add_argument(
        "--starts",
        metavar="CSV",
        help="run these starts instead of random ones: a CSV with the columns tx_m, ty_m, tz_m, "
        "roll_deg, pitch_deg, yaw_deg (another sweep's sweep.csv: its runs' starts)",
    )
    p.add_argument(
        "--features", default="legendre,geometric", help=f"comma-separated specs (sets: {sets})"
    )
    p.add_argument(
        "--noise",
        type=opts.numbers(0.0, opts.MAX_NOISE_PX),
        default="0",
        help="comma-separated pixel sigmas, e.g. 0,0.5,1",
    )
    p.add_argument(
        "--seed",
        type=opts.integer(*opts.SEED_RANGE),
        default=0,
        help="base seed (run i: SeedSequence([S, i]))",
    )
    p.add_argument(
        "--workers",
        type=opts.integer(1, opts.MAX_WORKERS),
        default=2,
        help="parallel workers (local processes or a LocalCluster; a Dask scheduler's batches "
        "follow its threads)",
    )
    p.add_argument(
        "--executor", default="processes", choices=["processes", "dask"], help="where runs execute"
    )
    p.add_argument("--scheduler", help="Dask scheduler address (default: a LocalCluster)")
    p.add_argument(
        "--scheduler-file",
        metavar="JSON",
        help="connect to the Dask scheduler named in this file (dask scheduler --scheduler-file)",
    )
    p.add_argument(
        "--retries",
        type=int,
        default=0,
        help="Dask: submit a cell again this many times after it killed its worker or failed "
        "for a reason of its machine",
    )
    p.add_argument(
        "--dashboard",
        nargs="?",
        const=":8787",
        metavar="ADDRESS",
        help="Dask: serve the LocalCluster's dashboard (default :8787), or print the "
        "scheduler's link",
    )
    p.add_argument(
        "--quiet", action="store_true", help="no progress (a bar on a terminal, else a line "
        "every few seconds)"
    )  # fmt: skip
    p.add_argument("--out", help="output directory (default runs/<scenario>-sweep-<seed>)")
    opts.add_set_option(p)
    p.set_defaults(func=cmd_sweep)

    from legvs.cli.basin import add_parser as add_basin

    add_basin(sub)

    p = sub.add_parser(
        "validate",
        help="check scenario files without running them",
        description="Parse and check each file (schema, ranges, reachability "
        "of the desired and start poses). Exit 0 if all are valid, else 2.",
        formatter_class=_Formatter,
    )
    p.add_argument("files", nargs="+", help="scenario YAML files")
    opts.add_set_option(p)
    p.set_defaults(func=cmd_validate)

    from legvs.cli import detect  # legvs detect (images, videos, cameras)

    detect.add_parser(sub)
    from legvs.cli import replay  # legvs replay (a bag's frames through the servo)

    replay.add_parser(sub)
    from legvs.cli import bridge  # legvs bridge (a live ROS 2 robot over Zenoh)

    bridge.add_parser(sub)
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
    if args.command not in (
        "run",
        "compare",
        "sweep",
        "basin",
        "replay",
        "bridge",
    ):  # servo commands
        return int(args.func(args))
    from legvs.core.kernel import compiling

    quiet = getattr(args, "quiet", False)  # --quiet: no progress and no compile notes
    with compiling((lambda name: None) if quiet else _compiling_note) as log:
        try:
            return int(args.func(args))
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
