"""Sweeps on real ``dask scheduler`` / ``dask worker`` processes on 127.0.0.1: the same rows as
local processes, workers set up before any cell runs, every cluster failure one line and a
folder that resumes. Every process a test starts is stopped by its id (``DaskProcesses``)."""

from __future__ import annotations

import importlib.util
import os
import threading
import time
from pathlib import Path

import pytest
import yaml

from legvs.cli import main as cli
from legvs.runs import sweep
from legvs.runs.jobs import versions
from legvs.scenario.spec import from_mapping

pytest.importorskip("dask.distributed")

from legvs.runs.cluster import DaskOptions, DaskProcesses

# with the other tests that compile the batched loop: in one test worker, so it compiles once
pytestmark = pytest.mark.xdist_group("batched")

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = {
    "backend": "kinematic",
    "target": {"shape": "quadrilateral"},
    "control": {"max_iterations": 60},
    "sweep": {"translation_range": [0.05, 0.05, 0.1], "rotation_range_deg": [10, 10, 20]},
}
#: 20 runs x 2 sets noise-free (batches of 20 cells on 1 worker, of 10 on 2) and at 0.5 px.
CELLS = (20, ("legendre", "geometric"), (0.0, 0.5), 11)
#: Cells long enough to kill a process in the middle of the sweep.
LONG = {**SCENARIO, "control": {"max_iterations": 300}}
LONG_CELLS = (24, ("legendre",), (0.5,), 3)
#: A worker that dies on the cells of run 1 (imported by the workers from its folder).
FAULTY = """
import os
from legvs.runs import sweep

def die_on_run_1(unit, context):
    if any(job.run == 1 for job in getattr(unit, "jobs", (unit,))):
        os._exit(1)
    return sweep.run_task(unit, context)
"""


def text(folder: Path) -> str:
    return (folder / "sweep.csv").read_text()


@pytest.fixture(scope="module")
def cluster():
    """``dask scheduler`` and two ``dask worker --no-nanny`` processes."""
    with DaskProcesses(2, timeout=90, env={"PYTHONPATH": str(ROOT)}) as procs:
        yield procs


@pytest.fixture(scope="module")
def long_local(tmp_path_factory):
    """The table of the long sweep, uninterrupted, on this process."""
    out = tmp_path_factory.mktemp("long")
    sweep.run_sweep(from_mapping(LONG, "long"), out, *LONG_CELLS, workers=1)
    return text(out)


def test_rows_are_identical_on_every_executor(tmp_path, cluster, monkeypatch):
    from legvs.runs import cluster as dask_cluster

    sc = from_mapping(SCENARIO, "tiny")
    sweep.run_sweep(sc, tmp_path / "one", *CELLS, workers=1)
    sweep.run_sweep(sc, tmp_path / "two", *CELLS, workers=2)
    sweep.run_sweep(sc, tmp_path / "local", *CELLS, workers=2, executor="dask")
    monkeypatch.setattr(dask_cluster, "IN_FLIGHT", 1)  # 8 units ahead: the rest refill
    sweep.run_sweep(sc, tmp_path / "remote", *CELLS, scheduler=cluster.address)
    one = text(tmp_path / "one")
    assert one.count("\n") == 81
    for other in ("two", "local", "remote"):
        assert text(tmp_path / other) == one, other


def test_every_worker_runs_blas_on_one_thread(tmp_path, cluster):
    from dask.distributed import Client
    from threadpoolctl import threadpool_info

    sc = from_mapping(SCENARIO, "tiny")
    sweep.run_sweep(sc, tmp_path, 1, ("legendre",), (0.5,), scheduler=cluster.address)
    # the sweep set the workers up: started --no-nanny, a worker's BLAS and OpenMP would take
    # every core of this machine in the thread that runs the cells
    with Client(cluster.address, timeout=30) as client:
        workers = sorted(client.nthreads())
        pools = {w: client.submit(threadpool_info, workers=[w], pure=False) for w in workers}
        pools = {w: fut.result(timeout=60) for w, fut in pools.items()}
    assert len(pools) == 2
    assert all(p["num_threads"] == 1 for got in pools.values() for p in got), pools


def test_a_scheduler_file_a_client_or_a_cluster_object(tmp_path, cluster, capsys):
    from dask.distributed import Client

    path = tmp_path / "tiny.yaml"
    tiny = {k: SCENARIO[k] for k in ("backend", "target", "control")}
    path.write_text(yaml.safe_dump(tiny))
    args = ["sweep", str(path), "--runs", "3", "--features", "legendre", "--noise", "0,0.5"]
    out = tmp_path / "file"
    assert (
        cli.main([*args, "--out", str(out), "--scheduler-file", str(cluster.scheduler_file)]) == 0
    )
    capsys.readouterr()
    none = ["--out", str(tmp_path / "none"), "--scheduler-file", str(tmp_path / "none.json")]
    assert cli.main([*args, *none]) == 2 and not (tmp_path / "none").exists()
    assert "none.json: expected a Dask scheduler file" in capsys.readouterr().err
    if importlib.util.find_spec("bokeh") is None:  # a dashboard needs it: one line, exit 2
        assert cli.main([*args, "--executor", "dask", "--dashboard", "--out", str(out)]) == 2
        assert "--dashboard: expected bokeh" in capsys.readouterr().err
    assert cli.main([*args, "--out", str(tmp_path / "q"), "--workers", "1", "--quiet"]) == 0
    assert capsys.readouterr().err == "" and text(tmp_path / "q") == text(out)
    sc = from_mapping(tiny, "tiny")
    with Client(cluster.address, timeout=30) as client:  # as dask-jobqueue users hold one
        sweep.run_sweep(sc, tmp_path / "c", 3, ("legendre",), (0.0, 0.5), 0, client=client)
        assert client.status == "running"  # the caller's client stays open
    assert text(tmp_path / "c") == text(out)


def test_a_worker_of_another_version_is_refused_before_any_cell_runs(tmp_path, cluster):
    preload = tmp_path / "old_legvs.py"
    preload.write_text("import legvs\nlegvs.__version__ = '0.0.1'\n")
    cluster.add_worker("old", ["--preload", str(preload)])  # joins for the module's last test
    sc = from_mapping(SCENARIO, "tiny")
    with pytest.raises(sweep.InputError) as err:
        sweep.run_sweep(sc, tmp_path / "out", 2, ("legendre",), (0.5,), scheduler=cluster.address)
    message = str(err.value)
    assert "got legvs 0.0.1 and numpy" in message and "\n" not in message
    assert f"expected legvs {versions()[0]} and numpy {versions()[1]}" in message
    assert sweep.read_rows(tmp_path / "out" / "sweep.csv") == []


@pytest.mark.slow
def test_a_cell_that_kills_its_workers_is_one_line_after_retries(tmp_path, monkeypatch, long_local):
    (tmp_path / "faulty.py").write_text(FAULTY)
    monkeypatch.syspath_prepend(str(tmp_path))
    import faulty

    sc, out = from_mapping(LONG, "long"), tmp_path / "out"
    env = {"PYTHONPATH": f"{ROOT}{os.pathsep}{tmp_path}"}
    config = {"DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "0"}  # KilledWorker at once
    with DaskProcesses(3, timeout=90, env=env, scheduler_env=config) as procs:
        monkeypatch.setattr(sweep, "run_task", faulty.die_on_run_1)
        with pytest.raises(sweep.SweepFault) as err:
            sweep.run_sweep(sc, out, *LONG_CELLS, dask=DaskOptions(procs.address, retries=1,
                            worker_timeout=10))  # fmt: skip
    message = str(err.value)
    assert message == (
        "run 1 (legendre, 0.5 px): killed the workers that ran it (dask KilledWorker) "
        "(tried 2 times: --retries 1)"
    )
    assert 1 not in {r["run"] for r in sweep.read_rows(out / "sweep.csv")}
    monkeypatch.undo()
    sweep.run_sweep(sc, out, *LONG_CELLS, workers=1)  # resumed here
    assert text(out) == long_local


@pytest.mark.slow
def test_a_lost_scheduler_is_one_line_and_the_folder_resumes(tmp_path, long_local):
    sc, out = from_mapping(LONG, "long"), tmp_path / "out"
    with DaskProcesses(2, timeout=90, env={"PYTHONPATH": str(ROOT)}) as procs:

        def kill_the_scheduler() -> None:
            deadline = time.monotonic() + 120
            table = out / "sweep.csv"
            while time.monotonic() < deadline:
                if table.exists() and table.read_text().count("\n") >= 3:
                    procs.scheduler.kill()
                    return
                time.sleep(0.02)

        killer = threading.Thread(target=kill_the_scheduler, daemon=True)
        killer.start()
        with pytest.raises(sweep.SweepFault) as err:
            sweep.run_sweep(sc, out, *LONG_CELLS, dask=DaskOptions(procs.address,
                            connect_timeout=5))  # fmt: skip
        killer.join(timeout=5)
    message = str(err.value)
    assert "lost the connection to the scheduler" in message and "\n" not in message
    done = sweep.read_rows(out / "sweep.csv")
    assert 2 <= len(done) < LONG_CELLS[0]
    sweep.run_sweep(sc, out, *LONG_CELLS, workers=1)
    assert text(out) == long_local
