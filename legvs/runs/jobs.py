"""One cell of a sweep: a :class:`Job` (scenario, run, seed, feature set, noise level, start),
its start drawn within the sweep ranges, and the table row it produces.

A job prepares its experiment once (:func:`run_job`): the start's first frame is checked
and the run simulated on that one preparation.
"""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from legvs.errors import InputError, LegvsError, quote
from legvs.features.registry import parse_feature_spec

if TYPE_CHECKING:
    from legvs.scenario.spec import Scenario

COLUMNS: tuple[str, ...] = (
    "run", "seed", "features", "noise_px", "tx_m", "ty_m", "tz_m", "roll_deg", "pitch_deg",
    "yaw_deg", "status", "converged", "iterations", "final_feature_error",
    "final_translation_error_m", "final_rotation_error_deg", "velocity_noise_linear_m_s",
    "velocity_noise_angular_rad_s", "goal_iteration", "goal_time_s", "message",
)  # fmt: skip
#: A run's start: translation [m] and roll, pitch, yaw [deg] (the columns of a starts file;
#: a ``sweep.csv`` has them).
START_COLUMNS: tuple[str, ...] = COLUMNS[4:10]


def run_seed(seed: int, run: int) -> int:
    """The seed of run ``run`` of a sweep seeded with ``seed``."""
    return int(np.random.SeedSequence([seed, run]).generate_state(1)[0])


def draw_start(
    sc: Scenario, seed: int, check_frame: bool = False, exp: Any = None
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """A random start (translation [m], rpy [deg]) within the sweep ranges, target in view.

    The scenario is prepared once; each draw only checks its start (in view, and reachable
    for the arm: :func:`legvs.runs.build.replan_start`). With ``check_frame``, a backend
    that renders also renders each candidate's first frame and redraws it when the target
    is not found whole in it (a link of the arm in front of it, a dot cut by the border):
    the draws are the same, so the result is the same in every worker. ``exp``: the
    scenario already prepared (any start; only its goal, camera and arm are used).
    """
    from legvs.runs.build import prepare, replan_start
    from legvs.targets import offset_pose

    if exp is None:
        exp = prepare(_with_start(sc, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)))
    check_frame = check_frame and exp.plan.renders
    rng = np.random.default_rng(seed)
    t0, r0 = np.array(sc.start.translation), np.array(sc.start.rpy_deg)
    tr, rr = np.array(sc.sweep.translation_range), np.array(sc.sweep.rotation_range_deg)
    for _ in range(200):
        t = t0 + rng.uniform(-1, 1, 3) * tr
        r = r0 + rng.uniform(-1, 1, 3) * rr
        try:
            candidate = replan_start(exp, offset_pose(exp.target, exp.T_oc_star, t, r))
        except LegvsError:
            continue  # out of view or unreachable: draw again
        if check_frame and not _first_frame_sees_target(candidate):
            continue
        return tuple(float(x) for x in t), tuple(float(x) for x in r)
    raise InputError(
        "sweep: expected start ranges that keep the target in view, got 200 "
        "draws out of view or unreachable"
    )


def _first_frame_sees_target(exp: Any) -> bool:
    """Whether the noiseless first frame of a prepared experiment shows the whole target."""
    from legvs.errors import TargetLost

    backend = exp.plan.build(exp.features.moment_order())
    try:
        backend.reset(exp.plan.start)
        backend.observe(noisy=False)
    except TargetLost:
        return False
    finally:
        backend.close()
    return True


def _with_start(sc: Scenario, t: tuple[float, ...], r: tuple[float, ...]) -> Scenario:
    start = dataclasses.replace(sc.start, translation=tuple(t), rpy_deg=tuple(r), joints=None)
    return dataclasses.replace(sc, start=start)


@dataclass(frozen=True)
class Job:
    """One cell of a sweep: run ``run`` with one feature set and one noise level."""

    scenario: Scenario
    run: int
    seed: int
    features: str
    noise_px: float
    translation: tuple[float, ...]
    rpy_deg: tuple[float, ...]
    #: Whether a start hidden from a rendered first frame may be redrawn (a drawn start);
    #: False for a start given by the user or a grid cell, which runs as it is.
    redraw: bool = True

    @property
    def key(self) -> tuple[int, str, float]:
        return (self.run, self.features, self.noise_px)


def _csv_step(path: str | Path, reader: Any, what: str) -> Any:
    """The header (``what="fieldnames"``) or the next record (``"row"``, None at the end) of
    a ``csv.DictReader``; a record the CSV reader refuses (a field over
    ``csv.field_size_limit``, an unmatched quote at the end) is one line naming its first."""
    import csv

    first = reader.line_num + 1
    try:
        return reader.fieldnames if what == "fieldnames" else next(reader, None)
    except csv.Error as exc:
        raise InputError(f"{path}: line {first}: expected a CSV record of starts, got a "
                         f"damaged one ({quote(str(exc))})") from None  # fmt: skip


def velocity_noise(v_c: np.ndarray) -> tuple[float, float]:
    """Norms of the standard deviation of ``v`` and ``w`` over the last 20% of iterations."""
    if len(v_c) < 5:
        return float("nan"), float("nan")
    tail = v_c[int(0.8 * len(v_c)) :]
    sd = tail.std(axis=0)
    return float(np.linalg.norm(sd[:3])), float(np.linalg.norm(sd[3:]))


def job_row(job: Job) -> dict[str, Any]:
    """The columns of a cell's row that its job fixes (key, seed and start)."""
    row: dict[str, Any] = {
        "run": job.run,
        "seed": job.seed,
        "features": job.features,
        "noise_px": job.noise_px,
    }
    row.update(zip(START_COLUMNS, (*job.translation, *job.rpy_deg), strict=True))
    return row


def job_scenario(job: Job) -> Scenario:
    """The scenario of one cell: its features, noise level, seed and start; the sweep's
    success thresholds, where set, are its goal tolerance (``control.goal_*_tol``)."""
    name, options = parse_feature_spec(job.features)
    base = job.scenario
    sw, control = base.sweep, base.control
    if sw.success_translation_m is not None:
        control = dataclasses.replace(control, goal_translation_tol=sw.success_translation_m)
    if sw.success_rotation_deg is not None:
        control = dataclasses.replace(control, goal_rotation_tol=sw.success_rotation_deg)
    return dataclasses.replace(
        _with_start(base, job.translation, job.rpy_deg),
        control=control,
        features=dataclasses.replace(
            base.features, set=name, options={**base.features.options, **options}
        ),
        noise=dataclasses.replace(base.noise, pixel_sigma=job.noise_px, seed=job.seed),
    )


def seen_start(job: Job, exp: Any) -> tuple[Job, Any]:
    """The job and its prepared experiment, with the start redrawn where the rendered first
    frame misses the target (a link of the arm in front of it, a dot cut by the border).

    :func:`plan` draws starts without rendering (cheap, in the main process); for a
    rendering backend the start's first frame is checked here and, where it misses the
    target, the start is redrawn deterministically from the job's seed and ``exp`` replanned
    from it (no new preparation). A backend that renders nothing is returned as it is.
    """
    from legvs.runs.build import replan_start
    from legvs.targets import offset_pose

    if not job.redraw or not exp.plan.renders or _first_frame_sees_target(exp):
        return job, exp
    try:
        t, r = draw_start(job.scenario, job.seed, check_frame=True, exp=exp)
    except LegvsError:  # as plan() found no such start: the run reports it
        return job, exp
    job = dataclasses.replace(job, translation=t, rpy_deg=r)
    T_oc0 = offset_pose(exp.target, exp.T_oc_star, t, r)
    return job, replan_start(dataclasses.replace(exp, scenario=job_scenario(job)), T_oc0)


def run_job(job: Job) -> dict[str, Any]:
    """Run one cell and return its table row (never raises for a failing run).

    The experiment is prepared once (:func:`seen_start` checks the start on it).
    """
    from legvs.runs.build import prepare
    from legvs.runs.execute import simulate

    row = job_row(job)
    try:
        job, exp = seen_start(job, prepare(job_scenario(job)))
        row = job_row(job)
        tr = simulate(exp)
    except LegvsError as exc:  # e.g. a feature undefined at the goal (geometric alpha, square)
        row.update(status="undefined", converged=False, iterations=0, message=str(exc))
        for c in COLUMNS[13:18]:
            row[c] = float("nan")
        row.update(goal_iteration=None, goal_time_s=float("nan"))
        return row
    return result_row(job, tr.summary(), tr.v_c)


def result_row(job: Job, summary: Mapping[str, Any], v_c: np.ndarray) -> dict[str, Any]:
    """The table row of a cell from its run's summary (the keys of
    :meth:`legvs.loop.trajectory.Trajectory.summary`) and twists ``(n, 6)``: single and
    batched runs alike. ``converged`` is the status's (the one goal tolerance)."""
    row = job_row(job)
    vl, va = velocity_noise(v_c)
    row.update(
        status=summary["status"],
        converged=summary["status"] == "converged",
        iterations=summary["iterations"],
        final_feature_error=summary["final_feature_error"],
        final_translation_error_m=summary["final_translation_error_m"],
        final_rotation_error_deg=summary["final_rotation_error_deg"],
        velocity_noise_linear_m_s=vl,
        velocity_noise_angular_rad_s=va,
        message=summary["message"],
        goal_iteration=summary["goal_iteration"],
        goal_time_s=summary["goal_time_s"],
    )
    return row


#: A start as a sweep row gives it: translation [m] and roll, pitch, yaw [deg] (the
#: scenario's ``start.translation`` and ``start.rpy_deg``).
Start = tuple[tuple[float, float, float], tuple[float, float, float]]


def plan(
    sc: Scenario,
    runs: int,
    features: Sequence[str],
    noises: Sequence[float],
    seed: int,
    starts: Sequence[Start] | None = None,
) -> list[Job]:
    """Every job of a sweep (starts drawn once per run, shared by all cells of that run).

    ``starts``: the starts of runs ``0 .. runs - 1`` instead of drawn ones (run ``i`` still
    takes its noise seed from ``seed``); they run as given, never redrawn.
    """
    jobs = []
    for i in range(runs):
        si = run_seed(seed, i)
        t, r = draw_start(sc, si) if starts is None else starts[i]
        for f in features:
            for sigma in noises:
                jobs.append(Job(sc, i, si, f, float(sigma), t, r, redraw=starts is None))
    return jobs


def read_starts(path: str | Path) -> list[Start]:
    """The starts of a CSV file with the columns :data:`START_COLUMNS` (other columns are
    ignored), in row order; a file with a ``run`` column (a ``sweep.csv``) gives each run's
    start once, in run order.

    Raises:
        InputError: a missing or unreadable file, a missing column, a value that is not a
            finite number, two rows of one run with different starts, or no start at all,
            naming the file, line and column.
    """
    import csv
    import io
    import math

    from legvs.core.files import read_bytes

    try:
        text = read_bytes(path, "starts file (CSV)").decode("utf-8-sig")
    except UnicodeDecodeError:
        raise InputError(f"{path}: expected a UTF-8 CSV file of starts, got binary data") from None
    reader = csv.DictReader(io.StringIO(text, newline=""), skipinitialspace=True)
    missing = [c for c in START_COLUMNS if c not in (_csv_step(path, reader, "fieldnames") or [])]
    if missing:
        raise InputError(
            f"{path}: expected the columns {', '.join(START_COLUMNS)}, got "
            f"{quote(reader.fieldnames or [])} (missing {', '.join(missing)})"
        )
    by_run: dict[int, Start] = {}
    ordered: list[Start] = []
    while True:
        line = reader.line_num + 1  # the record's first line
        if (row := _csv_step(path, reader, "row")) is None:
            break
        values = []
        for c in START_COLUMNS:
            raw = row.get(c)
            try:
                x = float(raw)  # type: ignore[arg-type]
            except (TypeError, ValueError):
                x = math.nan
            if not math.isfinite(x):
                raise InputError(f"{path}: line {line}, column {c}: expected a finite number, "
                                 f"got {quote(raw)}")  # fmt: skip
            values.append(x)
        start: Start = (tuple(values[:3]), tuple(values[3:]))  # type: ignore[assignment]
        if "run" not in row:
            ordered.append(start)
            continue
        try:
            run = int(row["run"])
        except (TypeError, ValueError):
            run = -1
        if run < 0:
            raise InputError(f"{path}: line {line}, column run: expected an integer >= 0, got "
                             f"{quote(row['run'])}")  # fmt: skip
        if by_run.setdefault(run, start) != start:
            raise InputError(f"{path}: line {line}: expected one start per run, got "
                             f"{start} for run {run}, which started at {by_run[run]} "
                             "on an earlier line")  # fmt: skip
    missing = sorted(set(range(len(by_run))) - set(by_run))
    if missing:  # run i must start where run i of the sweep started: no renumbering
        raise InputError(f"{path}: expected the runs 0 to {len(by_run) - 1}, got no row for "
                         f"run {missing[0]} (an interrupted sweep: resume it first)")  # fmt: skip
    starts = [by_run[k] for k in sorted(by_run)] if by_run else ordered
    if not starts:
        raise InputError(f"{path}: expected at least one start, got none")
    return starts


# -- tasks that carry what they need, and failures of the machine a cell ran on ----------
class SweepFault(LegvsError):
    """A sweep stopped for a reason of the machines, not of its input: a cell that could not
    run there (a missing module, out of memory, a disk error), a worker killed too often, a
    lost scheduler. No row is recorded for the cell; the folder resumes (exit 3)."""

    #: The command line's exit status for it (an internal failure, not bad input).
    exit_status = 3


#: Scenario keys holding files, sent with a sweep's tasks (``target.image``,
#: ``camera.calibration``).
FILE_KEYS: tuple[tuple[str, str], ...] = (("target", "image"), ("camera", "calibration"))
#: The exception types that say a cell failed for a reason of the machine it ran on.
MACHINE_FAULTS: tuple[type[BaseException], ...] = (MemoryError, ImportError, OSError)


@dataclass(frozen=True)
class FileCopy:
    """One file a scenario reads, as bytes: ``key`` (``target.image``), the path the client
    read it from, its SHA-256 and its content."""

    key: str
    path: str
    sha256: str
    data: bytes


@dataclass(frozen=True)
class TaskContext:
    """What every worker of a sweep gets once, before its first cell: the client's legvs and
    numpy versions (a worker of other versions is refused) and the scenario's files.

    ``name`` identifies the context (a digest of the rest): a task names the context it
    needs, so a worker that lacks it, or failed to set it up, refuses the task."""

    versions: tuple[str, str]
    files: tuple[FileCopy, ...]
    name: str


def versions() -> tuple[str, str]:
    """This process's ``(legvs version, numpy version)``."""
    import legvs

    return str(legvs.__version__), str(np.__version__)


def task_files(sc: Scenario) -> tuple[FileCopy, ...]:
    """The files ``sc`` reads (:data:`FILE_KEYS`), read once.

    Raises:
        InputError: a file that cannot be read, naming its key.
    """
    import hashlib

    from legvs.core.files import read_bytes

    out = []
    for section, key in FILE_KEYS:
        path = getattr(getattr(sc, section), key, None)  # a kind without the key: none
        if path is not None:
            try:
                data = read_bytes(path, "file", limit=1 << 28)
            except InputError as exc:
                raise InputError(f"{section}.{key}: {exc}") from None
            digest = hashlib.sha256(data).hexdigest()
            out.append(FileCopy(f"{section}.{key}", str(path), digest, data))
    return tuple(out)


def task_context(scenarios: Iterable[Scenario]) -> TaskContext:
    """The :class:`TaskContext` of a sweep of ``scenarios`` started from this process."""
    import hashlib

    files = tuple({(f.key, f.path): f for sc in scenarios for f in task_files(sc)}.values())
    here = versions()
    name = hashlib.sha256(repr((here, [(f.key, f.path, f.sha256) for f in files])).encode())
    return TaskContext(here, files, name.hexdigest()[:16])


#: Contexts set up in this process, by name: the local paths of their files, or the
#: one-line reason the setup failed.
_INSTALLED: dict[str, dict[str, str] | LegvsError] = {}


def install(context: TaskContext, where: str = "this process") -> None:
    """Set ``context`` up in this worker process (once per context): check the versions and
    write the files, by content, under the temporary folder (``legvs-files-<uid>/<sha256>/``,
    shared by the workers of one machine, written atomically). A failure is kept and
    reported by each task that needs the context (:func:`installed`)."""
    one_thread()
    done = _INSTALLED.get(context.name)
    if isinstance(done, LegvsError) or (
        done is not None and all(Path(p).is_file() for p in done.values())
    ):
        return  # set up (its copies still there), or refused
    try:
        check_versions(context, where, versions())
    except InputError as exc:
        _INSTALLED[context.name] = exc
        return
    import os
    import tempfile

    root = Path(tempfile.gettempdir()) / f"legvs-files-{os.getuid()}"
    paths = {}
    try:
        for f in context.files:
            local = root / f.sha256 / Path(f.path).name
            if not local.is_file() or local.stat().st_size != len(f.data):
                local.parent.mkdir(parents=True, exist_ok=True)
                part = local.with_name(f".{local.name}.{os.getpid()}.part")
                part.write_bytes(f.data)
                os.replace(part, local)
            paths[f.path] = str(local)
    except OSError as exc:
        _INSTALLED[context.name] = SweepFault(
            f"{where}: expected a writable temporary folder for the scenario's files, got "
            f"{exc.strerror or exc} ({root})"
        )
        return
    _INSTALLED[context.name] = paths


def check_versions(context: TaskContext, where: str, got: tuple[str, ...]) -> None:
    """Refuse a worker whose ``(legvs, numpy)`` versions ``got`` are not the client's.

    Raises:
        InputError: ``<where>: expected legvs A and numpy B (the client's), got ...``.
    """
    if tuple(got) != context.versions:
        (lv, nv), (wl, wn) = context.versions, got
        raise InputError(
            f"{where}: expected legvs {lv} and numpy {nv} (the client's), got legvs {wl} and "
            f"numpy {wn}; install the same versions on every worker"
        )


def installed(name: str, where: str = "this process") -> dict[str, str]:
    """The local paths of the files of the context ``name`` (original path -> local path).

    Raises:
        InputError: a worker of other legvs or numpy versions (naming both).
        SweepFault: the context is not set up here, or its files could not be written.
    """
    got = _INSTALLED.get(name)
    if got is None:
        raise SweepFault(f"{where}: expected the sweep's worker setup, got a worker without it")
    if isinstance(got, LegvsError):
        raise got
    return got


def localized(job: Job, paths: dict[str, str]) -> Job:
    """``job`` reading its scenario's files from ``paths`` (original -> local)."""
    sc = job.scenario
    for section, key in FILE_KEYS:
        part = getattr(sc, section)
        path = getattr(part, key, None)
        if path is not None and paths.get(path, path) != path:
            sc = dataclasses.replace(
                sc, **{section: dataclasses.replace(part, **{key: paths[path]})}
            )
    return job if sc is job.scenario else dataclasses.replace(job, scenario=sc)


def cell_name(job: Job) -> str:
    """``run 3 (legendre, 0.5 px)``: a cell as a one-line message names it."""
    return f"run {job.run} ({job.features}, {job.noise_px:g} px)"


def machine_fault(row: dict[str, Any]) -> str | None:
    """The cause, when a cell's row failed for a reason of the machine (status ``failed``
    from a :data:`MACHINE_FAULTS` exception inside the loop), else None."""
    import builtins

    if row.get("status") != "failed":
        return None
    name = str(row.get("message", "")).partition(":")[0]
    kind = getattr(builtins, name, None)
    is_fault = isinstance(kind, type) and issubclass(kind, MACHINE_FAULTS)
    return str(row["message"]) if is_fault else None


_ONE_THREAD = threading.local()


def one_thread() -> None:
    """BLAS and OpenMP on one thread in this thread (once per thread): a sweep's workers
    already fill the cores, and a thread count per process that follows the machine would
    oversubscribe them and change the last digits of a row with the machine."""
    if not getattr(_ONE_THREAD, "done", False):
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
        _ONE_THREAD.done = True
