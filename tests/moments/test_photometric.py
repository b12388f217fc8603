"""Weighted photometric moments: the border weight, the sums, and ``L_m`` against finite
differences of rendered (warped) frames at tilted poses."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from helpers import fd_jacobian, smooth_poster

from legvs.camera.intrinsics import Intrinsics
from legvs.errors import InputError
from legvs.moments.interaction import interaction_row
from legvs.moments.photometric import BorderWeight, interaction_parts, weighted_moments
from legvs.moments.planar import plane_homography
from legvs.targets.scene import SceneTarget

INTR = Intrinsics.from_fovy(320, 240, 60.0)


def test_parts_reduce_to_the_region_formula_without_a_weight_gradient(rng):
    """With ``dw/dx = dw/dy = 0`` the weighted formula is the plain region one."""
    n = 5
    M = rng.normal(size=(n + 3, n + 3))
    zero = np.zeros_like(M)
    parts = interaction_parts(M, zero, zero, n)
    A, B, C = 0.3, -0.2, 2.0
    L = parts[0] + A * parts[1] + B * parts[2] + C * parts[3]
    for p in range(n + 1):
        for q in range(n + 1 - p):
            ref = np.zeros(6)
            interaction_row(M, True, A, B, C, p, q, ref)
            np.testing.assert_allclose(L[p, q], ref, atol=1e-12)


def test_weight_is_zero_on_the_border_and_one_inside():
    w = BorderWeight(0.5, 2.0)
    img = w.image(160, 120)
    assert img[:2].max() == 0 and img[:, :2].max() == 0 and img[-2:].max() == 0
    assert img[60, 80] == 1.0
    h, dh = w.profile(160, w.band_px(160, 120))
    # the derivative is the profile's slope (smootherstep: C^2)
    np.testing.assert_allclose(np.gradient(h), dh, atol=2e-3)


def test_weighted_moments_are_the_weighted_pixel_sums(rng):
    img = rng.uniform(size=(240, 320))
    w = BorderWeight(0.6, 3.0)
    m = weighted_moments(img, INTR, 3, w)
    v, u = np.mgrid[0:240, 0:320]
    x, y = (u - INTR.u0) / INTR.px, (v - INTR.v0) / INTR.py
    dA = 1.0 / (INTR.px * INTR.py)
    for p, q in [(0, 0), (1, 0), (0, 1), (2, 1), (0, 3)]:
        ref = float(np.sum(w.image(320, 240) * img * x**p * y**q) * dA)
        assert m.m[p, q] == pytest.approx(ref, rel=1e-10)


@pytest.mark.parametrize(
    ("band", "inset", "key"),
    [
        (0.0, 2.0, "target.weight.band"),
        (1.5, 2.0, "target.weight.band"),
        (0.5, -1.0, "target.weight.inset"),
    ],
)
def test_bad_weights_are_refused(band, inset, key):
    with pytest.raises(InputError, match=key):
        BorderWeight(band, inset)


def test_a_weight_without_support_is_refused():
    with pytest.raises(InputError, match=r"target\.weight\.inset"):
        BorderWeight(0.5, 59.5).check(160, 120)


def scene(rng, subsamples=3):
    poster = smooth_poster(rng)
    return dataclasses.replace(SceneTarget.of(poster), subsamples=subsamples).for_camera(INTR, 0.5)


def tilted_poses(rng, n):
    for _ in range(n):
        R = pin.rpy.rpyToMatrix(*np.radians(rng.uniform(-20, 20, 3)))
        t = np.r_[rng.uniform(-0.05, 0.05, 2), 0.0] - R[:, 2] * rng.uniform(0.45, 0.6)
        yield pin.SE3(R, t)


def frame_moments(sc, T_oc, order):
    T_co = T_oc.inverse()
    frame = sc.render(plane_homography(T_co))
    from legvs.vision.config import VisionConfig

    return sc.measure(frame, INTR, order, VisionConfig()).moments


def test_interaction_matrix_matches_finite_differences_of_rendered_frames(rng):
    """``L_m`` (orders <= 4) against central differences of the moments of warped frames
    (3 x 3 samples per pixel; steps of 2 mm / 2 mrad, Richardson: the bilinear texels make
    smaller steps noisy), at tilted poses: each moment's row within 0.3 % of its largest
    entry (the pixel sums' own discretization)."""
    sc = scene(rng)
    idx = [(p, q) for p in range(5) for q in range(5 - p)]
    for T in tilted_poses(rng, 3):
        m = frame_moments(sc, T, 4)
        from legvs.core.geometry import plane_parameters

        plane = plane_parameters(T.inverse())
        assert abs(plane[0]) > 1e-2 and abs(plane[1]) > 1e-2
        L = m.interaction(plane)
        L = np.array([L[p, q] for p, q in idx])

        def value(Tm):
            mm = frame_moments(sc, Tm, 4).m
            return np.array([mm[p, q] for p, q in idx])

        L_fd = fd_jacobian(value, T, h=2e-3)
        err = np.abs(L - L_fd).max(axis=1) / np.abs(L_fd).max(axis=1)
        assert err.max() < 3e-3, err
