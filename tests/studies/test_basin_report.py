"""The basin report's scenarios and box rows, on hand-made rows."""

from __future__ import annotations

import pytest

from studies import basin_report


def rows(**counts: int) -> list[dict]:
    return [{"status": s} for s, n in counts.items() for _ in range(n)]


def test_a_box_row_counts_the_goal_pose_and_false_equilibria():
    line = basin_report.box_row("legendre", "A", rows(converged=18, false_equilibrium=2))
    assert line == (
        "| legendre | A: +-(0.12, 0.12, 0.2) m, +-(20.0, 20.0, 40.0) deg | 20 | "
        "90.0 % [70-97] | 10.0 % | converged 18, false_equilibrium 2 |"
    )


@pytest.mark.parametrize("target", list(basin_report.TARGET_FILES))
def test_each_target_runs_free_flying_and_noise_free_in_its_box(target):
    sc = basin_report.scenario(target, "B", ["control.gain=0.7"])
    assert sc.backend == "kinematic" and sc.noise.pixel_sigma == 0
    assert tuple(sc.sweep.translation_range) == basin_report.BOXES["B"][0]
    assert tuple(sc.sweep.rotation_range_deg) == basin_report.BOXES["B"][1]
    assert sc.control.max_iterations == 1500 and sc.control.gain == 0.7  # the extra override
