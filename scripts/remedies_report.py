"""Measure the remedies for legendre's false equilibria -> reports/false-equilibria.md's tables.

    python scripts/remedies_report.py [--runs 200] [--noise-runs 100] [--workers 2]

1. Box sweeps (seed 99, noise-free, the setting of scripts/basin_report.py): share of runs
   that reach the goal pose from uniform starts in the issue's boxes A (+-(0.12, 0.12, 0.2)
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
from basin_report import BOXES, scenario
from reproduce_paper import exponential_deviation, noise_scenario

from legvs.core.stats import wilson_interval
from legvs.runs import sweep
from legvs.runs.build import prepare
from legvs.runs.execute import simulate
from legvs.scenario.spec import from_mapping, load

ROOT = Path(__file__).resolve().parents[1]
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


def pct(a: int, n: int) -> str:
    return f"{100 * a / n:.1f} %"


def rate(a: int, n: int) -> str:
    """``a`` of ``n`` runs with its 95 % Wilson interval: ``"98.0 % [95-99]"``."""
    lo, hi = wilson_interval(a, n)
    return f"{100 * a / n:.1f} % [{100 * lo:.0f}-{100 * hi:.0f}]"


def boxes(out: Path, runs: int, workers: int) -> list[str]:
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
                rows = sweep.run_sweep(sc, out / tag, runs, (spec,), (0.0,), 99, workers)
                st: dict[str, int] = {}
                for r in rows:
                    st[r["status"]] = st.get(r["status"], 0) + 1
                n = len(rows)
                other = n - sum(
                    st.get(k, 0) for k in ("converged", "false_equilibrium", "target_lost")
                )
                lines.append(
                    f"| {target} | {label} | {box} | {rate(st.get('converged', 0), n)} | "
                    f"{pct(st.get('false_equilibrium', 0), n)} | "
                    f"{pct(st.get('target_lost', 0), n)} | {pct(other, n)} |"
                )
                print(lines[-1], flush=True)
    return lines


def claim1() -> list[str]:
    lines = [
        "| run | set | status | iterations | dev (first six features) |",
        "|---|---|---|---|---|",
    ]
    for stem, f in (("sim-quad", "sim_quad.yaml"), ("sim-square", "sim_square.yaml")):
        for spec in ("legendre", RED):
            sc = load(ROOT / "scenarios" / f, ["noise.pixel_sigma=0", "output.plots=false",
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
    sets = ("legendre", RED, "geometric:invariants=pxpy", "geometric")
    sc = from_mapping(noise_scenario("quadrilateral", 600), "noise-quadrilateral")
    rows = sweep.run_sweep(sc, out / "noise", runs, sets, (0.5, 1.0), 2012, workers)
    summary = sweep.summarize(rows)
    print(sweep.summary_markdown(summary), flush=True)
    return sweep.summary_markdown(summary).splitlines()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--noise-runs", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=str(ROOT / "runs" / "remedies"))
    args = ap.parse_args()
    out = Path(args.out)
    t0 = time.perf_counter()
    md = ["### Box sweeps", "", *boxes(out, args.runs, args.workers), ""]
    md += ["### Claim 1", "", *claim1(), ""]
    md += ["### Claim 3 (quadrilateral, noise)", "", *claim3(out, args.noise_runs, args.workers)]
    print("\n".join(md))
    print(f"\nelapsed {time.perf_counter() - t0:.0f} s ({np.__name__} {np.__version__})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
