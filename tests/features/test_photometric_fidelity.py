"""The ``photometric`` set run as the reference library runs its photometric servoing example.

``tests/data/visp_photometric.json`` holds ViSP 3.5.0's example ``photometricVisualServoing``
run iteration by iteration on ``tests/data/visp_photometric_texture.png`` (rebuilt by
``scripts/visp_photometric/make_fixture.py``; the example's own poster, Klimt, is GPL-2 and
is not stored: the script also records ViSP on it, which ``scripts/visp_photometric/compare.py``
compares legvs with where ``visp-images-data`` is installed). legvs runs the same scene
(``studies/visp_photometric.py``): the free-flying camera, the same camera, texture,
start, features (7-tap gradient, 10-pixel border, every pixel, ``L`` at the goal) and law
(Levenberg-Marquardt, gain 30 at 25 Hz, ``mu`` 0.01 then 1e-4 from the 90th iteration).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

#: Whole runs of 66,000 features (about 110 iterations): run by .ci/run, not by a bare pytest.
pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):  # type: ignore[no-untyped-def]
    """ViSP's rows and legvs's trajectory, run to the reference's iterations plus 10 %."""
    import cv2

    from legvs.runs.build import prepare, replan_start
    from legvs.runs.execute import simulate
    from legvs.scenario.spec import load
    from studies import visp_photometric as ref

    fixture = json.loads((DATA / "visp_photometric.json").read_text())["texture"]
    grey = cv2.imread(str(DATA / fixture["image"]), cv2.IMREAD_GRAYSCALE)
    rows = np.array(fixture["rows"])
    budget = math.floor(1.1 * len(rows))
    path = ref.write_scene(tmp_path_factory.mktemp("reference"), grey, budget)
    exp = prepare(load(path), str(path))
    tr = simulate(replan_start(exp, ref.start_pose(*ref.START)))
    visp = np.array([ref.pose_errors(r[2:5], r[5:8]) for r in rows])
    return ref, rows, visp, tr, budget


def test_the_texture_is_the_one_the_reference_ran_on(runs):
    ref, *_ = runs
    import cv2

    stored = cv2.imread(str(DATA / "visp_photometric_texture.png"), cv2.IMREAD_GRAYSCALE)
    drawn = ref.texture()
    assert stored.shape == drawn.shape
    assert np.abs(stored.astype(int) - drawn).max() <= 1  # a rounding at .5 may differ


def test_photometric_follows_the_reference_trajectory(runs):
    """Iteration by iteration, the camera's distance and angle to the goal follow ViSP's, and
    so does the sum of squared grey-level errors while it is above ViSP's 8-bit rendering
    noise (legvs's features are the darkness ``1 - g'/255`` of a frame ``g' = 240 g / 255``)."""
    _, rows, visp, tr, _ = runs
    n = len(rows)
    assert len(tr.t) >= n
    mm = tr.translation_error[:n] * 1e3
    deg = tr.rotation_error[:n]
    assert np.all(np.abs(mm - visp[:, 0]) <= 1.0 + 0.01 * visp[:, 0])
    assert np.all(np.abs(deg - visp[:, 1]) <= 0.05 + 0.01 * visp[:, 1])
    cost = (tr.error[:n] ** 2).sum(axis=1) * (255.0**2 / 240.0) ** 2
    big = rows[:, 1] > 1e6
    assert big.sum() > 0.8 * n
    np.testing.assert_allclose(cost[big], rows[big, 1], rtol=0.03)


def test_photometric_reaches_the_goal_within_the_reference_iterations_plus_ten_percent(runs):
    *_, tr, budget = runs
    within = (tr.translation_error <= 1e-3) & (tr.rotation_error <= 0.1)
    assert within.any()
    first = int(np.argmax(within))
    assert first + 1 <= budget
    assert np.all(within[first:])  # and stays there
