"""The Zernike set: its values are the Zernike moments of the normalized target, its tilt
features are invariant to similarities, and its L* is full rank at the shipped goals."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import moments_of, observe

from legvs.features import make_feature_set
from legvs.targets import QUADRILATERAL, SQUARE

TARGETS = {"square": SQUARE, "quadrilateral": QUADRILATERAL}


def bound_at_goal(pts: np.ndarray, kind: str, options=None):
    fs = make_feature_set("zernike", options)
    xy, plane = observe(pin.SE3(np.eye(3), np.r_[pts.mean(0), -0.5]), pts)
    b = fs.bind(moments_of(xy, kind, fs.moment_order()), 0.5)
    return b, b.evaluate(moments_of(xy, kind, b.moment_order()), plane)


def test_values_are_zernike_moments_of_the_normalized_points(rng):
    """``theta = -arg(Z22)/2`` and ``z33r + i z33i = (4/pi) <conj(zeta)^3>`` of the points,
    computed here from their definition (complex numbers, no moment table)."""
    pts = rng.normal(size=(7, 2)) * 0.1
    fs = make_feature_set("zernike").bind(moments_of(pts, "points", 5), 0.5)
    fv = fs.evaluate(moments_of(pts, "points", 5), (0.0, 0.0, 2.0))
    z = pts[:, 0] + 1j * pts[:, 1]
    z = z - z.mean()
    theta = -np.angle(np.mean(np.conj(z) ** 2)) / 2
    zeta = z * np.exp(-1j * theta) / np.sqrt(np.mean(np.abs(z) ** 2))
    z33 = 4 / np.pi * np.mean(np.conj(zeta) ** 3)
    assert fv.s[5] == pytest.approx(theta, abs=1e-12)
    assert fv.s[3] == pytest.approx(z33.real, abs=1e-12)
    assert fv.s[4] == pytest.approx(z33.imag, abs=1e-12)


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("kind", ["points", "region"])
def test_z33_is_invariant_to_translation_scale_and_roll_at_parallel_poses(target, kind):
    pts = TARGETS[target]
    b, _ = bound_at_goal(pts, kind)
    rng = np.random.default_rng(3)
    for _ in range(5):
        R = pin.rpy.rpyToMatrix(0.0, 0.0, rng.uniform(-0.6, 0.6))
        T = pin.SE3(R, np.r_[pts.mean(0) + rng.uniform(-0.05, 0.05, 2), -rng.uniform(0.4, 1.0)])
        xy, plane = observe(T, pts)
        fv = b.evaluate(moments_of(xy, kind, b.moment_order()), plane)
        assert np.all(np.abs(fv.L[3:5, [0, 1, 2, 5]]) < 1e-9), fv.L


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("kind", ["points", "region"])
def test_desired_interaction_is_full_rank(target, kind):
    b, fv = bound_at_goal(TARGETS[target], kind)
    assert b.names()[-1] == ("theta4" if target == "square" else "alpha")
    assert np.linalg.matrix_rank(fv.L, tol=1e-8) == 6
    assert np.linalg.cond(fv.L) < 15
