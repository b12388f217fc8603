"""Sweeps on Dask: connecting, setting up the workers, failures as one line, and a cluster of
separate processes on this machine (tests, measurements, a first try).

:func:`dask_rows` runs a sweep's cells on a Dask cluster: a ``LocalCluster``, the scheduler
at an address or in a scheduler file, or a ``Client`` / cluster object of the caller
(dask-jobqueue, dask-kubernetes: ``docs/cluster.md``). Before any cell runs, every worker
is checked for the client's legvs and numpy versions and set up by :class:`LegvsWorker`
(one BLAS/OpenMP thread, the scenario's files written locally from the bytes the plugin
carries); batches of cells follow the cluster's threads. Every failure of the cluster is a
:class:`~legvs.runs.jobs.SweepFault` of one line (a lost scheduler, a cell that killed its
worker more than ``retries`` times), the finished rows kept for a resume.

:class:`DaskProcesses` starts ``dask scheduler`` and ``n`` ``dask worker`` processes exactly
as one would on several machines, waits until every worker has joined, and stops the
processes it started when the ``with`` block ends. Its ``address`` (or ``scheduler_file``)
is what ``legvs sweep --executor dask --scheduler ADDRESS`` takes.
"""

from __future__ import annotations

import contextlib
import itertools
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

from legvs.errors import InputError, LegvsError, quote
from legvs.runs.jobs import (
    Job,
    SweepFault,
    TaskContext,
    cell_name,
    check_versions,
    install,
    versions,
)

try:
    from distributed import WorkerPlugin
except ImportError:  # without the dask extra: DaskProcesses and dask_rows say so when used
    WorkerPlugin = object  # type: ignore[assignment,misc]


#: Units submitted ahead of the results (at least; 4 per thread of the cluster): the
#: scheduler's memory and the client's futures stay bounded however long the sweep.
IN_FLIGHT = 256


@dataclass(frozen=True)
class DaskOptions:
    """Where and how a sweep runs on Dask.

    Attributes:
        scheduler: The scheduler's address (``tcp://host:8786``); None: see below.
        scheduler_file: The JSON file a ``dask scheduler --scheduler-file`` wrote (the usual
            way to connect on a batch system).
        client: A ``dask.distributed.Client`` or a cluster object (``LocalCluster``,
            ``SLURMCluster``, ``KubeCluster``) the caller made; used, never closed.
            With none of the three, a ``LocalCluster`` of ``workers`` processes.
        retries: How many times a cell (or batch) is submitted again after it killed its
            worker (``KilledWorker``) or failed for a reason of its machine.
        dashboard: The dashboard's address for a ``LocalCluster`` (``":8787"``); for a
            scheduler elsewhere, any value prints the scheduler's own dashboard link.
            None: no dashboard.
        connect_timeout: Seconds to reach the scheduler [s].
        worker_timeout: Seconds to wait for a first worker (a batch queue) [s].
    """

    scheduler: str | None = None
    scheduler_file: str | None = None
    client: Any = None
    retries: int = 0
    dashboard: str | None = None
    connect_timeout: float = 30.0
    worker_timeout: float = 600.0

    def check(self) -> None:
        """Refuse options no sweep can use, before anything is written.

        Raises:
            InputError: ``--retries`` below 0, an unreadable scheduler file, a dashboard
                without bokeh, no dask.
        """
        _import_dask()
        if self.retries < 0:
            raise InputError(f"--retries: expected an integer >= 0, got {self.retries}")
        if self.scheduler_file is not None:
            _address_in(self.scheduler_file)
        local = self.client is None and self.scheduler is None and self.scheduler_file is None
        if local and self.dashboard is not None:
            import importlib.util

            if importlib.util.find_spec("bokeh") is None:
                raise InputError("--dashboard: expected bokeh (pip install 'bokeh>=3.1'), got none")


class LegvsWorker(WorkerPlugin):  # type: ignore[misc,valid-type]
    """Sets each Dask worker up for a sweep (:func:`legvs.runs.jobs.install`): BLAS and
    OpenMP on one thread, the versions checked, the scenario's files written locally.
    Registered once per sweep, it also sets up the workers that join later."""

    idempotent = True

    def __init__(self, context: TaskContext) -> None:
        self.context = context

    def setup(self, worker: Any) -> None:
        install(self.context, f"dask worker {worker.address}")


def _import_dask() -> Any:
    try:
        import distributed
    except ImportError:
        raise InputError(
            "--executor dask: expected the dask extra (pip install -e '.[dask]'), got no "
            "dask.distributed"
        ) from None
    return distributed


@contextlib.contextmanager
def _client(opts: DaskOptions, workers: int) -> Iterator[tuple[Any, str]]:
    """A connected ``Client`` and the scheduler as messages name it; closes what it made."""
    distributed = _import_dask()
    if opts.client is not None:
        if isinstance(opts.client, distributed.Client):
            yield opts.client, f"dask scheduler {opts.client.scheduler.address}"
            return
        with distributed.Client(opts.client, timeout=opts.connect_timeout) as client:
            yield client, f"dask scheduler {client.scheduler.address}"  # the caller's cluster
        return
    address = opts.scheduler
    if opts.scheduler_file is not None:
        address = _address_in(opts.scheduler_file)
    if address is not None:
        try:
            client = distributed.Client(address, timeout=opts.connect_timeout)
        except (OSError, ValueError, TypeError) as exc:
            raise InputError(
                f"--scheduler {address}: expected a running Dask scheduler, got {quote(str(exc))}"
            ) from None
        with client:
            yield client, f"dask scheduler {address}"
        return
    import logging
    import warnings

    with warnings.catch_warnings():  # "port 8787 is in use": its HTTP routes move, no matter
        warnings.simplefilter("ignore", UserWarning)
        cluster = distributed.LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=opts.dashboard,
            silence_logs=logging.ERROR,
        )
    with cluster, distributed.Client(cluster) as client:
        yield client, "dask LocalCluster"


def _address_in(path: str) -> str:
    """The scheduler's address in a scheduler file (``dask scheduler --scheduler-file``)."""
    try:
        address = json.loads(Path(path).read_text(encoding="utf-8"))["address"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        reason = getattr(exc, "strerror", None) or type(exc).__name__
        raise InputError(
            f"{path}: expected a Dask scheduler file (JSON with an address), got {reason}"
        ) from None
    if not isinstance(address, str):
        raise InputError(f"{path}: address: expected a string, got {quote(address)}")
    return address


def dask_rows(
    jobs: Sequence[Job],
    workers: int,
    opts: DaskOptions,
    context: TaskContext,
    task: Callable[[Any, str], list[dict[str, Any]]],
) -> Iterator[dict[str, Any]]:
    """The rows of ``jobs`` as their units end on Dask, each unit ``task(unit, name)``.

    Batches of free-flying cells (:func:`legvs.runs.sweep_batch.group_jobs`) are sized by
    the cluster's threads once a first worker has joined (``workers`` sizes a LocalCluster
    only); at most ``max(IN_FLIGHT, 4 x threads)`` units are submitted ahead of the results.

    Raises:
        InputError: no scheduler at the address, a worker of other versions (both named).
        SweepFault: a lost scheduler or connection, no worker in time, a unit that failed
            (``KilledWorker``, a fault of its machine) ``retries + 1`` times.
    """
    distributed = _import_dask()
    from legvs.runs.sweep_batch import group_jobs

    opts.check()
    with _client(opts, workers) as (client, where):
        futures: dict[str, tuple[Any, Any, int]] = {}  # key: future, unit, retries so far
        try:
            try:
                client.wait_for_workers(1, timeout=opts.worker_timeout)
            except TimeoutError:
                raise SweepFault(f"{where}: expected a worker, got none in "
                                 f"{opts.worker_timeout:g} s") from None  # fmt: skip
            _refuse_other_versions(client, context)
            client.register_plugin(LegvsWorker(context), name=f"legvs-{context.name}")
            if opts.dashboard is not None:
                link = client.dashboard_link or "none (the scheduler runs no dashboard)"
                print(f"legvs sweep: Dask dashboard: {link}", file=sys.stderr)
            threads = sum(client.nthreads().values())
            units = iter(group_jobs(jobs, threads))
            queue = distributed.as_completed()

            def submit(unit: Any, tries: int) -> None:
                fut = client.submit(task, unit, context.name, pure=False)
                futures[fut.key] = (fut, unit, tries)
                queue.add(fut)

            for unit in itertools.islice(units, max(IN_FLIGHT, 4 * threads)):
                submit(unit, 0)
            alone = _Workerless(client, where, opts.worker_timeout)
            while futures:
                batch = queue.next_batch(block=False)
                if not batch:
                    alone.check()  # every worker gone: the futures would wait forever
                    time.sleep(0.02)
                    continue
                for fut in batch:
                    for later in itertools.islice(units, 1):  # the next unit in its place
                        submit(later, 0)
                    _, unit, tries = futures.pop(fut.key)
                    try:
                        rows = alone.result(fut)
                    except (distributed.KilledWorker, SweepFault) as exc:
                        if tries < opts.retries:
                            submit(unit, tries + 1)
                            continue
                        raise SweepFault(_failed(unit, exc, tries)) from None
                    yield from rows
        except (LegvsError, KeyboardInterrupt, GeneratorExit):
            _cancel(client, futures)
            raise
        except Exception as exc:  # the connection: CommClosedError, cancelled futures, ...
            _cancel(client, futures)
            import concurrent.futures

            why = (
                "" if isinstance(exc, concurrent.futures.CancelledError) else f": {quote(str(exc))}"
            )
            raise SweepFault(
                f"{where}: lost the connection to the scheduler ({type(exc).__name__}{why})"
            ) from None


class _Workerless:
    """Watches a cluster for having no worker (all left or died): a unit's result then never
    comes, and after ``timeout`` seconds without any worker the sweep stops."""

    def __init__(self, client: Any, where: str, timeout: float) -> None:
        self.client, self.where, self.timeout = client, where, timeout
        self.since: float | None = None
        self.checked = 0.0

    def check(self) -> None:
        """Raises SweepFault after ``timeout`` seconds without a worker."""
        now = time.monotonic()
        if now - self.checked < 0.5:
            return
        self.checked = now
        if self.client.nthreads():
            self.since = None
            return
        self.since = self.since or now
        if now - self.since > self.timeout:
            raise SweepFault(f"{self.where}: expected a worker, got none for "
                             f"{self.timeout:g} s (every worker left or died)")  # fmt: skip

    def result(self, fut: Any) -> Any:
        """``fut.result()``, checking meanwhile that a worker is left (a finished unit's
        rows lost with its worker are computed again)."""
        while True:
            try:
                return fut.result(timeout=1.0)
            except TimeoutError:
                self.check()


def _failed(unit: Any, exc: BaseException, tries: int) -> str:
    """One line for a unit that failed ``tries + 1`` times."""
    cells = getattr(unit, "jobs", (unit,))
    named = cell_name(cells[0]) + (f" and {len(cells) - 1} more" if len(cells) > 1 else "")
    after = f" (tried {tries + 1} times: --retries {tries})" if tries else ""
    if isinstance(exc, SweepFault):
        return f"{exc}{after}"
    return f"{named}: killed the workers that ran it (dask KilledWorker){after}"


def _cancel(client: Any, futures: dict[str, tuple[Any, Any, int]]) -> None:
    """Cancel the queued units (best effort: the connection may be gone)."""
    with contextlib.suppress(Exception):
        client.cancel([fut for fut, _, _ in futures.values()], force=True)


def _refuse_other_versions(client: Any, context: TaskContext) -> None:
    """Every worker must run the client's legvs and numpy.

    Raises:
        InputError: ``dask worker ADDR: expected legvs A and numpy B (the client's), got
            legvs C and numpy D``.
    """
    try:
        found = client.run(versions)  # on every worker
    except (ImportError, AttributeError) as exc:  # a worker whose legvs has no such function
        lv, nv = context.versions
        raise InputError(
            f"dask workers: expected legvs {lv} and numpy {nv} (the client's), got a worker "
            f"that cannot run this legvs ({type(exc).__name__}: {quote(str(exc))})"
        ) from None
    for address, got in sorted(found.items()):
        check_versions(context, f"dask worker {address}", tuple(got))


class DaskProcesses:
    """``dask scheduler`` + ``workers`` x ``dask worker`` as child processes.

    Args:
        workers: Worker processes (one thread each).
        timeout: Seconds to wait for the scheduler and every worker [s].
        env: Extra environment of the processes (e.g. ``PYTHONPATH``).
        nanny: Start each worker under a nanny (restarted when it dies).
        worker_args: Extra arguments of each ``dask worker`` (e.g. ``--preload FILE``).
        scheduler_env: Extra environment of the scheduler only (e.g. its Dask config).
    """

    def __init__(
        self,
        workers: int = 2,
        timeout: float = 90.0,
        env: dict | None = None,
        nanny: bool = False,
        worker_args: Sequence[str] = (),
        scheduler_env: dict | None = None,
    ) -> None:
        if workers < 1:
            raise InputError(f"workers: expected an integer >= 1, got {workers}")
        self.workers = workers
        self.timeout = timeout
        self.env = {**os.environ, **(env or {})}
        self.scheduler_env = {**self.env, **(scheduler_env or {})}
        self.nanny = nanny
        self.worker_args = list(worker_args)
        self.address = ""
        self._procs: list[subprocess.Popen] = []
        self._dir = Path(tempfile.mkdtemp(prefix="legvs-dask-"))
        self.scheduler_file = self._dir / "scheduler.json"

    def _dask(self) -> list[str]:
        exe = Path(sys.executable).with_name("dask")
        if exe.exists():
            return [str(exe)]
        found = shutil.which("dask")
        if found is None:
            raise InputError("dask: expected the dask command (pip install 'dask[distributed]')")
        return [found]

    @property
    def scheduler(self) -> subprocess.Popen:
        """The scheduler's process."""
        return self._procs[0]

    def __enter__(self) -> DaskProcesses:
        sched = self.scheduler_file
        log = (self._dir / "log.txt").open("w")
        base = dict(stdout=log, stderr=subprocess.STDOUT, cwd=self._dir)
        try:
            self._procs.append(
                subprocess.Popen(
                    [
                        *self._dask(),
                        "scheduler",
                        "--scheduler-file",
                        str(sched),
                        "--port",
                        "0",
                        "--no-dashboard",
                        "--host",
                        "127.0.0.1",
                    ],
                    env=self.scheduler_env,
                    **base,
                )
            )
            deadline = time.monotonic() + self.timeout
            while not sched.exists() or not sched.read_text().strip():
                if time.monotonic() > deadline or self._procs[0].poll() is not None:
                    raise InputError(f"dask scheduler: did not start in {self.timeout:g} s")
                time.sleep(0.1)
            self.address = json.loads(sched.read_text())["address"]
            for k in range(self.workers):
                self.add_worker(f"w{k}", wait=False)
            self.wait(self.workers)
        except BaseException:
            self.close()
            raise
        return self

    def add_worker(self, name: str, args: Sequence[str] = (), wait: bool = True) -> None:
        """Start one more ``dask worker`` (``args``: extra arguments) and wait for it."""
        log = (self._dir / "log.txt").open("a")
        self._procs.append(
            subprocess.Popen(
                [
                    *self._dask(),
                    "worker",
                    self.address,
                    "--nthreads",
                    "1",
                    *([] if self.nanny else ["--no-nanny"]),
                    "--no-dashboard",
                    "--name",
                    name,
                    "--local-directory",
                    str(self._dir / name),
                    "--host",
                    "127.0.0.1",
                    *self.worker_args,
                    *args,
                ],
                env=self.env,
                stdout=log,
                stderr=subprocess.STDOUT,
                cwd=self._dir,
            )
        )
        if wait:
            self.wait(len(self._procs) - 1)

    def wait(self, workers: int) -> None:
        """Wait until ``workers`` workers have joined the scheduler."""
        from dask.distributed import Client

        with Client(self.address, timeout=self.timeout) as client:
            client.wait_for_workers(workers, timeout=self.timeout)

    def __exit__(
        self,
        kind: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def close(self) -> None:
        """Stop the processes this object started (workers first) and the worker processes
        of their nannies, each by its id; then remove its folder."""
        children = [c for p in self._procs for c in _children(p.pid)]
        for p in reversed(self._procs):
            if p.poll() is None:
                p.terminate()
        deadline = time.monotonic() + 5.0  # for all of them: then SIGKILL
        for p in reversed(self._procs):
            try:
                p.wait(timeout=max(deadline - time.monotonic(), 0.01))
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=10)
        for pid in children:  # a nanny's worker that outlived its nanny
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
        self._procs.clear()
        shutil.rmtree(self._dir, ignore_errors=True)


def _children(pid: int) -> list[int]:
    """The child processes of ``pid`` (Linux; elsewhere none are known)."""
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    return [int(c) for c in text.split()]
