"""``legvs features --json``: feature sets on JSON requests (the protocol:
:mod:`legvs.cli.features_json`, ``docs/features-cli.md``)."""

from __future__ import annotations

import argparse

from legvs.cli import options as opts

NAME = "features"
#: Not a servo command: the dispatch prints no compile notes.
COMPILES = False


def main(args: argparse.Namespace) -> int:
    """``legvs features --json``: requests on stdin, responses on stdout."""
    from legvs.cli.features_json import serve

    return serve()


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``legvs features`` on the CLI's subparsers."""
    p = subparsers.add_parser(
        NAME,
        help="evaluate feature sets (s, s*, L, L*) on JSON requests",
        description="Read one JSON request object (or an array of them) on stdin and print "
        "the response(s) on stdout. Request: {set, kind, points, plane, desired: {points, "
        "plane, z}, options}. See docs/features-cli.md.",
        formatter_class=opts.HelpFormatter,
    )
    p.add_argument(
        "--json", action="store_true", required=True, help="JSON in, JSON out (the only format)"
    )
