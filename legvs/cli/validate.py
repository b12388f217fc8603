"""``legvs validate FILE...``: check scenarios (schema, ranges, reachability) without running
them: everything a run does before its first iteration (:func:`legvs.runs.build.prepare`)."""

from __future__ import annotations

import argparse
import sys

from legvs.cli import options as opts
from legvs.cli.console import EXIT_INVALID, one_line
from legvs.errors import LegvsError

NAME = "validate"
#: Not a servo command: the dispatch prints no compile notes.
COMPILES = False


def main(args: argparse.Namespace) -> int:
    """``legvs validate FILE...``: exit 0 when every file is valid, else 2."""
    from legvs.runs import build
    from legvs.scenario import spec

    status = 0
    for path in args.files:
        try:
            sc = spec.load(path, args.set)
            build.prepare(sc, path)
            print(f"{path}: ok ({sc.backend}, {sc.features.set})")
        except LegvsError as exc:
            print(f"legvs: {one_line(str(exc))}", file=sys.stderr)
            status = EXIT_INVALID
    return status


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``legvs validate`` on the CLI's subparsers."""
    p = subparsers.add_parser(
        NAME,
        help="check scenario files without running them",
        description="Parse and check each file (schema, ranges, reachability "
        "of the desired and start poses). Exit 0 if all are valid, else 2.",
        formatter_class=opts.HelpFormatter,
    )
    p.add_argument("files", nargs="+", help="scenario YAML files")
    opts.add_set_option(p)
