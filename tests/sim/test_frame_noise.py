"""The free-flying camera's frame-noise model against grey-level moments of noisy frames."""

from __future__ import annotations

import numpy as np
import pytest

from legvs.camera.intrinsics import Intrinsics
from legvs.errors import InputError, LegvsError, TargetLost
from legvs.sim.frame_noise import FrameNoise, measurement_window, noisy_moments
from legvs.vision.dense import dense_moments

INTR = Intrinsics.from_fovy(640, 480, 75.0)
ENTRIES = [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2), (2, 1), (0, 3)]


def frame() -> tuple[np.ndarray, np.ndarray]:
    """A white plate (240) with black ink in columns 250..339, rows 180..259 and a grey
    patch; and the ink's corners in normalized coordinates (edges on pixel boundaries)."""
    d = np.zeros((480, 640))
    d[180:260, 250:340] = 1.0
    d[200:230, 270:300] = 0.4
    corners_px = np.array([[249.5, 179.5], [339.5, 179.5], [339.5, 259.5], [249.5, 259.5]])
    xy = (corners_px - [INTR.u0, INTR.v0]) / [INTR.px, INTR.py]
    return 240.0 * (1.0 - d), xy


def test_window_is_the_one_dense_moments_finds():
    grey, ink = frame()
    assert measurement_window(ink, INTR) == dense_moments(grey, INTR, 3).window
    with pytest.raises(TargetLost, match="border"):
        measurement_window(ink + np.array([1.0, 0.0]), INTR)


@pytest.mark.parametrize("sigma", [1.0, 4.0])
def test_noise_model_has_the_distribution_of_noisy_frames(sigma):
    grey, ink = frame()
    clean = dense_moments(grey, INTR, 3)
    rng = np.random.default_rng(7)
    draws = 400
    measured = np.array([
        dense_moments(grey + rng.normal(0.0, sigma, grey.shape), INTR, 3).moments.m
        for _ in range(draws)
    ])  # fmt: skip
    noise = FrameNoise(sigma)
    window = measurement_window(ink, INTR)
    model = np.array([
        noisy_moments(clean.moments, window, INTR, noise, rng).m for _ in range(draws)
    ])  # fmt: skip
    for p, q in ENTRIES:
        a, b = measured[:, p, q] - clean.moments.m[p, q], model[:, p, q] - clean.moments.m[p, q]
        se = a.std() / np.sqrt(draws)
        assert abs(a.mean()) < 4 * se and abs(b.mean()) < 4 * se, (p, q)
        assert 0.85 < b.std() / a.std() < 1.15, (p, q, b.std() / a.std())
    # the covariance between entries too (e.g. m10 with m30: the same columns' noise)
    ca = np.corrcoef(measured[:, 1, 0], measured[:, 3, 0])[0, 1]
    cb = np.corrcoef(model[:, 1, 0], model[:, 3, 0])[0, 1]
    assert abs(ca - cb) < 0.1 and abs(ca) > 0.5


def test_zero_noise_is_the_identity_and_bad_sigma_is_refused():
    grey, ink = frame()
    m = dense_moments(grey, INTR, 3).moments
    window = measurement_window(ink, INTR)
    out = noisy_moments(m, window, INTR, FrameNoise(0.0), np.random.default_rng(0))
    assert out is m
    with pytest.raises(LegvsError, match=r"noise\.frame_sigma"):
        FrameNoise(-1.0)


def test_free_flying_camera_applies_frame_noise_to_dense_targets_only(tmp_path):
    from legvs.runs import build
    from legvs.scenario import spec as scenario

    root = "scenarios/region.yaml"
    sets = ["backend=kinematic", "noise.frame_sigma=2"]
    exp = build.prepare(scenario.load(root, sets))
    cam = exp.plan.build(6)
    cam.reset(exp.plan.goal)
    clean, noisy = cam.observe(noisy=False).moments.m, cam.observe().moments.m
    rel = np.abs(noisy - clean)[0, 0] / clean[0, 0]
    assert 1e-7 < rel < 1e-2  # noisy, by about sigma / G sqrt(window) / area
    with pytest.raises(InputError, match=r"noise\.frame_sigma: expected 0 for a point target"):
        scenario.load("scenarios/sim_quad.yaml", ["noise.frame_sigma=1"])
