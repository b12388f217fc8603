"""Segmentation on synthetic frames (no rendering): counts, border rejection, moments."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.path import Path

from legvs.camera.intrinsics import Intrinsics
from legvs.errors import TargetLost
from legvs.moments.geometric import central_moments, polygon_moments
from legvs.vision.segment import VisionConfig, detect_dots, detect_region

INTR = Intrinsics.from_fovy(640, 480, 75.0)


def rasterize(inside, size=(480, 640)):
    """White RGB frame, black where a pixel's centre is inside (a renderer without AA)."""
    v, u = np.mgrid[0 : size[0], 0 : size[1]].astype(float)
    ink = inside(np.c_[u.ravel(), v.ravel()]).reshape(size)
    return np.repeat(np.where(ink, 0, 255).astype(np.uint8)[..., None], 3, axis=2)


def frame_with_discs(centres_uv, radius_px=9.0):
    c = np.asarray(centres_uv, dtype=float)
    return rasterize(lambda p: (np.linalg.norm(p[:, None] - c[None], axis=2) < radius_px).any(1))


def test_dot_centroids_are_subpixel_and_order_free():
    uv = np.array([[100.3, 120.7], [400.55, 80.2], [300.1, 400.9], [550.8, 300.4]])
    det = detect_dots(frame_with_discs(uv), 4, INTR, 3, VisionConfig())
    err = np.linalg.norm(det.uv[:, None] - uv[None], axis=2).min(0)
    assert err.max() < 0.15  # binary centroid of a 9 px disc: quantization ~0.1 px
    # Moments do not depend on the order in which the dots were found.
    det2 = detect_dots(frame_with_discs(uv[::-1]), 4, INTR, 3, VisionConfig())
    assert np.allclose(det.moments.m, det2.moments.m)


def test_wrong_count_and_border_blobs_are_target_lost():
    uv = np.array([[100.0, 120.0], [400.0, 80.0], [300.0, 400.0], [3.0, 300.0]])  # last on border
    with pytest.raises(TargetLost, match=r"expected 4 dots.*found 3"):
        detect_dots(frame_with_discs(uv), 4, INTR, 3, VisionConfig())
    det = detect_dots(frame_with_discs(uv[:3]), 3, INTR, 3, VisionConfig(threshold="otsu"))
    assert len(det.uv) == 3


def test_region_moments_match_the_polygon():
    uv = np.array([[200.0, 150.0], [420.0, 170.0], [380.0, 330.0], [300.0, 260.0], [230.0, 340.0]])
    img = rasterize(Path(uv).contains_points)
    det = detect_region(img, INTR, 5, VisionConfig())  # order 5: what the legendre set uses
    exact = polygon_moments(INTR.to_normalized(uv), 5)
    assert abs(det.moments.m[0, 0] / exact.m[0, 0] - 1) < 0.01
    mu, mu_ex = central_moments(det.moments), central_moments(exact)
    m00 = exact.m[0, 0]
    size = np.sqrt((mu_ex[2, 0] + mu_ex[0, 2]) / m00)
    for n in range(2, 6):  # normalized: mu_pq / (m00 size^n); measured errors <= 3.3e-3
        for p in range(n + 1):
            err = abs(mu[p, n - p] - mu_ex[p, n - p]) / (m00 * size**n)
            assert err < 0.006, (p, n - p, err)
    with pytest.raises(TargetLost, match="1 region"):
        detect_region(np.full((480, 640, 3), 255, np.uint8), INTR, 4, VisionConfig())


def test_noise_is_seeded():
    uv = np.array([[100.3, 120.7], [400.55, 80.2], [300.1, 400.9], [550.8, 300.4]])
    img = frame_with_discs(uv)
    cfg = VisionConfig(frame_noise=20.0, centroid_noise_px=0.5)
    a = detect_dots(img, 4, INTR, 3, cfg, np.random.default_rng(3))
    b = detect_dots(img, 4, INTR, 3, cfg, np.random.default_rng(3))
    c = detect_dots(img, 4, INTR, 3, cfg, np.random.default_rng(4))
    assert np.array_equal(a.uv, b.uv) and not np.array_equal(a.uv, c.uv)


@pytest.mark.parametrize("sigma", [0.0, 0.5])
def test_centroid_noise_has_the_requested_standard_deviation(sigma):
    uv = np.array([[100.3, 120.7], [400.55, 80.2], [300.1, 400.9], [550.8, 300.4]])
    img = frame_with_discs(uv)
    cfg = VisionConfig(centroid_noise_px=sigma)
    rng = np.random.default_rng(5)
    exact = detect_dots(img, 4, INTR, 3, VisionConfig()).uv
    d = np.array([detect_dots(img, 4, INTR, 3, cfg, rng).uv - exact for _ in range(300)])
    if sigma == 0:
        assert np.array_equal(d, np.zeros_like(d))
    else:  # 2400 samples: within 4 % of sigma (about 5 standard errors)
        assert d.std() == pytest.approx(sigma, rel=0.04) and abs(d.mean()) < 0.05 * sigma


def test_frame_noise_has_the_requested_standard_deviation():
    """Grey-level noise of sigma on a flat grey frame: with a fixed threshold 20 levels below,
    the ink fraction is the Gaussian tail P(n < -19) (levels are floored), which gives sigma."""
    from math import erf, sqrt

    from legvs.vision.segment import ink_mask

    grey = np.full((480, 640, 3), 128, np.uint8)
    assert not ink_mask(grey, VisionConfig(threshold=108)).any()  # sigma = 0: nothing
    for sigma in (8.0, 12.0):
        cfg = VisionConfig(frame_noise=sigma, threshold=108)
        mask = ink_mask(grey, cfg, np.random.default_rng(9))
        tail = 0.5 * (1 + erf(-19 / (sigma * sqrt(2))))
        assert mask.mean() == pytest.approx(tail, rel=0.06)  # about 4 standard errors
