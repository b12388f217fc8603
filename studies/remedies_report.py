"""Measure the remedies for legendre's false equilibria -> reports/false-equilibria.md's tables.

    python scripts/remedies_report.py [--runs 200] [--noise-runs 100] [--workers 2]

1. Box sweeps (seed 99, noise-free, the setting of scripts/basin_report.py): share of runs
   that reach the goal pose from uniform starts in the boxes A (+-(0.12, 0.12, 0.2)
   m, +-(20, 20, 40) deg) and B (+-(0.2, 0.2, 0.3) m, +-(30, 30, 90) deg), for legendre with
   each choice of L^ (mean, desired, current), an adaptive gain, other shift factors, and the
   redundant sets; quadrilateral and square.
2. The paper's claims for ``legendre-redundant`` against ``legendre``: claim 1 (the decrease
   of the first six features against ``e(0) exp(-lambda t)`` from the sim_quad / sim_square
   starts, noise-free), claim 2 (the square, box A), claim 3 (noise sweeps of
   scripts/reproduce_paper.py at sigma 0.5 and 1 px: median final errors and velocity noise
   against both geometric sets).

Prints Markdown; every number of reports/false-equilibria.md comes from one run of it.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import time
from pathlib import Path

import numpy as np

from legvs import (
    load_scenario,
    prepare,
    run_sweep,
    scenario_from_mapping,
    simulate,
    summarize_sweep,
    sweep_summary_markdown,
)
from studies.basin_report import BOXES, scenario
from studies.paper import exponential_deviation, noise_scenario
from studies.stats import percent, rate_with_interval, status_counts

ROOT = Path(__file__).resolve().parents[1]  # the repository
RED = "legendre-redundant"
VARIANTS = (  # label, feature spec, scenario overrides
    ("legendre, L^ mean (default)", "legendre", []),
    ("legendre, L^ desired", "legendre", ["control.interaction=desired"]),
    ("legendre, L^ current", "legendre", ["control.interaction=current"]),
    ("legendre, adaptive gain", "legendre", ["control.gain={l0: 1, linf: 0.2, slope: 5}"]),
    ("legendre, rho = sigma = 0.05", "legendre:rho=0.05:sigma=0.05", []),
    ("legendre, rho = sigma = 0.3", "legendre:rho=0.3:sigma=0.3", []),
    ("legendre-redundant (8 features)", RED, []),
    ("legendre-redundant:extra=3 (9 features)", f"{RED}:extra=3", []),
    ("legendre-redundant, L^ desired", RED, ["control.interaction=desired"]),
    ("legendre + visibility guard (20 px)", "legendre", ["control.visibility_margin=20"]),
    ("legendre-redundant + visibility guard (20 px)", RED, ["control.visibility_margin=20"]),
    ("geometric", "geometric", []),
    ("geometric:invariants=pxpy", "geometric:invariants=pxpy", []),
)  # fmt: skip


def box_row(target: str, label: str, box: str, rows: list[dict]) -> str:
    """One row of the box table: the shares of ``rows`` that reach the goal pose (with its
    interval), end at a false equilibrium, lose the target, or end otherwise."""
    st = status_counts(rows)
    n = len(rows)
    other = n - sum(st.get(k, 0) for k in ("converged", "false_equilibrium", "target_lost"))
    return (
        f"| {target} | {label} | {box} | {rate_with_interval(st.get('converged', 0), n)} | "
        f"{percent(st.get('false_equilibrium', 0), n)} | "
        f"{percent(st.get('target_lost', 0), n)} | {percent(other, n)} |"
    )


def boxes(out: Path, runs: int, workers: int) -> list[str]:
    """The box sweeps of every variant (module docstring, 1.)."""
    lines = [
        "| target | variant | box | reach the goal pose [95 % interval] | false equilibria "
        "| target lost | other |",
        "|---|---|---|---|---|---|---|",
    ]
    for target in ("quadrilateral", "square"):
        for label, spec, extra in VARIANTS:
            if target == "square" and not spec.startswith("legendre"):
                continue
            for box in BOXES:
                sc = scenario(target, box, extra)
                key = hashlib.sha1(repr((spec, *extra)).encode()).hexdigest()[:8]
                tag = f"{target}-{box}-{key}"
                rows = run_sweep(sc, out / tag, runs, (spec,), (0.0,), 99, workers)
                lines.append(box_row(target, label, box, rows))
                print(lines[-1], flush=True)
    return lines


def claim1() -> list[str]:
    """Claim 1 for ``legendre`` and the redundant set (module docstring, 2.)."""
    lines = [
        "| run | set | status | iterations | dev (first six features) |",
        "|---|---|---|---|---|",
    ]
    for stem, f in (("sim-quad", "sim_quad.yaml"), ("sim-square", "sim_square.yaml")):
        for spec in ("legendre", RED):
            sc = load_scenario(ROOT / "scenarios" / f, ["noise.pixel_sigma=0", "output.plots=false",
                                               f"features.set={spec}"])  # fmt: skip
            tr = simulate(prepare(sc))
            six = dataclasses.replace(tr, error=tr.error[:, :6])
            dev = exponential_deviation(six, float(sc.control.gain))
            lines.append(
                f"| {stem} noise-free | {spec} | {tr.status} | {tr.iterations} | {dev:.3f} |"
            )
            print(lines[-1], flush=True)
    return lines


def claim3(out: Path, runs: int, workers: int) -> list[str]:
    """Claim 3: the noise sweeps at 0.5 and 1 px (module docstring, 2.)."""
    sets = ("legendre", RED, "geometric:invariants=pxpy", "geometric")
    sc = scenario_from_mapping(noise_scenario("quadrilateral", 600), "noise-quadrilateral")
    rows = run_sweep(sc, out / "noise", runs, sets, (0.5, 1.0), 2012, workers)
    table = sweep_summary_markdown(summarize_sweep(rows))
    print(table, flush=True)
    return table.splitlines()


def main(argv: list[str] | None = None) -> int:
    """``python scripts/remedies_report.py``: print the tables."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--noise-runs", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=str(ROOT / "runs" / "remedies"))
    args = ap.parse_args(argv)
    out = Path(args.out)
    t0 = time.perf_counter()
    md = ["### Box sweeps", "", *boxes(out, args.runs, args.workers), ""]
    md += ["### Claim 1", "", *claim1(), ""]
    md += ["### Claim 3 (quadrilateral, noise)", "", *claim3(out, args.noise_runs, args.workers)]
    print("\n".join(md))
    print(f"\nelapsed {time.perf_counter() - t0:.0f} s ({np.__name__} {np.__version__})")
    return 0
