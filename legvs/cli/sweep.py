"""``legvs sweep FILE``: many random starts x feature sets x noise levels
(:mod:`legvs.runs.sweep`), resumable."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from legvs.cli import options as opts
from legvs.cli.console import EXIT_FAILED, EXIT_INTERRUPTED, Progress, one_line
from legvs.errors import LegvsError
from legvs.features.registry import FEATURE_SETS

NAME = "sweep"
#: The dispatch says what this command compiled (a servo command).
COMPILES = True


def main(args: argparse.Namespace) -> int:
    """``legvs sweep FILE --runs N``."""
    from concurrent.futures.process import BrokenProcessPool

    from legvs.features.registry import parse_feature_spec
    from legvs.output.report import summary_markdown
    from legvs.runs import build, sweep
    from legvs.scenario import spec

    sc = spec.load(args.file, args.set)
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


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``legvs sweep`` on the CLI's subparsers."""
    sets = sorted(FEATURE_SETS)
    p = subparsers.add_parser(
        NAME,
        help="many random starts x feature sets x noise levels",
        description="Run the scenario from --runs random starts (within its sweep ranges) for "
        "each feature set and noise level, in parallel; write sweep.csv (one row a run), "
        "summary.md and summary.json. Rerunning the same command resumes an interrupted sweep.",
        formatter_class=opts.HelpFormatter,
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
