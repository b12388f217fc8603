"""The scene study's operating points, scenarios and table rows, on hand-made rows."""

from __future__ import annotations

import pytest

from studies import scene_report


def run_row(status, mm, deg, goal_iteration):
    return {"status": status, "converged": status == "converged",
            "final_translation_error_m": mm * 1e-3, "final_rotation_error_deg": deg,
            "goal_iteration": goal_iteration}  # fmt: skip


def test_photometric_runs_as_its_authors_and_a_moment_set_at_its_tuned_gain():
    spec, extra, label, hz = scene_report.law("photometric", {})
    assert spec.startswith("photometric:") and hz == 25.0 and "control.gain=30.0" in extra
    assert "control.pseudo_inverse=levenberg-marquardt" in extra and "reference" in label
    spec, extra, label, hz = scene_report.law("tchebichef", {"tchebichef": 8.0})
    assert (spec, extra, hz) == ("tchebichef", ["control.gain=8.0"], 30.0) and "8" in label


@pytest.mark.parametrize("box", list(scene_report.BOXES))
def test_every_run_stops_at_the_goal_pose_within_its_box(box):
    sc = scene_report.scenario("sim_scene.yaml", box, ["control.gain=4.0"])
    assert tuple(sc.sweep.translation_range) == scene_report.BOXES[box][0]
    assert sc.control.translation_tol == 1e-3 and sc.control.rotation_tol == 0.1
    assert sc.control.max_iterations == scene_report.MAX_ITERATIONS and sc.control.gain == 4.0


def test_a_row_counts_converged_runs_and_their_iterations_only():
    rows = [
        run_row("converged", 0.5, 0.05, 10),
        run_row("converged", 0.7, 0.06, 30),
        run_row("near_goal", 3.0, 0.2, None),  # within 5 mm, not converged
        run_row("target_lost", 400.0, 30.0, None),
    ]
    line = scene_report.row("tchebichef", "L^ mean, gain 8", rows, 30.0)
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[2] == "4" and cells[3].startswith("2/4, 50 %")
    assert cells[4].startswith("3/4, 75 %")
    assert cells[5] == "20 / 29"  # median / p95 of 10 and 30 iterations
    assert cells[6] == "0.667 / 0.967"  # the same at 30 Hz [s]
    assert cells[-1] == "converged 2, near_goal 1, target_lost 1"


def test_the_verdict_names_a_difference_only_where_the_intervals_do_not_overlap():
    def rows(k, n):
        return [run_row("converged", 0.5, 0.05, 10)] * k + [run_row("stalled", 50, 5, None)] * (
            n - k
        )

    said = scene_report.verdict({"tchebichef": rows(100, 100), "legendre": rows(60, 100),
                                 "photometric": rows(80, 100)})  # fmt: skip
    assert "`tchebichef` 100/100" in said and said.endswith("more starts than `photometric`.")
    said = scene_report.verdict({"tchebichef": rows(9, 10), "photometric": rows(8, 10)})
    assert said.endswith("no difference the intervals show from `photometric`.")
    said = scene_report.verdict({"legendre": rows(1, 50), "photometric": rows(40, 50)})
    assert said.endswith("fewer starts than `photometric`.")
