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

import csv
import dataclasses
import json
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from legvs.errors import InputError, LegvsError
from legvs.features.registry import parse_feature_spec
from legvs.scenario import Scenario, from_mapping, to_mapping

EXECUTORS: tuple[str, ...] = ("processes", "dask")

COLUMNS: tuple[str, ...] = (
    "run", "seed", "features", "noise_px", "tx_m", "ty_m", "tz_m", "roll_deg", "pitch_deg",
    "yaw_deg", "status", "converged", "iterations", "final_feature_error",
    "final_translation_error_m", "final_rotation_error_deg", "velocity_noise_linear_m_s",
    "velocity_noise_angular_rad_s", "message",
)  # fmt: skip


def run_seed(seed: int, run: int) -> int:
    """The seed of run ``run`` of a sweep seeded with ``seed``."""
    return int(np.random.SeedSequence([seed, run]).generate_state(1)[0])


def draw_start(sc: Scenario, seed: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """A random start (translation [m], rpy [deg]) within the sweep ranges, target in view."""
    from legvs.experiment import _in_view, prepare
    from legvs.targets import offset_pose

    rng = np.random.default_rng(seed)
    t0, r0 = np.array(sc.start.translation), np.array(sc.start.rpy_deg)
    tr, rr = np.array(sc.sweep.translation_range), np.array(sc.sweep.rotation_range_deg)
    at_goal = dataclasses.replace(sc.start, translation=(0.0,) * 3, rpy_deg=(0.0,) * 3)
    base = prepare(dataclasses.replace(sc, start=at_goal)) if sc.backend == "kinematic" else None
    for _ in range(200):
        t = t0 + rng.uniform(-1, 1, 3) * tr
        r = r0 + rng.uniform(-1, 1, 3) * rr
        if base is not None:  # the free-flying camera: prepare's only start check, in view
            T = offset_pose(base.target, base.T_oc_star, t, r)
            if not _in_view(base.intrinsics, base.target, T):
                continue
            return tuple(float(x) for x in t), tuple(float(x) for x in r)
        cand = _with_start(sc, tuple(t), tuple(r))
        try:
            prepare(cand)
        except LegvsError:
            continue  # out of view or unreachable: draw again
        return tuple(float(x) for x in t), tuple(float(x) for x in r)
    raise InputError(
        "sweep: expected start ranges that keep the target in view, got 200 "
        "draws out of view or unreachable"
    )


def _with_start(sc: Scenario, t: tuple[float, ...], r: tuple[float, ...]) -> Scenario:
    data = to_mapping(sc)
    data["start"] = {"translation": list(t), "rpy_deg": list(r), "joints": None}
    return from_mapping(data, sc.name)


@dataclass(frozen=True)
class Job:
    """One cell of a sweep: run ``run`` with one feature set and one noise level."""

    scenario: dict[str, Any]
    run: int
    seed: int
    features: str
    noise_px: float
    translation: tuple[float, ...]
    rpy_deg: tuple[float, ...]

    @property
    def key(self) -> tuple[int, str, float]:
        return (self.run, self.features, self.noise_px)


def velocity_noise(v_c: np.ndarray) -> tuple[float, float]:
    """Norms of the standard deviation of ``v`` and ``w`` over the last 20% of iterations."""
    if len(v_c) < 5:
        return float("nan"), float("nan")
    tail = v_c[int(0.8 * len(v_c)) :]
    sd = tail.std(axis=0)
    return float(np.linalg.norm(sd[:3])), float(np.linalg.norm(sd[3:]))


def run_job(job: Job) -> dict[str, Any]:
    """Run one cell and return its table row (never raises for a failing run)."""
    from legvs.experiment import prepare, simulate

    data = json.loads(json.dumps(job.scenario))
    name, options = parse_feature_spec(job.features)
    data["features"] = {"set": name, "options": {**data["features"]["options"], **options}}
    data["noise"]["pixel_sigma"] = job.noise_px
    data["noise"]["seed"] = job.seed
    data["start"] = {
        "translation": list(job.translation),
        "rpy_deg": list(job.rpy_deg),
        "joints": None,
    }
    sc = from_mapping(data, str(data.get("name") or "sweep"))
    row: dict[str, Any] = {
        "run": job.run,
        "seed": job.seed,
        "features": job.features,
        "noise_px": job.noise_px,
    }
    row.update(zip(COLUMNS[4:10], (*job.translation, *job.rpy_deg), strict=True))
    try:
        tr, _ = simulate(prepare(sc))
    except LegvsError as exc:  # e.g. a feature undefined at the goal (geometric alpha, square)
        row.update(status="undefined", converged=False, iterations=0, message=str(exc))
        for c in COLUMNS[13:18]:
            row[c] = float("nan")
        return row
    s = tr.summary()
    et, er = s["final_translation_error_m"], s["final_rotation_error_deg"]
    ok = (
        et is not None
        and er is not None
        and et < sc.sweep.success_translation_m
        and er < sc.sweep.success_rotation_deg
    )
    vl, va = velocity_noise(tr.v_c)
    row.update(
        status=s["status"],
        converged=bool(ok),
        iterations=s["iterations"],
        final_feature_error=s["final_feature_error"],
        final_translation_error_m=et,
        final_rotation_error_deg=er,
        velocity_noise_linear_m_s=vl,
        velocity_noise_angular_rad_s=va,
        message=s["message"],
    )
    return row


def plan(
    sc: Scenario, runs: int, features: Sequence[str], noises: Sequence[float], seed: int
) -> list[Job]:
    """Every job of a sweep (starts drawn once per run, shared by all cells of that run)."""
    data = to_mapping(sc)
    jobs = []
    for i in range(runs):
        si = run_seed(seed, i)
        t, r = draw_start(sc, si)
        for f in features:
            for sigma in noises:
                jobs.append(Job(data, i, si, f, float(sigma), t, r))
    return jobs


def read_rows(path: Path) -> list[dict[str, Any]]:
    """Rows of a ``sweep.csv`` (numbers parsed)."""
    if not path.exists():
        return []
    rows = []
    with path.open(newline="") as fh:
        for raw in csv.DictReader(fh):
            row: dict[str, Any] = dict(raw)
            for c in ("run", "seed", "iterations"):
                row[c] = int(row[c])
            for c in (*COLUMNS[3:10], *COLUMNS[13:18]):
                row[c] = float(row[c])
            row["converged"] = row["converged"] == "True"
            rows.append(row)
    return rows


def _key(row: dict[str, Any]) -> tuple[int, str, float]:
    return (int(row["run"]), str(row["features"]), float(row["noise_px"]))


def _csv_row(row: dict[str, Any]) -> dict[str, Any]:
    """Floats with ``repr`` (round-trips exactly), so equal runs give identical tables."""
    return {c: repr(row[c]) if isinstance(row[c], float) else row[c] for c in COLUMNS}


def _write_rows(path: Path, rows: Iterable[dict[str, Any]]) -> None:
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS)
        w.writeheader()
        for row in rows:
            w.writerow(_csv_row(row))


def _results(
    jobs: list[Job], executor: str, workers: int, scheduler: str | None
) -> Iterable[dict[str, Any]]:
    # free-flying noise-free cells run in batches of the compiled loop (legvs.sweep_batch)
    from legvs.sweep_batch import group_jobs, run_unit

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
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futs = [pool.submit(run_unit, unit) for unit in units]
        for fut in as_completed(futs):
            yield from fut.result()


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
) -> list[dict[str, Any]]:
    """Run (or resume) a sweep into ``out``; returns every row, sorted.

    Writes ``sweep.csv`` (one row per run), ``sweep.json`` (scenario and seed, to refuse
    mixing two different sweeps) and ``summary.md`` / ``summary.json`` (per set and noise,
    for the cells of this request).
    """
    if executor not in EXECUTORS:
        raise InputError(f"--executor: expected one of {list(EXECUTORS)}, got {executor!r}")
    if runs < 1:
        raise InputError(f"--runs: expected an integer >= 1, got {runs}")
    for spec in features:
        parse_feature_spec(spec)  # reject a bad set or option before any run
    out.mkdir(parents=True, exist_ok=True)
    # A row depends only on the scenario, the seed and its (run, features, noise) key, so a
    # folder can be resumed, or extended with more runs, sets or noise levels, as long as
    # the scenario and the seed are the same.
    meta = {"scenario": to_mapping(sc), "seed": seed}
    meta_path, table = out / "sweep.json", out / "sweep.csv"
    if meta_path.exists():
        old = json.loads(meta_path.read_text())
        try:  # through today's schema, so that a key added since (with its default) matches
            same = from_mapping(old.get("scenario"), str(meta_path)) == sc
        except InputError:
            same = False
        if not same or old.get("seed") != seed:
            raise InputError(
                f"{out}: expected the same scenario and seed to resume or extend a sweep, got "
                "different ones; use another --out"
            )
    meta_path.write_text(json.dumps(meta, indent=2) + "\n")
    rows = read_rows(table)
    done = {_key(r) for r in rows}
    jobs = [j for j in plan(sc, runs, features, noises, seed) if j.key not in done]
    if not table.exists():
        _write_rows(table, [])
    with table.open("a", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS)
        for k, row in enumerate(_results(jobs, executor, workers, scheduler)):
            w.writerow(_csv_row(row))
            fh.flush()  # a row on disk as soon as its run ends: resumable
            if progress is not None:
                progress(k + 1, len(jobs))
    rows = sorted(read_rows(table), key=_key)
    _write_rows(table, rows)
    wanted = {(i, f, float(x)) for i in range(runs) for f in features for x in noises}
    rows = [r for r in rows if _key(r) in wanted]  # this request's cells only
    summary = summarize(rows)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    (out / "summary.md").write_text(summary_markdown(summary))
    return rows


def summarize(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (features, noise): runs, convergence rate, final-error percentiles, velocity noise."""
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
        out.append({
            "features": f, "noise_px": sigma, "runs": len(rs),
            "convergence_rate": float(np.mean([r["converged"] for r in rs])),
            "median_translation_error_m": pct(et, 50), "p95_translation_error_m": pct(et, 95),
            "median_rotation_error_deg": pct(er, 50), "p95_rotation_error_deg": pct(er, 95),
            "median_velocity_noise_linear_m_s": pct(vl, 50),
            "median_velocity_noise_angular_rad_s": pct(va, 50),
            "statuses": statuses,
        })  # fmt: skip
    return out


def summary_markdown(summary: list[dict[str, Any]]) -> str:
    """The summary as a Markdown table."""

    def f(v: Any, scale: float = 1.0) -> str:
        return "n/a" if v is None else f"{v * scale:.3g}"

    lines = [
        "| features | noise [px] | runs | converged | median / p95 translation [mm] | "
        "median / p95 rotation [deg] | velocity noise v [mm/s], w [mrad/s] | statuses |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for s in summary:
        st = ", ".join(f"{k} {v}" for k, v in sorted(s["statuses"].items()))
        lines.append(
            f"| {s['features']} | {s['noise_px']:g} | {s['runs']} | "
            f"{100 * s['convergence_rate']:.0f} % | "
            f"{f(s['median_translation_error_m'], 1e3)} / {f(s['p95_translation_error_m'], 1e3)} | "
            f"{f(s['median_rotation_error_deg'])} / {f(s['p95_rotation_error_deg'])} | "
            f"{f(s['median_velocity_noise_linear_m_s'], 1e3)}, "
            f"{f(s['median_velocity_noise_angular_rad_s'], 1e3)} | {st} |"
        )
    return "\n".join(lines) + "\n"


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
