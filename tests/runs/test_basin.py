"""legvs basin: cells, statuses per cell, resume, figures, CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from legvs.cli import main as cli
from legvs.errors import InputError
from legvs.runs import basin, jobs
from legvs.scenario.spec import from_mapping

# with the other tests that compile the batched loop: in one test worker, so it compiles once
pytestmark = pytest.mark.xdist_group("batched")

SCENARIO = {
    "backend": "kinematic",
    "target": {"shape": "quadrilateral"},
    "start": {"translation": [0.0, 0.0, -0.1], "rpy_deg": [0.0, 0.0, 0.0]},
    "control": {"max_iterations": 60},
    # tz reaches -0.55 m: the camera 0.05 m from the plane does not see the whole target
    "sweep": {"translation_range": [0.1, 0.1, 0.45], "rotation_range_deg": [20, 20, 40]},
}
PLAN = basin.BasinPlan(("tx:pitch", "tz:yaw"), grid=3, rings=2, ring_runs=3, seed=4)


def test_cells_cover_the_slices_and_rings():
    sc = from_mapping(SCENARIO, "tiny")
    cells = basin.cells(sc, PLAN)
    assert len(cells) == 2 * 9 + 2 * 3 and [c.run for c in cells] == list(range(24))
    tx_pitch = [c for c in cells if c.name == "tx:pitch"]
    assert {c.offset[0] for c in tx_pitch} == {-0.1, 0.0, 0.1}
    assert {c.offset[4] for c in tx_pitch} == {-20.0, 0.0, 20.0}
    assert all(c.offset[1] == c.offset[2] == c.offset[3] == c.offset[5] == 0 for c in tx_pitch)
    hw = basin.half_widths(sc, 1.0)
    for c in cells:
        if c.kind == "ring":  # normalized radius k / rings
            assert np.linalg.norm(np.array(c.offset) / hw) == pytest.approx(c.i / 2)
    with pytest.raises(InputError, match="--slices"):
        basin.BasinPlan(("tx:tx",))


def test_basin_map_resumes_and_draws(tmp_path):
    sc = from_mapping(SCENARIO, "tiny")
    out = tmp_path / "b"
    rows = basin.run_basin(sc, out, ("legendre", "geometric"), PLAN, workers=1)
    assert len(rows) == 2 * 24
    statuses = {r["status"] for r in rows}
    assert "undefined" in statuses and statuses & {"converged", "max_iterations"}
    # every row equals the sweep machinery's row for the same cell
    cell = basin.cells(sc, PLAN)[4]
    ref = jobs.run_job(basin._job(sc, cell, "legendre"))
    row = next(r for r in rows if r["run"] == 4 and r["features"] == "legendre")
    assert (row["status"], row["iterations"]) == (ref["status"], ref["iterations"])
    assert row["final_translation_error_m"] == ref["final_translation_error_m"]
    table = (out / "basin.csv").read_text()
    for name in ("basin-tx-pitch.png", "basin-tz-yaw.png", "rings.png", "summary.md"):
        assert (out / name).stat().st_size > 0
    s = json.loads((out / "summary.json").read_text())
    assert set(s["sets"]) == {"legendre", "geometric"} and len(s["sets"]["legendre"]["rings"]) == 2
    # drop half the rows (an interrupted map): running again completes the same table
    lines = table.splitlines(keepends=True)
    (out / "basin.csv").write_text("".join(lines[: 1 + len(lines) // 2]))
    basin.run_basin(sc, out, ("legendre", "geometric"), PLAN, workers=1)
    assert (out / "basin.csv").read_text() == table
    with pytest.raises(InputError, match="same scenario and plan"):
        basin.run_basin(sc, out, ("legendre",), basin.BasinPlan(grid=5), workers=1)


def test_cli_basin(tmp_path, capsys):
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(SCENARIO))
    args = ["basin", str(path), "--features", "legendre", "--slices", "roll:pitch"]
    small = ["--grid", "2", "--rings", "0", "--workers", "1", "--out", str(tmp_path / "o")]
    assert cli.main([*args, *small]) == 0
    assert "| legendre | roll:pitch |" in capsys.readouterr().out
    assert cli.main([*args, "--slices", "roll:up", *small]) == 2
