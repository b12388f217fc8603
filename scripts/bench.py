"""Benchmarks (not tests): servo-loop throughput.

    python scripts/bench.py [--repeats 5] [--iterations 400] [--json]

``kinematic_it_per_s``: the free-flying servo loop on the paper's four-point quadrilateral
(projection, moments, ``legendre`` features with their exact interaction matrix, servo law,
``exp6`` integration and the per-iteration record), median of ``--repeats`` runs.
The issue's target is >= 12,000 it/s on the 2-core CI machine.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

from legvs.control import ServoLaw
from legvs.features import make_feature_set
from legvs.runner import RunConfig, simulate_kinematic
from legvs.targets import QUADRILATERAL, Target, desired_pose, offset_pose


def kinematic_rate(features: str, iterations: int) -> float:
    tg = Target(QUADRILATERAL)
    T0 = offset_pose(tg, desired_pose(tg), [0.1, -0.1, -0.3], [15, -10, 30])
    # feature_tol 0: never stops early, so every run does exactly `iterations` iterations
    cfg = RunConfig(dt=0.01, max_iterations=iterations, feature_tol=1e-300)
    t = time.perf_counter()
    tr = simulate_kinematic(make_feature_set(features), tg, T0, ServoLaw(), cfg)
    return tr.iterations / (time.perf_counter() - t)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--iterations", type=int, default=400)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    res = {}
    for name in ("legendre", "geometric"):
        kinematic_rate(name, 20)  # warm caches
        rates = [kinematic_rate(name, args.iterations) for _ in range(args.repeats)]
        key = "kinematic_it_per_s" if name == "legendre" else f"kinematic_{name}_it_per_s"
        res[key] = statistics.median(rates)
    if args.json:
        print(json.dumps(res))
    else:
        for k, v in res.items():
            print(f"{k}: {v:,.0f} (median of {args.repeats})")


if __name__ == "__main__":
    main()
