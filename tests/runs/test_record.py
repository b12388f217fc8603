"""A run's record: the CSV's columns, an empty run's record, the summary written last."""

from __future__ import annotations

import csv
import json

import numpy as np
from helpers import TINY

from legvs.loop.runner import RECORD_L_MAX
from legvs.loop.trajectory import Trajectory
from legvs.runs import record
from legvs.scenario.spec import from_mapping

SC = from_mapping(TINY, "tiny")


def _trajectory(k: int, n: int = 2) -> Trajectory:
    """``n`` iterations of ``k`` features with distinct values (no simulation)."""
    rng = np.random.default_rng(3)
    z = np.zeros
    return Trajectory(
        tuple(f"f{i}" for i in range(k)), z(k), z((k, 6)), np.arange(n) * 0.01,
        rng.normal(size=(n, k)), rng.normal(size=(n, k)), rng.normal(size=(n, 6)),
        np.tile(np.eye(4), (n, 1, 1)), z((n, 0, 2)), rng.uniform(1, 9, n),
        rng.uniform(0, 1, n), rng.uniform(0, 9, n), "converged", "test",
    )  # fmt: skip


def _rows(folder):
    with open(folder / "trajectory.csv", newline="") as fh:
        return list(csv.reader(fh))


def test_the_csv_has_a_column_per_feature_error_unless_there_are_too_many(tmp_path):
    tr = _trajectory(2)
    record.write_record(tmp_path / "a", tr, SC, "legendre", "kinematic", plots=False)
    header, *rows = _rows(tmp_path / "a")
    assert header[:4] == ["t_s", "error_norm", "e_f0", "e_f1"] and len(rows) == 2
    assert float(rows[1][1]) == float(f"{np.linalg.norm(tr.error[1]):.6g}")
    assert [float(x) for x in rows[1][4:10]] == [float(f"{v:.6g}") for v in tr.v_c[1]]
    many = _trajectory(RECORD_L_MAX + 1)
    record.write_record(tmp_path / "b", many, SC, "pixels", "kinematic", plots=False)
    header, *rows = _rows(tmp_path / "b")
    assert header[:3] == ["t_s", "error_norm", "vx_m_s"] and len(rows[0]) == len(header)


def test_a_run_that_never_started_is_recorded_with_its_status(tmp_path):
    tr = record.empty_trajectory("interrupted", "interrupted during start-up (nothing ran)")
    summary = record.write_record(tmp_path, tr, SC, "legendre", "kinematic")
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk == summary and summary["status"] == "interrupted"
    assert summary["iterations"] == 0 and summary["scenario"] == "tiny"
    assert len(_rows(tmp_path)) == 1  # the header only
    with np.load(tmp_path / "trajectory.npz") as npz:
        assert len(npz["t"]) == 0
    assert not (tmp_path / "run.png").exists()  # nothing to plot
