"""Sweeps: one scenario from many random starts, for several feature sets and noise levels.

Run ``i`` has the seed ``SeedSequence([S, i])``: it fixes the start (the scenario's start
plus uniform offsets within ``sweep.translation_range`` and ``sweep.rotation_range_deg``,
redrawn until the target is in view) and the image noise, so every feature set and noise
level sees the same starts (paired comparisons) and any row can be replayed alone with
``legvs run FILE --set start.translation=[...] --set start.rpy_deg=[...] --set noise.seed=...``.

Rows are appended to ``sweep.csv`` as soon as each run ends, so an interrupted sweep keeps
them, and running the same command again only runs the missing ``(run, features, noise)``
cells. Runs execute on local processes, or on a Dask cluster (``executor="dask"``:
:mod:`legvs.runs.cluster`); the rows do not depend on the executor. Every worker process is
set up once (:func:`legvs.runs.jobs.install`: the client's versions, the scenario's files as
bytes, BLAS on one thread), and a cell that fails for a reason of its machine stops the
sweep with a :class:`~legvs.runs.jobs.SweepFault` instead of becoming a row
(:func:`run_task`).
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from legvs.core.stats import wilson_interval
from legvs.errors import InputError, quote
from legvs.features.registry import parse_feature_spec
from legvs.output.report import summary_markdown
from legvs.records import files as records
from legvs.records.files import FolderLock
from legvs.records.signals import ignore_stop_signals
from legvs.records.table import Appender, TableRead, read_table, write_table
from legvs.runs.jobs import (
    COLUMNS,
    FILE_KEYS,
    START_COLUMNS,
    Job,
    Start,
    SweepFault,
    TaskContext,
    cell_name,
    install,
    installed,
    localized,
    machine_fault,
    one_thread,
    plan,
    task_context,
    task_files,
)
from legvs.scenario.spec import Scenario, from_mapping, recorded_mapping, to_mapping

if TYPE_CHECKING:
    from legvs.runs.cluster import DaskOptions

EXECUTORS: tuple[str, ...] = ("processes", "dask")


def _parse_row(raw: dict[str, str]) -> dict[str, Any]:
    """One ``sweep.csv`` record with its numbers parsed (an empty number reads as NaN)."""
    row: dict[str, Any] = dict(raw)
    for c in ("run", "seed", "iterations"):
        row[c] = int(row[c])
    for c in (*COLUMNS[3:10], *COLUMNS[13:18]):
        row[c] = float(row[c]) if row[c] != "" else float("nan")
    row["goal_iteration"] = int(row["goal_iteration"]) if row["goal_iteration"] else None
    row["goal_time_s"] = float(row["goal_time_s"]) if row["goal_time_s"] else float("nan")
    if row["converged"] not in ("True", "False"):
        raise ValueError(f"converged: expected True or False, got {row['converged']!r}")
    row["converged"] = row["converged"] == "True"
    return row


#: The columns of a table written before rows carried the iterations to the goal: it is
#: read with those unknown (None), and rewritten with :data:`COLUMNS` before rows are added.
LEGACY_COLUMNS: tuple[str, ...] = tuple(
    c for c in COLUMNS if c not in ("goal_iteration", "goal_time_s")
)


def _legacy(path: Path) -> bool:
    """Whether the table at ``path`` has the header :data:`LEGACY_COLUMNS`."""
    try:
        with path.open(encoding="utf-8", newline="") as fh:
            return fh.readline().rstrip("\r\n") == ",".join(LEGACY_COLUMNS)
    except (OSError, UnicodeDecodeError):
        return False


def _parse_legacy(raw: dict[str, str]) -> dict[str, Any]:
    return _parse_row({**raw, "goal_iteration": "", "goal_time_s": ""})


def _read(path: Path) -> TableRead:
    if _legacy(path):
        return read_table(path, LEGACY_COLUMNS, _parse_legacy, _key)
    return read_table(path, COLUMNS, _parse_row, _key)


def read_rows(path: Path) -> list[dict[str, Any]]:
    """Rows of a ``sweep.csv`` (numbers parsed), each cell once (see :mod:`legvs.records.table`).

    A torn last line (a run killed while appending: no line break after it) is dropped;
    duplicated cells keep their first row; empty numbers (a run that stopped before its
    first iteration) are NaN.

    Raises:
        InputError: a damaged header or any other damaged record, naming the file and line.
    """
    return _read(path).rows


def _key(row: dict[str, Any]) -> tuple[int, str, float]:
    return (int(row["run"]), str(row["features"]), float(row["noise_px"]))


def _write_rows(path: Path, rows: Iterable[dict[str, Any]]) -> None:
    write_table(path, COLUMNS, rows)  # atomic: a kill leaves the old table or the new one


def _here(old: dict[str, Any], sc: Scenario, files: dict[str, str]) -> Any:
    """``old``'s scenario mapping with the paths of files whose content matches this
    scenario's files replaced by this scenario's paths."""
    mapping = old.get("scenario")
    if not isinstance(mapping, dict) or old.get("files") is None:
        return mapping
    mapping = {k: dict(v) if isinstance(v, dict) else v for k, v in mapping.items()}
    for section, key in FILE_KEYS:
        name = f"{section}.{key}"
        if name in files and old["files"].get(name) == files[name] and section in mapping:
            mapping[section][key] = getattr(getattr(sc, section), key)
    return mapping


def _read_meta(path: Path) -> dict[str, Any] | None:
    """The ``sweep.json`` of a folder, or None; a damaged one is refused in one line."""
    if not path.exists():
        return None
    try:
        old = json.loads(path.read_text(encoding="utf-8"))
    except (ValueError, RecursionError, OSError):  # JSON, UTF-8 and read errors
        raise InputError(
            f"{path}: expected the JSON record of a sweep, got an unreadable file; use "
            "another --out"
        ) from None
    if not isinstance(old, dict):
        raise InputError(f"{path}: expected a JSON object, got {quote(old)}; use another --out")
    return old


def _results(
    jobs: list[Job], executor: str, workers: int, dask: DaskOptions | None, context: TaskContext
) -> Iterable[dict[str, Any]]:
    """Rows of ``jobs`` as their units end, on ``executor``; each worker process gets
    ``context`` once (:func:`legvs.runs.jobs.install`) and runs BLAS on one thread."""
    if executor == "dask":
        from legvs.runs.cluster import DaskOptions, dask_rows

        yield from dask_rows(jobs, workers, dask or DaskOptions(), context, run_task)
        return
    # free-flying noise-free cells run in batches of the compiled loop (legvs.runs.sweep_batch)
    from legvs.runs.sweep_batch import group_jobs

    units = group_jobs(jobs, workers)
    if workers <= 1:
        from threadpoolctl import threadpool_limits

        with threadpool_limits(1):  # as in every worker; the caller's limits come back after
            install(context)
            for unit in units:
                yield from run_task(unit, context.name)
        return
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_init_worker, initargs=(context,))
    try:
        futs = [pool.submit(run_task, unit, context.name) for unit in units]
        for fut in as_completed(futs):
            yield from fut.result()
    except BaseException:  # Ctrl-C, SIGTERM, a closed generator: stop the workers now
        _stop_pool(pool)
        raise
    pool.shutdown()


def run_task(unit: Any, context: str) -> list[dict[str, Any]]:
    """The rows of one unit (a cell or a batch of cells) on a worker where the context
    ``context`` is installed, its files read from their local copies.

    Raises:
        SweepFault: a cell failed for a reason of this machine (an exception other than
            legvs's own, or a ``failed`` run from :data:`~legvs.runs.jobs.MACHINE_FAULTS`):
            no row of the unit is returned, so none is recorded.
        InputError: a worker of other legvs or numpy versions than the client's.
    """
    from legvs.runs.sweep_batch import BatchJob, run_unit

    where = _where()
    paths = installed(context, where)
    one_thread()
    cells = unit.jobs if isinstance(unit, BatchJob) else (unit,)
    cells = tuple(localized(j, paths) for j in cells)
    unit = BatchJob(cells) if isinstance(unit, BatchJob) else cells[0]
    try:
        rows = run_unit(unit)
    except (KeyboardInterrupt, SweepFault):
        raise
    except Exception as exc:  # the cells' own failures are rows; this is the machine's
        named = cell_name(cells[0]) + (f" and {len(cells) - 1} more" if len(cells) > 1 else "")
        raise SweepFault(f"{named} on {where}: {type(exc).__name__}: {exc}") from None
    for job, row in zip(cells, rows, strict=True):
        cause = machine_fault(row)
        if cause is not None:
            raise SweepFault(f"{cell_name(job)} on {where}: {cause}")
    return rows


def _where() -> str:
    """This worker, as a message names it: its Dask address, or host and process id."""
    import os
    import socket
    import sys

    if "distributed" in sys.modules:
        from distributed import get_worker

        try:
            return f"dask worker {get_worker().address}"
        except ValueError:  # not in a Dask worker
            pass
    return f"worker {socket.gethostname()} (pid {os.getpid()})"


def _init_worker(context: TaskContext) -> None:
    """A pool worker: Ctrl-C is its parent's (:func:`ignore_stop_signals`), BLAS runs on one
    thread (the workers already fill the cores: ``reports/speed.md``), and the sweep's
    context is set up (:func:`legvs.runs.jobs.install`)."""
    ignore_stop_signals()
    install(context, _where())


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    """Cancel the queued jobs and end the workers (whose rows are not kept)."""
    processes = list(getattr(pool, "_processes", {}).values())  # no public accessor
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        proc.terminate()
    for proc in processes:
        proc.join(timeout=5)


def run_sweep(
    sc: Scenario,
    out: Path,
    runs: int,
    features: Sequence[str] = ("legendre", "geometric"),
    noises: Sequence[float] = (0.0,),
    seed: int = 0,
    workers: int = 2,
    executor: str = "processes",
    scheduler: str | None = None,
    progress: Callable[[int, int], None] | None = None,
    starts: Sequence[Start] | None = None,
    *,
    dask: DaskOptions | None = None,
    client: Any = None,
) -> list[dict[str, Any]]:
    """Run (or resume) a sweep into ``out``; returns every row, sorted.

    Writes ``sweep.csv`` (one row per run), ``sweep.json`` (scenario, seed and given starts,
    to refuse mixing two different sweeps) and ``summary.md`` / ``summary.json`` (per set
    and noise, for the cells of this request).

    ``starts``: run ``i`` from ``starts[i]`` (:func:`legvs.runs.jobs.read_starts`, e.g. the
    starts of another sweep) instead of a drawn start, as given: a start hidden from a
    rendered first frame is not redrawn, its run reports it. ``runs`` at most their number.

    Where the cells run: ``workers`` local processes, or Dask (``executor="dask"``): the
    scheduler at ``scheduler``, the options ``dask`` (:class:`legvs.runs.cluster.DaskOptions`:
    a scheduler file, retries, the dashboard), or ``client``, a ``dask.distributed.Client``
    or a cluster object (``LocalCluster``, dask-jobqueue's ``SLURMCluster``,
    dask-kubernetes' ``KubeCluster``), which the sweep uses and leaves open
    (``docs/cluster.md``). Rows do not depend on where they ran.

    Raises:
        InputError: bad arguments, a damaged folder, a worker of other versions (exit 2).
        SweepFault: a cell failed for a reason of its machine, or the cluster failed; the
            rows finished are kept and the same call resumes (exit 3).
    """
    if client is not None or scheduler is not None or dask is not None:
        from legvs.runs.cluster import DaskOptions

        executor, base = "dask", dask or DaskOptions()
        dask = dataclasses.replace(base, client=base.client if client is None else client,
                                   scheduler=scheduler or base.scheduler)  # fmt: skip
    if executor not in EXECUTORS:
        raise InputError(f"--executor: expected one of {list(EXECUTORS)}, got {executor!r}")
    if runs < 1:
        raise InputError(f"--runs: expected an integer >= 1, got {runs}")
    if not 0 <= seed < 2**63:  # np.random.SeedSequence takes non-negative integers
        raise InputError(f"--seed: expected an integer in [0, 2^63), got {seed}")
    if starts is not None and runs > len(starts):
        raise InputError(f"--runs: expected at most the {len(starts)} given starts "
                         f"(--starts), got {runs}")  # fmt: skip
    for spec in features:
        parse_feature_spec(spec)  # reject a bad set or option before any run
    if dask is not None:
        dask.check()
    with FolderLock(out, "sweep folder"):  # one writer: a second sweep here is refused
        return _run_locked(sc, out, runs, features, noises, seed, workers, executor, dask,
                           progress, starts)  # fmt: skip


def _run_locked(
    sc: Scenario,
    out: Path,
    runs: int,
    features: Sequence[str],
    noises: Sequence[float],
    seed: int,
    workers: int,
    executor: str,
    dask: DaskOptions | None,
    progress: Callable[[int, int], None] | None,
    starts: Sequence[Start] | None,
) -> list[dict[str, Any]]:
    # A row depends only on the scenario, the seed and its (run, features, noise) key, so a
    # folder can be resumed, or extended with more runs, sets or noise levels, as long as
    # the scenario and the seed are the same.
    files = {f.key: f.sha256 for f in task_files(sc)}
    given = None if starts is None else [[*t, *r] for t, r in starts[:runs]]
    meta = {"scenario": to_mapping(sc), "seed": seed, "files": files, "starts": given}
    meta_path, table = out / "sweep.json", out / "sweep.csv"
    old = _read_meta(meta_path)
    if old is not None:
        try:  # through today's schema, so that a key added since (with its default) matches
            same = from_mapping(recorded_mapping(_here(old, sc, files)), str(meta_path)) == sc
        except InputError:
            same = False
        if not same or old.get("seed") != seed:
            raise InputError(
                f"{out}: expected the same scenario and seed to resume or extend a sweep, got "
                "different ones; use another --out"
            )
        kept = old.get("starts")  # drawn (None), or given: the same first runs
        if (kept is None) != (given is None) or (
            given is not None and kept[: len(given)] != given[: len(kept)]
        ):
            raise InputError(
                f"{out}: expected the same starts (--starts) to resume or extend a sweep, "
                "got different ones; use another --out"
            )
        if given is not None and len(kept) > len(given):
            meta["starts"] = kept  # a shorter request keeps the record of every run's start
    found = _read(table).rows
    if given is not None:  # each finished row carries its start: it must be the one given
        for row in found:
            at = [float(row[c]) for c in START_COLUMNS]
            if row["run"] < len(given) and at != given[row["run"]]:
                raise InputError(
                    f"{table}: expected run {row['run']} to start at {given[row['run']]} "
                    f"(--starts), got a row that started at {at}; use another --out"
                )
    records.write_json(meta_path, meta)
    done = {_key(r) for r in found}
    jobs = [j for j in plan(sc, runs, features, noises, seed, starts) if j.key not in done]
    rows = run_table(table, jobs, executor, workers, None, progress, dask=dask)
    wanted = {(i, f, float(x)) for i in range(runs) for f in features for x in noises}
    rows = [r for r in rows if _key(r) in wanted]  # this request's cells only
    summary = summarize(rows)
    records.write_json(out / "summary.json", summary)
    records.write_text(out / "summary.md", summary_markdown(summary))
    return rows


def run_table(
    table: Path,
    jobs: Sequence[Job],
    executor: str = "processes",
    workers: int = 2,
    scheduler: str | None = None,
    progress: Callable[[int, int], None] | None = None,
    *,
    dask: DaskOptions | None = None,
) -> list[dict[str, Any]]:
    """Run the cells of ``jobs`` missing from the CSV ``table``; returns all its rows, sorted.

    A torn last row and duplicates are dropped first; each row is appended as soon as its
    run ends (resumable); a cell requested twice runs once; the table is rewritten sorted,
    atomically. The caller holds the folder's lock. ``scheduler``, ``dask``: as in
    :func:`run_sweep`.

    Raises:
        SweepFault: as :func:`run_sweep`; the rows appended so far stay.
    """
    if scheduler is not None:
        from legvs.runs.cluster import DaskOptions

        dask = dataclasses.replace(dask or DaskOptions(), scheduler=scheduler)
    found = _read(table)
    # drop a torn last row and duplicates first; an older table gets today's columns
    if not found.clean or not table.exists() or _legacy(table):
        _write_rows(table, sorted(found.rows, key=_key))
    done = {_key(r) for r in found.rows}
    todo = list({j.key: j for j in jobs if j.key not in done}.values())
    context = task_context({id(j.scenario): j.scenario for j in todo}.values())
    with Appender(table, COLUMNS) as rows_out:
        for k, row in enumerate(_results(todo, executor, workers, dask, context)):
            if row["status"] == "interrupted":  # a run in this process saw the Ctrl-C:
                raise KeyboardInterrupt  # stop; that cell runs again on resume
            rows_out.add(row)  # a row on disk as soon as its run ends: resumable
            if progress is not None:
                progress(k + 1, len(todo))
    rows = sorted(read_rows(table), key=_key)
    _write_rows(table, rows)
    return rows


def summarize(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (features, noise): runs, convergence rate with its 95 % Wilson interval
    (:func:`legvs.core.stats.wilson_interval`), final-error percentiles, velocity noise, and
    the iterations and simulated time [s] to reach the goal for good
    (:meth:`legvs.loop.trajectory.Trajectory.goal_iteration`) over the runs that did."""
    groups: dict[tuple[str, float], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["features"], r["noise_px"]), []).append(r)
    out = []
    for (f, sigma), rs in sorted(groups.items()):
        et = np.array([r["final_translation_error_m"] for r in rs], dtype=float)
        er = np.array([r["final_rotation_error_deg"] for r in rs], dtype=float)
        vl = np.array([r["velocity_noise_linear_m_s"] for r in rs], dtype=float)
        va = np.array([r["velocity_noise_angular_rad_s"] for r in rs], dtype=float)

        def pct(a: np.ndarray, q: float) -> float | None:
            a = a[np.isfinite(a)]
            return float(np.percentile(a, q)) if len(a) else None

        # the iterations to reach the goal for good, over the runs that did
        reached = [r for r in rs if r.get("goal_iteration") is not None]
        gi = np.array([r["goal_iteration"] for r in reached], dtype=float)
        gt = np.array([r["goal_time_s"] for r in reached], dtype=float)
        statuses: dict[str, int] = {}
        for r in rs:
            statuses[r["status"]] = statuses.get(r["status"], 0) + 1
        ok = sum(bool(r["converged"]) for r in rs)
        out.append({
            "features": f, "noise_px": sigma, "runs": len(rs),
            "convergence_rate": ok / len(rs),
            "convergence_rate_95ci": list(wilson_interval(ok, len(rs))),
            "median_translation_error_m": pct(et, 50), "p95_translation_error_m": pct(et, 95),
            "median_rotation_error_deg": pct(er, 50), "p95_rotation_error_deg": pct(er, 95),
            "median_velocity_noise_linear_m_s": pct(vl, 50),
            "median_velocity_noise_angular_rad_s": pct(va, 50),
            "median_goal_iteration": pct(gi, 50), "p95_goal_iteration": pct(gi, 95),
            "median_goal_time_s": pct(gt, 50),
            "statuses": statuses,
        })  # fmt: skip
    return out


def replay_args(row: dict[str, Any]) -> list[str]:
    """Arguments of ``legvs run FILE ...`` that replay one row alone."""
    t = [row["tx_m"], row["ty_m"], row["tz_m"]]
    r = [row["roll_deg"], row["pitch_deg"], row["yaw_deg"]]
    sets = [
        f"start.translation={t}",
        f"start.rpy_deg={r}",
        f"noise.seed={row['seed']}",
        f"noise.pixel_sigma={row['noise_px']}",
    ]
    return [*(a for s in sets for a in ("--set", s)), "--features", str(row["features"])]
