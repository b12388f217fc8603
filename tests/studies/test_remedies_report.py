"""The remedies' box rows, on hand-made rows; every variant is a valid scenario."""

from __future__ import annotations

import pytest

from legvs import parse_feature_spec
from studies import remedies_report
from studies.basin_report import scenario


def test_a_box_row_splits_the_statuses():
    rows = [{"status": s} for s in ["converged"] * 7 + ["target_lost", "stalled", "stalled"]]
    assert remedies_report.box_row("square", "legendre", "B", rows) == (
        "| square | legendre | B | 70.0 % [40-89] | 0.0 % | 10.0 % | 20.0 % |"
    )


@pytest.mark.parametrize(("label", "spec", "extra"), remedies_report.VARIANTS)
def test_every_variant_reads(label, spec, extra):
    parse_feature_spec(spec)
    assert scenario("quadrilateral", "A", extra).backend == "kinematic", label
