"""A sweep end to end on a Dask cluster of separate processes (dask scheduler + 2 workers)."""

from __future__ import annotations

from pathlib import Path

import pytest

from legvs.runs import sweep
from legvs.scenario.spec import from_mapping

pytest.importorskip("dask.distributed")

from legvs.runs.cluster import DaskProcesses

# with the other tests that compile the batched loop: in one test worker, so it compiles once
pytestmark = pytest.mark.xdist_group("batched")

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = {
    "backend": "kinematic",
    "target": {"shape": "quadrilateral"},
    "control": {"max_iterations": 60},
    "sweep": {"translation_range": [0.05, 0.05, 0.1], "rotation_range_deg": [10, 10, 20]},
}


def test_sweep_on_a_dask_cluster_of_processes_equals_local_processes(tmp_path):
    sc = from_mapping(SCENARIO, "tiny")
    args = (3, ("legendre", "geometric"), (0.0, 0.5), 11)
    local = sweep.run_sweep(sc, tmp_path / "local", *args, workers=1)
    with DaskProcesses(2, timeout=90, env={"PYTHONPATH": str(ROOT)}) as cluster:
        assert cluster.address.startswith("tcp://")
        dask = sweep.run_sweep(
            sc, tmp_path / "dask", *args, workers=2, executor="dask", scheduler=cluster.address
        )
    assert dask == local
    assert (tmp_path / "dask" / "sweep.csv").read_text() == (
        tmp_path / "local" / "sweep.csv"
    ).read_text()
