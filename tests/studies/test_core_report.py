"""The core report's parts that need no long run: the starts, the matrices, one L* section."""

from __future__ import annotations

import numpy as np

from studies import core_report


def test_random_starts_are_seeded_and_within_the_er2_bounds():
    a, b = core_report.random_starts(50, seed=3), core_report.random_starts(50, seed=3)
    assert np.array_equal(np.array(a), np.array(b))
    t = np.array([s[0] for s in a])
    r = np.array([s[1] for s in a])
    assert np.all(np.abs(t[:, :2]) <= 0.1) and np.all((-0.3 <= t[:, 2]) & (t[:, 2] <= 0.0))
    assert np.all(np.abs(r) <= [15.0, 10.0, 30.0])


def test_a_matrix_prints_one_row_per_line():
    text = core_report.fmt_matrix(np.array([[1.0, -0.5], [0.25, 2.0]]))
    assert text.splitlines() == ["       1.0000   -0.5000", "       0.2500    2.0000"]


def test_the_lstar_section_names_every_target_with_its_rank(monkeypatch):
    monkeypatch.setattr(core_report, "SETS", ["geometric"])
    lines = core_report.lstar_section()
    heads = [x for x in lines if x.startswith("### ")]
    assert heads == ["### geometric, square", "### geometric, quadrilateral"]
    assert sum(" rank 6, " in x or x.startswith("undefined: ") for x in lines) == 2
