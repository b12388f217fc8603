"""Sweeps: one scenario from many random starts, for several feature sets and noise levels.

Run ``i`` has the seed ``SeedSequence([S, i])``: it fixes the start (the scenario's start
plus uniform offsets within ``sweep.translation_range`` and ``sweep.rotation_range_deg``,
redrawn until the target is in view) and the image noise, so every feature set and noise
level sees the same starts (paired comparisons) and any row can be replayed alone with
``legvs run FILE --set start.translation=[...] --set start.rpy_deg=[...] --set noise.seed=...``.

Rows are appended to ``sweep.csv`` as soon as each run ends, so an interrupted sweep keeps
them, and running the same command again only runs the missing ``(run, features, noise)``
cells. Runs execute on local processes, or on a Dask cluster (``executor="dask"``: the
scheduler at ``scheduler``, or a ``LocalCluster``); the rows do not depend on the executor.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

import numpy as np

from legvs.core.stats import wilson_interval
from legvs.errors import InputError, quote
from legvs.features.registry import parse_feature_spec
from legvs.output.report import summary_markdown
from legvs.records import files as records
from legvs.records.files import FolderLock
from legvs.records.signals import ignore_stop_signals
from legvs.records.table import Appender, TableRead, read_table, write_table
from legvs.runs.jobs import COLUMNS, START_COLUMNS, Job, Start, plan
from legvs.scenario.spec import Scenario, from_mapping, to_mapping

EXECUTORS: tuple[str, ...] = ("processes", "dask")


def _parse_row(raw: dict[str, str]) -> dict[str, Any]:
    """One ``sweep.csv`` record with its numbers parsed (an empty number reads as NaN)."""
    row: dict[str, Any] = dict(raw)
    for c in ("run", "seed", "iterations"):
        row[c] = int(row[c])
    for c in (*COLUMNS[3:10], *COLUMNS[13:18]):
        row[c] = float(row[c]) if row[c] != "" else float("nan")
    if row["converged"] not in ("True", "False"):
        raise ValueError(f"converged: expected True or False, got {row['converged']!r}")
    row["converged"] = row["converged"] == "True"
    return row


def _read(path: Path) -> TableRead:
    return read_table(path, COLUMNS, _parse_row, _key)


def read_rows(path: Path) -> list[dict[str, Any]]:
    """Rows of a ``sweep.csv`` (numbers parsed), each cell once (see :mod:`legvs.records.table`).

    A torn last record (a run killed while appending) is dropped; duplicated cells keep
    their first row; empty numbers (a run that stopped before its first iteration) are NaN.

    Raises:
        InputError: a damaged header or record before the last, naming the file and line.
    """
    return _read(path).rows


def _key(row: dict[str, Any]) -> tuple[int, str, float]:
    return (int(row["run"]), str(row["features"]), float(row["noise_px"]))


def _write_rows(path: Path, rows: Iterable[dict[str, Any]]) -> None:
    write_table(path, COLUMNS, rows)  # atomic: a kill leaves the old table or the new one


#: Scenario keys holding files: a sweep compares their content, not their resolved paths,
#: so that a folder copied to another checkout or machine still resumes.
FILE_KEYS = (("target", "image"), ("camera", "calibration"))


def _file_digests(sc: Scenario) -> dict[str, str]:
    """SHA-256 of each file the scenario reads, by key path."""
    import hashlib

    out = {}
    for section, key in FILE_KEYS:
        path = getattr(getattr(sc, section), key)
        if path is not None:
            out[f"{section}.{key}"] = hashlib.sha256(Path(path).read_bytes()).hexdigest()
    return out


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
    jobs: list[Job], executor: str, workers: int, scheduler: str | None
) -> Iterable[dict[str, Any]]:
    # free-flying noise-free cells run in batches of the compiled loop (legvs.runs.sweep_batch)
    from legvs.runs.sweep_batch import group_jobs, run_unit

    units = group_jobs(jobs, workers)
    if executor == "dask":
        try:
            from dask.distributed import Client, LocalCluster
            from dask.distributed import as_completed as dask_completed
        except ImportError:
            raise InputError(
                "--executor dask: expected the dask extra (pip install -e "
                "'.[dask]'), got no dask.distributed"
            ) from None
        cluster = (
            None
            if scheduler
            else LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
            )
        )
        with Client(scheduler or cluster) as client:
            futures = client.map(run_unit, units, pure=False)
            for fut in dask_completed(futures):
                yield from fut.result()
        if cluster is not None:
            cluster.close()
        return
    if workers <= 1:
        for unit in units:
            yield from run_unit(unit)
        return
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_init_worker)
    try:
        futs = [pool.submit(run_unit, unit) for unit in units]
        for fut in as_completed(futs):
            yield from fut.result()
    except BaseException:  # Ctrl-C, SIGTERM, a closed generator: stop the workers now
        _stop_pool(pool)
        raise
    pool.shutdown()


def _init_worker() -> None:
    """A pool worker: Ctrl-C is its parent's (:func:`ignore_stop_signals`), and BLAS runs
    on one thread, since the workers already fill the cores (a BLAS thread per core in
    each worker oversubscribes them: ``reports/speed.md``)."""
    ignore_stop_signals()
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)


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
) -> list[dict[str, Any]]:
    """Run (or resume) a sweep into ``out``; returns every row, sorted.

    Writes ``sweep.csv`` (one row per run), ``sweep.json`` (scenario, seed and given starts,
    to refuse mixing two different sweeps) and ``summary.md`` / ``summary.json`` (per set
    and noise, for the cells of this request).

    ``starts``: run ``i`` from ``starts[i]`` (:func:`legvs.runs.jobs.read_starts`, e.g. the
    starts of another sweep) instead of a drawn start, as given: a start hidden from a
    rendered first frame is not redrawn, its run reports it. ``runs`` at most their number.
    """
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
    with FolderLock(out, "sweep folder"):  # one writer: a second sweep here is refused
        return _run_locked(sc, out, runs, features, noises, seed, workers, executor, scheduler,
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
    scheduler: str | None,
    progress: Callable[[int, int], None] | None,
    starts: Sequence[Start] | None,
) -> list[dict[str, Any]]:
    # A row depends only on the scenario, the seed and its (run, features, noise) key, so a
    # folder can be resumed, or extended with more runs, sets or noise levels, as long as
    # the scenario and the seed are the same.
    files = _file_digests(sc)
    given = None if starts is None else [[*t, *r] for t, r in starts[:runs]]
    meta = {"scenario": to_mapping(sc), "seed": seed, "files": files, "starts": given}
    meta_path, table = out / "sweep.json", out / "sweep.csv"
    old = _read_meta(meta_path)
    if old is not None:
        try:  # through today's schema, so that a key added since (with its default) matches
            same = from_mapping(_here(old, sc, files), str(meta_path)) == sc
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
    rows = run_table(table, jobs, executor, workers, scheduler, progress)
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
) -> list[dict[str, Any]]:
    """Run the cells of ``jobs`` missing from the CSV ``table``; returns all its rows, sorted.

    A torn last row and duplicates are dropped first; each row is appended as soon as its
    run ends (resumable); a cell requested twice runs once; the table is rewritten sorted,
    atomically. The caller holds the folder's lock.
    """
    found = _read(table)
    if not found.clean or not table.exists():  # drop a torn last row and duplicates first
        _write_rows(table, sorted(found.rows, key=_key))
    done = {_key(r) for r in found.rows}
    todo = list({j.key: j for j in jobs if j.key not in done}.values())
    with Appender(table, COLUMNS) as rows_out:
        for k, row in enumerate(_results(todo, executor, workers, scheduler)):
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
    (:func:`legvs.core.stats.wilson_interval`), final-error percentiles, velocity noise."""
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
