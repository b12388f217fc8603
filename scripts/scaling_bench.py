"""Sweep throughput on this machine: local processes and a Dask cluster of processes.

    python scripts/scaling_bench.py [--runs 200] [--noisy-runs 40] [--repeats 3]

For 1 and 2 local worker processes (``legvs sweep --workers N``) and for a Dask cluster of
1 and 2 ``dask worker`` processes started as separate processes (``legvs.runs.cluster``), the
median over ``--repeats`` of:

- ``batched rows/s``: a noise-free free-flying sweep (quadrilateral, legendre, 600
  iterations, no early stop), whose cells run in batches of the compiled loop;
- ``single rows/s``: the same with 0.5 px noise (one cell per task, the single-run loop);
- ``overhead ms``: wall time per task of a sweep of 1-iteration runs minus nothing (the cost
  of shipping a task and its row: scheduling, pickling, process hops).

Each measurement starts a fresh sweep folder; the cluster is started once per size and its
start-up time is reported apart. Prints a Markdown table (reports/scaling.md).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from legvs.runs import jobs, sweep
from legvs.runs.cluster import DaskProcesses
from legvs.scenario.spec import from_mapping

ROOT = Path(__file__).resolve().parents[1]


def scenario(iterations: int) -> object:
    return from_mapping(
        {
            "backend": "kinematic",
            "target": {"shape": "quadrilateral"},
            "start": {"translation": [0.0, 0.0, -0.1]},
            "control": {"max_iterations": iterations, "feature_tol": 1e-300},
            "sweep": {"translation_range": [0.1, 0.1, 0.2], "rotation_range_deg": [15, 10, 30]},
        },
        "scaling",
    )


def rate(runs: int, noise: float, iterations: int, **kw: object) -> tuple[float, float]:
    """``(rows per second, seconds)`` of one fresh sweep (starts drawn beforehand)."""
    sc = scenario(iterations)
    with tempfile.TemporaryDirectory() as d:
        jobs.plan(sc, runs, ("legendre",), (noise,), 5)  # warm: start draws, imports
        t = time.perf_counter()
        rows = sweep.run_sweep(sc, Path(d), runs, ("legendre",), (noise,), 5, **kw)  # type: ignore[arg-type]
        dt = time.perf_counter() - t
    return len(rows) / dt, dt


def measure(label: str, repeats: int, runs: int, noisy: int, **kw: object) -> dict[str, float]:
    rate(4, 0.0, 10, **kw)  # compile or load kernels in the workers
    b = statistics.median(rate(runs, 0.0, 600, **kw)[0] for _ in range(repeats))
    s = statistics.median(rate(noisy, 0.5, 600, **kw)[0] for _ in range(repeats))
    o = statistics.median(rate(noisy, 0.5, 1, **kw)[1] / noisy for _ in range(repeats))
    res = {"batched_rows_s": b, "batched_it_s": 600 * b, "single_rows_s": s, "overhead_ms": 1e3 * o}
    print(f"{label}: {res}", flush=True)
    return res


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--noisy-runs", type=int, default=40)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    table = {}
    for n in (1, 2):
        table[f"local processes x{n}"] = measure(
            f"processes {n}", args.repeats, args.runs, args.noisy_runs, workers=n
        )
    for n in (1, 2):
        t = time.perf_counter()
        with DaskProcesses(n, env={"PYTHONPATH": str(ROOT)}) as cluster:
            start = time.perf_counter() - t
            res = measure(
                f"dask {n}", args.repeats, args.runs, args.noisy_runs, workers=n,
                executor="dask", scheduler=cluster.address,
            )  # fmt: skip
            table[f"dask scheduler + {n} worker process(es) (start {start:.1f} s)"] = res
    print("| executor | batched rows/s (run-iterations/s) | single-loop rows/s | per-task ms |")
    print("|---|---|---|---|")
    for k, r in table.items():
        print(
            f"| {k} | {r['batched_rows_s']:.0f} ({r['batched_it_s']:,.0f}) | "
            f"{r['single_rows_s']:.1f} | {r['overhead_ms']:.1f} |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
