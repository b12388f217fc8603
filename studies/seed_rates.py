"""Convergence rates that hold on any seed: the free-flying camera on every shipped scenario.

    python scripts/seed_rates.py [--runs 40] [--seeds 11 5 777] [--workers 2] [--out DIR]

For each scenario and feature set, ``legvs sweep SCENARIO --set backend=kinematic --runs N
--seed S --noise 0`` on each seed (the starts drawn from the scenario's own sweep ranges),
then the rate per seed and the pooled rate over all seeds with its 95 % Wilson interval.
Prints a Markdown table (and keeps every sweep's folder under ``--out``). The free-flying
camera measures exact moments, so these are the features' rates, not a renderer's.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

from legvs import rate_text
from studies.stats import statuses_text

ROOT = Path(__file__).resolve().parents[1]  # the repository
SCENARIOS = ("er2", "region", "region_hole", "curve", "image_region", "texture")
FEATURES = "legendre,geometric:invariants=pxpy,geometric,legendre-redundant"


def sweep(scenario: str, seed: int, runs: int, workers: int, out: Path) -> list[dict]:
    """One ``legvs sweep`` (all sets, one seed): its summary rows."""
    folder = out / f"{scenario}-seed{seed}"
    cmd = [sys.executable, "-m", "legvs", "sweep", str(ROOT / "scenarios" / f"{scenario}.yaml")]
    cmd += ["--set", "backend=kinematic", "--runs", str(runs), "--seed", str(seed)]
    cmd += ["--noise", "0", "--features", FEATURES, "--workers", str(workers)]
    cmd += ["--out", str(folder)]
    subprocess.run(cmd, check=True, capture_output=True)
    return json.loads((folder / "summary.json").read_text())


def seed_row(scenario: str, features: str, per_seed: list[dict]) -> str:
    """One row of the table from one set's summary rows, one per seed: the rate of each
    seed, the pooled rate with its interval, and the statuses of the misses."""
    conv = [round(r["convergence_rate"] * r["runs"]) for r in per_seed]
    n = sum(r["runs"] for r in per_seed)
    misses: dict[str, int] = {}
    for r in per_seed:
        for status, count in r["statuses"].items():
            if status != "converged":
                misses[status] = misses.get(status, 0) + count
    each = ", ".join(f"{100 * c / r['runs']:.0f} %" for c, r in zip(conv, per_seed, strict=True))
    miss = statuses_text(misses) or "none"
    return (
        f"| `{scenario}.yaml` | `{features}` | {each} | {rate_text(sum(conv), n)} of {n} | {miss} |"
    )


def main(argv: list[str] | None = None) -> int:
    """``python scripts/seed_rates.py``: print the table of rates per seed."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--seeds", type=int, nargs="+", default=[11, 5, 777])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "seed-rates")
    ap.add_argument("--scenarios", nargs="+", default=list(SCENARIOS))
    args = ap.parse_args(argv)
    seeds = ", ".join(map(str, args.seeds))
    print(f"| scenario | features | per seed ({seeds}; {args.runs} starts each) | "
          "pooled [95 % interval] | misses |")  # fmt: skip
    print("|---|---|---|---|---|")
    for scenario in args.scenarios:
        rows: dict[str, list[dict]] = {}
        for seed in args.seeds:
            for row in sweep(scenario, seed, args.runs, args.workers, args.out):
                rows.setdefault(row["features"], []).append(row)
        for features, per_seed in rows.items():
            print(seed_row(scenario, features, per_seed), flush=True)
    return 0
