"""The 95 % Wilson interval of a rate."""

from __future__ import annotations

import numpy as np
import pytest

from legvs.core.stats import rate_text, wilson_interval


def test_known_values_and_bounds():
    lo, hi = wilson_interval(18, 20)
    assert lo == pytest.approx(0.6990, abs=1e-4) and hi == pytest.approx(0.9721, abs=1e-4)
    assert wilson_interval(0, 10)[0] == 0.0 and wilson_interval(10, 10)[1] == pytest.approx(1.0)
    assert wilson_interval(10, 10)[0] == pytest.approx(0.7225, abs=1e-4)
    assert rate_text(20, 20) == "100 % [84-100]"


def test_coverage_is_near_95_percent():
    rng = np.random.default_rng(7)
    for p, n in ((0.9, 20), (0.5, 40), (0.97, 100)):
        k = rng.binomial(n, p, 4000)
        inside = [lo <= p <= hi for lo, hi in (wilson_interval(int(x), n) for x in k)]
        assert 0.92 <= np.mean(inside) <= 0.98, (p, n, np.mean(inside))


def test_bad_counts_are_refused():
    with pytest.raises(ValueError):
        wilson_interval(3, 2)
