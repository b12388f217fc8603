"""The path-bound table's rows, on a hand-made comparison."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from studies import path_bound
from studies.agreement import PathComparison


def test_a_row_reports_where_each_bound_holds():
    n = 5
    deviation = np.array([[0.0, 0.0], [2.0, 0.0], [0.5, 0.0], [0.5, 0.0], [0.1, 0.0]])
    bound = np.ones((n, 2))  # broken at iteration 1 only: holds from 2
    c = PathComparison(
        arm=SimpleNamespace(status="converged"),  # type: ignore[arg-type]
        free=SimpleNamespace(status="converged"),  # type: ignore[arg-type]
        floor=1e-4,
        deviation=deviation,
        bound=bound,
        bound_measured=4 * bound,
        twist_error=np.zeros(n),
        error_parts=np.c_[np.full(n, 3e-4), np.zeros((n, 2))],
        error=np.zeros(n),
    )
    assert path_bound.bound_row("er2", "legendre", 0, c) == (
        "| er2 | `legendre` | 0 | converged | converged | 1.0e-04 | 3.0 | 80 % | 2 of 5 "
        "| 100 % | 0.50 |"
    )
