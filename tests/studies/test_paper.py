"""The measures of the paper's claims, on hand-made records."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from legvs import scenario_from_mapping
from legvs.runs import record
from studies import paper


def test_exponential_deviation_of_hand_made_records():
    t = np.arange(50) * 0.1
    e0 = np.array([0.2, -0.1, 0.05])
    error = e0 * np.exp(-0.5 * t)[:, None]
    tr = record.empty_trajectory("converged", "")
    ideal = dataclasses.replace(tr, t=t, error=error)
    assert paper.exponential_deviation(ideal, 0.5) == pytest.approx(0.0, abs=1e-15)
    bumped = error.copy()
    bumped[10, 1] += 0.01  # 0.01 off the exponential, |e(0)|_inf = 0.2
    assert paper.exponential_deviation(dataclasses.replace(ideal, error=bumped), 0.5) == (
        pytest.approx(0.05)
    )
    assert paper.exponential_deviation(ideal, 0.4) > 0.05  # another gain is not the same decay
    assert np.isnan(paper.exponential_deviation(ideal, object()))  # adaptive gain: n/a
    assert np.isnan(paper.exponential_deviation(tr, 0.5))  # no iteration: n/a


@pytest.mark.parametrize("target", ["square", "quadrilateral"])
def test_the_noise_scenario_is_a_valid_free_flying_scenario(target):
    sc = scenario_from_mapping(paper.noise_scenario(target, 600), f"noise-{target}")
    assert sc.backend == "kinematic" and sc.target.shape == target
    assert sc.control.max_iterations == 600 and sc.control.gain == 0.5


def test_file_stems_are_portable():
    assert paper.file_stem("geometric:invariants=pxpy") == "geometric-pxpy"
    assert paper.file_stem("legendre") == "legendre"
