"""The report forms of rates, on counts whose intervals are known."""

from __future__ import annotations

import pytest

from legvs import rate_text, wilson_interval
from studies import stats


def test_rates_carry_the_wilson_interval():
    lo, hi = wilson_interval(18, 20)
    assert stats.rate_with_interval(18, 20) == f"90.0 % [{100 * lo:.0f}-{100 * hi:.0f}]"
    assert stats.rate_with_interval(18, 20) == "90.0 % [70-97]"
    assert rate_text(18, 20) == "90 % [70-97]"  # the CLI's form, no decimal
    assert stats.count_with_interval(18, 20) == "18/20 [70-97 %]"
    assert stats.percent(1, 8) == "12.5 %"


@pytest.mark.parametrize("fn", [stats.percent, stats.rate_with_interval, stats.count_with_interval])
def test_no_run_is_no_rate(fn):
    assert fn(0, 0) in ("n/a", "0/0")


def test_statuses_are_counted_and_listed_by_name():
    rows = [{"status": s} for s in ("target_lost", "converged", "converged", "stalled")]
    counts = stats.status_counts(rows)
    assert counts == {"target_lost": 1, "converged": 2, "stalled": 1}
    assert list(counts) == ["target_lost", "converged", "stalled"]  # first met
    assert stats.statuses_text(counts) == "converged 2, stalled 1, target_lost 1"
    assert stats.converged_percent(rows) == "50 %"
    assert stats.converged_percent([]) == "n/a"


def test_median_and_p95():
    assert stats.median_p95([1.0, 2.0, 3.0, 4.0, 5.0]) == "3 / 4.8"
    assert stats.median_p95([10.0, 20.0], "{:.0f}") == "15 / 20"
    assert stats.median_p95([]) == "-"
