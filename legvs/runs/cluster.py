"""A Dask cluster of separate processes on this machine (tests, measurements, a first try).

:class:`DaskProcesses` starts ``dask scheduler`` and ``n`` ``dask worker`` processes (one
thread each, no nanny) exactly as one would on several machines, waits until every worker
has joined, and stops the processes it started when the ``with`` block ends. Its
``address`` is what ``legvs sweep --executor dask --scheduler ADDRESS`` takes. On a real
cluster, start the same commands on each machine with the scheduler's address instead.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from types import TracebackType

from legvs.errors import InputError


class DaskProcesses:
    """``dask scheduler`` + ``workers`` x ``dask worker`` as child processes.

    Args:
        workers: Worker processes (one thread each).
        timeout: Seconds to wait for the scheduler and every worker [s].
        env: Extra environment of the processes (e.g. ``PYTHONPATH``).
    """

    def __init__(self, workers: int = 2, timeout: float = 90.0, env: dict | None = None) -> None:
        if workers < 1:
            raise InputError(f"workers: expected an integer >= 1, got {workers}")
        self.workers = workers
        self.timeout = timeout
        self.env = {**os.environ, **(env or {})}
        self.address = ""
        self._procs: list[subprocess.Popen] = []
        self._dir = Path(tempfile.mkdtemp(prefix="legvs-dask-"))

    def _dask(self) -> list[str]:
        exe = Path(sys.executable).with_name("dask")
        if exe.exists():
            return [str(exe)]
        found = shutil.which("dask")
        if found is None:
            raise InputError("dask: expected the dask command (pip install 'dask[distributed]')")
        return [found]

    def __enter__(self) -> DaskProcesses:
        sched = self._dir / "scheduler.json"
        log = (self._dir / "log.txt").open("w")
        base = dict(env=self.env, stdout=log, stderr=subprocess.STDOUT, cwd=self._dir)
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
                    ],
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
                self._procs.append(
                    subprocess.Popen(
                        [
                            *self._dask(),
                            "worker",
                            self.address,
                            "--nthreads",
                            "1",
                            "--no-nanny",
                            "--no-dashboard",
                            "--name",
                            f"w{k}",
                            "--local-directory",
                            str(self._dir / f"w{k}"),
                        ],
                        **base,
                    )
                )
            from dask.distributed import Client

            with Client(self.address, timeout=self.timeout) as client:
                client.wait_for_workers(self.workers, timeout=self.timeout)
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def close(self) -> None:
        """Stop the processes this object started (workers first), then remove its folder."""
        for p in reversed(self._procs):
            if p.poll() is None:
                p.terminate()
        for p in reversed(self._procs):
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=10)
        self._procs.clear()
        shutil.rmtree(self._dir, ignore_errors=True)
