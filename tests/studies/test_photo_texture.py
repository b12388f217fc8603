"""The photo study's test photo and its error measures, on small cases."""

from __future__ import annotations

import numpy as np
import pytest

from legvs import RasterTarget, plane_homography
from studies import photo_texture


def test_the_photo_is_deterministic_8_bit_and_photo_like():
    a = photo_texture.synthetic_photo(30, 45, seed=1)
    assert np.array_equal(a, photo_texture.synthetic_photo(30, 45, seed=1))
    assert a.shape == (30, 45) and 0.0 <= a.min() and a.max() <= 1.0
    assert np.allclose(a * 255, np.round(a * 255))  # 8-bit levels
    assert np.mean(np.diff(a, axis=1) != 0) > 0.9  # nearly every texel differs from the next


def test_relative_errors():
    b = np.array([10.0, -1.0, 1e-9])
    assert photo_texture.rel(b, b) == (0.0, 0.0)
    big, entry = photo_texture.rel(b + np.array([0.0, 0.1, 0.0]), b)
    assert big == pytest.approx(0.01) and entry == pytest.approx(0.1)


def test_the_texel_quadrature_converges_to_the_exact_moments():
    import pinocchio as pin

    shape = RasterTarget.texture(photo_texture.synthetic_photo(6, 8, seed=2), 0.08)
    T_co = pin.SE3(pin.rpy.rpyToMatrix(0.2, -0.1, 0.3), np.array([0.01, -0.02, 0.5]))
    H = plane_homography(T_co)
    exact = shape.view_moments(H, 3)
    errs = [photo_texture.rel(photo_texture.texel_quadrature(shape, H, 3, k), exact)[0]
            for k in (1, 2, 3)]  # fmt: skip
    assert errs[0] > errs[1] > errs[2] and errs[2] < 1e-6
