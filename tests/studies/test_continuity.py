"""The largest step of each feature against its neighbours, on a hand-made record."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from studies import continuity


def test_a_jump_is_found_at_its_iteration_with_its_ratio():
    s = np.c_[np.arange(30) * 1e-3, np.arange(30) * 2e-3]
    s[12:, 1] += 0.05  # feature y jumps between iterations 11 and 12
    tr = SimpleNamespace(s=s, names=("x", "y"))
    (x, step_x, _, ratio_x, _), (y, step_y, k, ratio_y, local) = continuity.largest_steps(tr)
    assert (x, y) == ("x", "y")
    assert step_x == pytest.approx(1e-3) and ratio_x == pytest.approx(1.0)  # steady: no jump
    assert k == 12 and step_y == pytest.approx(0.052) and local == pytest.approx(2e-3)
    assert ratio_y == pytest.approx(0.052 / 2e-3)
