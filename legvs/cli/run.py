"""``legvs run FILE``: run a scenario, print a summary, write ``summary.json``, the time
series, the resolved scenario and plots (and videos) into the output directory."""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from legvs.cli import options as opts
from legvs.cli.console import Progress, exit_code
from legvs.features.registry import FEATURE_SETS

if TYPE_CHECKING:
    from legvs.runs import execute
    from legvs.scenario.spec import Scenario
    from legvs.sim.base import Backend

NAME = "run"
#: The dispatch says what this command compiled (a servo command).
COMPILES = True


def run_one(
    sc: Scenario,
    source: str,
    directory: Path | None,
    video: bool,
    sinks: Sequence[Callable[[Backend], execute.FrameSink]] = (),
    quiet: bool = False,
    label: str = "",
) -> execute.RunResult:
    """Prepare ``sc`` (read from ``source``), run it with a progress line (``label`` before
    its name) and write its record into ``directory`` (default: the scenario's, else
    :func:`~legvs.runs.execute.default_directory`)."""
    from legvs.runs import build, execute

    exp = build.prepare(sc, source)
    bar = Progress(f"{label}{exp.name}/{exp.feature_spec}", quiet)
    try:
        return execute.execute(exp, directory or execute.default_directory(exp), bar, video, sinks)
    finally:
        bar.done()


def main(args: argparse.Namespace) -> int:
    """``legvs run FILE``."""
    from legvs.cli.console import print_summary
    from legvs.scenario import spec

    sc = spec.load(args.file, args.set, features=args.features, backend=args.backend, out=args.out)
    sinks = []
    if args.view:
        from legvs.output.viewer import prepare_viewer, viewer_sink

        prepare_viewer(sc.backend)
        sinks.append(viewer_sink())
    from legvs.cli.recording import Recordings  # --bag, --rerun

    with Recordings(args, sc) as rec:
        res = rec.finish(run_one(sc, args.file, None, args.video, [*sinks, *rec.sinks], args.quiet))
    print_summary(res.summary, res.directory)
    return exit_code(str(res.summary["status"]))


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``legvs run`` on the CLI's subparsers."""
    from legvs.sim.base import BACKENDS

    sets = sorted(FEATURE_SETS)
    p = subparsers.add_parser(
        NAME,
        help="run a scenario and record it",
        description="Run a scenario headless; print a summary; write "
        "summary.json, trajectory.npz/.csv, scenario.yaml, plots (and videos) "
        "into the output directory (default runs/<scenario>-<features>-<time>/).",
        epilog="Exit status: 0 converged, 1 not converged, 2 invalid input, 3 failed, "
        "130 interrupted.",
        formatter_class=opts.HelpFormatter,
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
