"""Geometric and Legendre moments against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from legvs.camera.intrinsics import Intrinsics
from legvs.errors import InputError
from legvs.moments import (
    central_moments,
    image_moments,
    legendre_coefficients,
    legendre_from_geometric,
    legendre_polynomial,
    points_moments,
    polygon_moments,
)
from legvs.moments.geometric import rotated_moments


def test_points_moments_are_plain_sums(rng):
    xy = rng.normal(size=(7, 2))
    m = points_moments(xy, 6).m
    for p in range(7):
        for q in range(7 - p):
            assert m[p, q] == pytest.approx(np.sum(xy[:, 0] ** p * xy[:, 1] ** q), rel=1e-12)
    assert m[0, 0] == 7
    assert m[6, 1] == 0.0  # above the order: zero, not garbage


@pytest.mark.parametrize("orientation", [1, -1])
def test_rectangle_closed_form_either_orientation(orientation):
    x0, x1, y0, y1 = -0.1, 0.3, 0.05, 0.25
    rect = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])[::orientation]
    m = polygon_moments(rect, 8).m
    for p in range(9):
        for q in range(9 - p):
            exact = (x1 ** (p + 1) - x0 ** (p + 1)) * (y1 ** (q + 1) - y0 ** (q + 1))
            assert m[p, q] == pytest.approx(exact / ((p + 1) * (q + 1)), rel=1e-10, abs=1e-16)


def test_ellipse_central_moments():
    a, b, n = 0.3, 0.1, 4000
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    poly = np.c_[0.2 + a * np.cos(t), -0.1 + b * np.sin(t)]
    mu = central_moments(polygon_moments(poly, 4))
    # Inscribed polygon: relative error ~ (2 pi / n)^2 / 6
    assert mu[0, 0] == pytest.approx(np.pi * a * b, rel=1e-5)
    assert mu[2, 0] == pytest.approx(np.pi * a**3 * b / 4, rel=1e-5)
    assert mu[0, 2] == pytest.approx(np.pi * a * b**3 / 4, rel=1e-5)
    assert mu[4, 0] == pytest.approx(np.pi * a**5 * b / 8, rel=1e-5)
    assert mu[2, 2] == pytest.approx(np.pi * a**3 * b**3 / 24, rel=1e-5)
    assert abs(mu[1, 1]) < 1e-12 and abs(mu[3, 0]) < 1e-12


def test_polygon_matches_rasterized_image(rng):
    intr = Intrinsics(800.0, 800.0, 399.5, 299.5, 800, 600)
    poly = np.array([[-0.2, -0.15], [0.25, -0.1], [0.1, 0.2], [-0.15, 0.12]])
    # Supersampled rasterization of the polygon (point-in-polygon by winding sign)
    ss = 4
    u = (np.arange(800 * ss) + 0.5) / ss - 0.5
    v = (np.arange(600 * ss) + 0.5) / ss - 0.5
    X, Y = np.meshgrid((u - intr.u0) / intr.px, (v - intr.v0) / intr.py)
    inside = np.ones_like(X, dtype=bool)
    for (xa, ya), (xb, yb) in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        inside &= (xb - xa) * (Y - ya) - (yb - ya) * (X - xa) >= 0
    img = inside.reshape(600, ss, 800, ss).mean(axis=(1, 3))
    mi = central_moments(image_moments(img, intr, 6))
    mp = central_moments(polygon_moments(poly, 6))
    for p, q in [(0, 0), (2, 0), (1, 1), (0, 2), (3, 0), (2, 2), (4, 2)]:
        scale = mp[0, 0] * 0.2 ** (p + q)
        assert abs(mi[p, q] - mp[p, q]) < 2e-3 * scale, (p, q)


def test_image_moments_are_exact_per_pixel():
    intr = Intrinsics(10.0, 10.0, 4.5, 4.5, 10, 10)
    img = np.zeros((10, 10))
    img[2:5, 3:8] = 1.0  # rows 2..4, columns 3..7
    m = image_moments(img, intr, 3).m
    x0, x1 = (2.5 - 4.5) / 10, (7.5 - 4.5) / 10
    y0, y1 = (1.5 - 4.5) / 10, (4.5 - 4.5) / 10
    assert m[0, 0] == pytest.approx((x1 - x0) * (y1 - y0))
    assert m[2, 1] == pytest.approx((x1**3 - x0**3) / 3 * (y1**2 - y0**2) / 2)


def test_legendre_coefficients_match_numpy():
    a = legendre_coefficients(8)
    for n in range(9):
        ref = np.polynomial.legendre.leg2poly(np.eye(9)[n])
        assert np.allclose(a[n, : n + 1], ref[: n + 1], atol=1e-12)


def test_legendre_orthogonality():
    x, w = np.polynomial.legendre.leggauss(20)
    for m in range(7):
        for n in range(7):
            integral = np.sum(w * legendre_polynomial(m, x) * legendre_polynomial(n, x))
            assert integral == pytest.approx(2 / (2 * n + 1) if m == n else 0.0, abs=1e-12)


def test_legendre_moments_of_the_unit_square_are_a_delta():
    # f = 1 on [-1, 1]^2: lambda_pq = c_pq int P_p int P_q = delta_p0 delta_q0
    sq = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float)
    lam = legendre_from_geometric(polygon_moments(sq, 6).m)
    expected = np.zeros_like(lam)
    expected[0, 0] = 1.0
    assert np.allclose(lam, expected, atol=1e-12)


def test_legendre_moments_reconstruct_a_polynomial_density():
    # Region [-1,1]^2 with points sampled by Gauss quadrature: f(x, y) = P_2(x) P_1(y) has
    # lambda_21 = c_21 (2/5)(2/3) = 1, all others 0 (up to order 4).
    x, w = np.polynomial.legendre.leggauss(8)
    X, Y = np.meshgrid(x, x)
    W = np.outer(w, w) * legendre_polynomial(2, X) * legendre_polynomial(1, Y)
    m = np.zeros((5, 5))
    for p in range(5):
        for q in range(5 - p):
            m[p, q] = np.sum(W * X**p * Y**q)
    lam = legendre_from_geometric(m)
    expected = np.zeros((5, 5))
    expected[2, 1] = 1.0
    assert np.allclose(lam, expected, atol=1e-12)


def test_rotation_matrix_rotates_moments(rng):
    xy = rng.normal(size=(6, 2))
    theta = 0.7
    c, s = math.cos(theta), math.sin(theta)
    rotated = xy @ np.array([[c, -s], [s, c]])  # z e^(-i theta)
    m = rotated_moments(points_moments(xy, 5), theta)
    assert np.allclose(m, points_moments(rotated, 5).m, atol=1e-12)


@pytest.mark.parametrize("bad", [np.zeros((0, 2)), np.zeros((3, 3)), np.zeros(4)])
def test_bad_point_arrays_are_rejected(bad):
    with pytest.raises(InputError, match="points"):
        points_moments(bad, 3)


def test_degenerate_polygon_is_rejected():
    with pytest.raises(InputError, match="polygon"):
        polygon_moments([[0, 0], [1, 1], [2, 2]], 2)
