"""What a sweep's client and scheduler cost per cell on this machine (reports/scaling.md).

    python scripts/cluster_bench.py [--rows 20000] [--tasks 2000] [--workers 2]

Prints, one per line:

- ``append``: rows per second appended to a ``sweep.csv`` (``legvs.records.table.Appender``,
  one flushed write per row, as a sweep appends them) and the bytes of a row;
- ``read``: rows per second read back and parsed (``legvs.runs.sweep.read_rows``: what a
  resume reads);
- ``scheduler``: wall time per task of ``--tasks`` no-op tasks submitted at once to a
  ``dask scheduler`` with ``--workers`` ``dask worker`` processes on 127.0.0.1 (submit,
  schedule, run, gather), i.e. the scheduler's cost per task when the cells cost nothing;
- ``cells``: wall time per cell of a sweep of 1-iteration cells with image noise (one task
  each, run through ``legvs.runs.jobs.run_job``) on the same cluster: the cost per task of a
  sweep over the scheduler's, from the client's plan to the row on disk.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from legvs.records.table import Appender, write_table
from legvs.runs import jobs, sweep
from legvs.runs.cluster import DaskProcesses
from legvs.scenario.spec import from_mapping

ROOT = Path(__file__).resolve().parents[1]


def noop(k: int) -> int:
    """A task that costs nothing."""
    return k


def row(k: int) -> dict:
    """A typical ``sweep.csv`` row."""
    return {
        "run": k, "seed": 1234567890123456789, "features": "legendre", "noise_px": 0.5,
        "tx_m": 0.0123456789, "ty_m": -0.0234567891, "tz_m": 0.0456789123,
        "roll_deg": 3.456789123, "pitch_deg": -7.891234567, "yaw_deg": 12.34567891,
        "status": "converged", "converged": True, "iterations": 412,
        "final_feature_error": 9.87654321e-05, "final_translation_error_m": 1.23456789e-05,
        "final_rotation_error_deg": 0.00123456789, "velocity_noise_linear_m_s": 0.000543210987,
        "velocity_noise_angular_rad_s": 0.000987654321, "message": "s reached s* at the goal",
    }  # fmt: skip


def table_rates(n: int) -> None:
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "sweep.csv"
        write_table(path, jobs.COLUMNS, [])
        rows = [row(k) for k in range(n)]
        t = time.perf_counter()
        with Appender(path, jobs.COLUMNS) as out:
            for r in rows:
                out.add(r)
        dt = time.perf_counter() - t
        size = path.stat().st_size
        print(f"append    {n / dt:,.0f} rows/s ({size / n:.0f} B/row, {n} rows)")
        t = time.perf_counter()
        back = sweep.read_rows(path)
        dt = time.perf_counter() - t
        assert len(back) == n
        print(f"read      {n / dt:,.0f} rows/s")


def cluster_rates(tasks: int, workers: int) -> None:
    from dask.distributed import Client

    env = {"PYTHONPATH": os.pathsep.join([str(ROOT), str(ROOT / "scripts")])}
    t = time.perf_counter()
    with DaskProcesses(workers, timeout=120, env=env) as procs:
        print(f"cluster   {workers} workers up in {time.perf_counter() - t:.1f} s")
        with Client(procs.address, timeout=60) as client:
            client.gather(client.map(noop, range(50), pure=False))  # warm
            t = time.perf_counter()
            client.gather(client.map(noop, range(tasks), pure=False))
            dt = time.perf_counter() - t
        print(f"scheduler {1e3 * dt / tasks:.2f} ms per no-op task ({tasks} tasks)")
        sc = from_mapping(
            {"backend": "kinematic", "target": {"shape": "quadrilateral"},
             "control": {"max_iterations": 1}},
            "bench",
        )  # fmt: skip
        n = 200
        with tempfile.TemporaryDirectory() as d:
            sweep.run_sweep(sc, Path(d) / "w", 4, ("legendre",), (0.5,), scheduler=procs.address)
            t = time.perf_counter()
            sweep.run_sweep(sc, Path(d) / "s", n, ("legendre",), (0.5,), scheduler=procs.address)
            dt = time.perf_counter() - t
        print(f"cells     {1e3 * dt / n:.1f} ms per 1-iteration cell ({n} cells, one task each)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=20000)
    ap.add_argument("--tasks", type=int, default=2000)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    table_rates(args.rows)
    cluster_rates(args.tasks, args.workers)


if __name__ == "__main__":
    main()
