"""The accuracy limit of a hand-made L*: along its weakest direction."""

from __future__ import annotations

import numpy as np

from studies import accuracy_limits


def test_the_limit_lies_along_the_weakest_singular_vector():
    L = np.diag([1.0, 1.0, 1.0, 2.0, 2.0, 0.5])  # the weakest: rotation about z
    s_min, t, r = accuracy_limits.limits(L, 1e-3)
    assert s_min == 0.5 and t == 0.0 and r == 2e-3
    # rotate the weak direction into translation and rotation equally
    u = np.r_[0, 0, 1, 0, 0, 1] / np.sqrt(2)
    Q = np.eye(6) - 2 * np.outer(u - np.eye(6)[5], u - np.eye(6)[5]) / np.sum(
        (u - np.eye(6)[5]) ** 2
    )  # the reflection taking e_z-rotation to u
    s_min, t, r = accuracy_limits.limits(L @ Q, 1e-3)
    assert np.isclose(s_min, 0.5) and np.isclose(t, 2e-3 / np.sqrt(2))
    assert np.isclose(r, 2e-3 / np.sqrt(2))
