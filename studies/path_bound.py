"""Do the arm's paths stay within the bound its measurement allows? Start by start.

    python scripts/path_bound.py [SCENARIO...] [--runs 3] [--seed 11] [--features SETS]
                                 [--starts CSV]

For each scenario and feature set, the rendered arm (``robot.mode: kinematic``, no noise)
and the free-flying camera run from the same starts (run ``i`` of ``legvs sweep --seed S``,
or the rows of a starts file such as an arm sweep's ``sweep.csv``), and
:func:`studies.agreement.compare_paths` bounds the arm's deviation, iteration by
iteration, by (a) the feature floor ``f`` measured at the goal and (b) the measurement
error measured along the path. Prints one Markdown row per start: both statuses, ``f``, the
largest measurement error along the path in units of ``f``, the share of iterations within
each bound, the first iteration from which the floor's bound holds to the end, and the
largest deviation over the measured bound (<= 1: within). "Measured": from the arm's twist
error along the path (its law on its measurement against the law on the exact one, and
the twist its joints did not realise).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from legvs import (
    LegvsError,
    draw_start,
    load_scenario,
    parse_feature_spec,
    read_starts,
    run_seed,
    set_jit,
)
from studies.agreement import PathComparison, compare_paths

ROOT = Path(__file__).resolve().parents[1]  # the repository
SCENARIOS = ("er1", "er2", "region", "region_hole", "curve", "image_region", "texture")


def bound_row(scenario: str, features: str, run: int, c: PathComparison) -> str:
    """One Markdown row of the table (module docstring) for the comparison ``c``."""
    inside_f, inside_m = c.within(), c.within(measured=True)
    outside = np.flatnonzero(~inside_f)
    holds_from = int(outside[-1]) + 1 if len(outside) else 0
    ratio = np.max(c.deviation[1:] / np.maximum(c.bound_measured[1:], 1e-300))
    return (
        f"| {scenario} | `{features}` | {run} | {c.arm.status} | {c.free.status} | "
        f"{c.floor:.1e} | {c.error_parts[:, 0].max() / c.floor:.1f} | "
        f"{100 * inside_f.mean():.0f} % | {holds_from} of {len(inside_f)} | "
        f"{100 * inside_m.mean():.0f} % | {ratio:.2f} |"
    )


def main(argv: list[str] | None = None) -> int:
    """``python scripts/path_bound.py``: print one row per start."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("scenarios", nargs="*", type=Path)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--features", default="legendre,geometric:invariants=pxpy")
    ap.add_argument("--starts", type=Path, help="a starts CSV for one scenario (else the "
                    "sweep's draws)")  # fmt: skip
    args = ap.parse_args(argv)
    set_jit("eager")  # thousands of one-step finite differences: compile them
    paths = args.scenarios or [ROOT / "scenarios" / f"{n}.yaml" for n in SCENARIOS]
    if args.starts is not None and len(paths) != 1:
        ap.error("--starts: expected one scenario (the starts are that scenario's)")
    print("| scenario | features | run | arm | free-flying | floor f | max s error / f | "
          "within f-bound | f-bound holds from | within measured bound | max deviation / "
          "measured bound |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for path in paths:
        sc = load_scenario(path)
        if args.starts is not None:
            starts = read_starts(args.starts)[: args.runs]
        else:
            # as the sweep runs them: a start hidden from the arm's first frame redrawn
            starts = [draw_start(sc, run_seed(args.seed, i), check_frame=True)
                      for i in range(args.runs)]  # fmt: skip
        for features in args.features.split(","):
            name, options = parse_feature_spec(features)
            chosen = [f"features.set={name}", f"features.options={json.dumps(options)}"]
            for i, (t, r) in enumerate(starts):
                at = [f"start.translation={list(t)}", f"start.rpy_deg={list(r)}"]
                try:
                    c = compare_paths(str(path), [*chosen, *at])
                except LegvsError as exc:
                    print(f"| {path.stem} | `{features}` | {i} | {exc} |", flush=True)
                    continue
                print(bound_row(path.stem, features, i, c), flush=True)
    return 0
