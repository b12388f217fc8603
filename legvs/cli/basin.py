"""``legvs basin FILE``: basins of attraction (:mod:`legvs.runs.basin`) from the command line."""

from __future__ import annotations

import argparse
from pathlib import Path

from legvs.cli import options as opts
from legvs.cli.console import Progress
from legvs.runs import basin
from legvs.runs.basin import MAX_GRID, MAX_RING_RUNS, MAX_RINGS, MAX_SCALE

NAME = "basin"
#: The dispatch says what this command compiled (a servo command).
COMPILES = True


def main(args: argparse.Namespace) -> int:
    """``legvs basin FILE``: exit 0 when the map is complete."""
    from legvs.runs import build
    from legvs.scenario.spec import load

    sc = load(args.file, args.set)
    build.prepare(sc, args.file)
    names = [n.strip() for n in args.features.split(",") if n.strip()]
    slices = tuple(s.strip() for s in args.slices.split(",") if s.strip())
    plan = basin.BasinPlan(slices, args.grid, args.rings, args.ring_runs, args.scale, args.seed)
    from legvs.records.files import resumable_folder

    out = Path(args.out) if args.out else resumable_folder(Path("runs"), f"{sc.name}-basin")
    bar = Progress(f"basin {sc.name}")
    try:
        basin.run_basin(
            sc, out, names, plan, args.workers, args.executor, args.scheduler,
            lambda k, n: bar(k - 1, max(n, 1), 0.0),
        )  # fmt: skip
    except KeyboardInterrupt:
        bar.done()
        print(f"legvs basin: interrupted; run the same command again to resume ({out})")
        return 130
    bar.done()
    print((out / "summary.md").read_text())
    print(f"written    {out}/ (basin.csv, basin-*.png, rings.png, summary.md, summary.json)")
    return 0


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``legvs basin`` on the CLI's subparsers."""

    p = subparsers.add_parser(
        NAME,
        help="basins of attraction: status heat maps over 2-D slices and rings of starts",
        description="Map where each feature set reaches the goal pose (free-flying camera, "
        "noise-free): a GRID x GRID lattice over each slice of two start offsets "
        f"({', '.join(basin.AXES)}; the others 0), and RING_RUNS random starts at each of RINGS "
        "radii. Axes span +-SCALE x the scenario's sweep ranges. Writes basin.csv (resumable: "
        "rerun the same command), basin-*.png, rings.png, summary.md/json. See docs/basin.md.",
    )
    p.add_argument("file", help="scenario YAML file (kinematic backend)")
    p.add_argument("--features", default="legendre,geometric", help="comma-separated sets")
    p.add_argument("--slices", default=",".join(basin.DEFAULT_SLICES), help="e.g. tx:pitch,tz:yaw")
    p.add_argument(
        "--grid", type=opts.integer(2, MAX_GRID), default=21, help="cells per slice axis"
    )
    p.add_argument("--rings", type=opts.integer(0, MAX_RINGS), default=10, help="radii (0: none)")
    p.add_argument(
        "--ring-runs",
        type=opts.integer(1, MAX_RING_RUNS),
        default=50,
        help="random starts per radius",
    )
    p.add_argument(
        "--scale",
        type=opts.number(0.0, MAX_SCALE, lo_open=True),
        default=1.0,
        help="half-width in sweep ranges",
    )
    p.add_argument(
        "--seed", type=opts.integer(*opts.SEED_RANGE), default=0, help="seed of the ring starts"
    )
    p.add_argument(
        "--workers", type=opts.integer(1, opts.MAX_WORKERS), default=2, help="parallel workers"
    )
    p.add_argument(
        "--executor", default="processes", choices=list(basin.EXECUTORS), help="where runs execute"
    )
    p.add_argument("--scheduler", help="Dask scheduler address (default: a LocalCluster)")
    p.add_argument("--out", help="output directory (default runs/<scenario>-basin)")
    opts.add_set_option(p)
