"""``legvs compare FILE``: the same scenario with several feature sets, overlaid."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from legvs.cli import options as opts
from legvs.cli.console import exit_code_of_many
from legvs.cli.run import run_one
from legvs.features.registry import FEATURE_SETS

NAME = "compare"
#: The dispatch says what this command compiled (a servo command).
COMPILES = True


def main(args: argparse.Namespace) -> int:
    """``legvs compare FILE``."""
    from legvs.output.plots import plot_comparison
    from legvs.output.report import comparison_table
    from legvs.records import files as records
    from legvs.scenario import spec

    names = [n.strip() for n in args.features.split(",") if n.strip()]
    base = spec.load(args.file, args.set)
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
            sc = spec.load(args.file, args.set, features=name)
            label = f"compare {i + 1}/{len(names)} "  # runs done, then this run's iterations
            from legvs.cli.recording import Recordings  # --bag, --rerun: one per feature set

            folder = root / records.folder_name(name)
            with Recordings(args, sc, name) as rec:
                res = rec.finish(
                    run_one(sc, args.file, folder, False, rec.sinks, args.quiet, label)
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


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``legvs compare`` on the CLI's subparsers."""
    from legvs.cli.recording import add_arguments as add_recordings

    sets = sorted(FEATURE_SETS)
    p = subparsers.add_parser(
        NAME,
        help="run a scenario with several feature sets, overlaid",
        description="Run the same scenario (same noise seed) with each feature "
        "set; write comparison.png/.pdf, comparison.md and comparison.json.",
        formatter_class=opts.HelpFormatter,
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
