"""The poster and its warped view: geometry, area filtering, continuity under sub-pixel motion."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from helpers import smooth_poster

from legvs.camera.intrinsics import Intrinsics
from legvs.moments.planar import plane_homography
from legvs.targets.poster import Poster, warp

INTR = Intrinsics.from_fovy(160, 120, 60.0)


def fronto(depth: float = 0.5, dx: float = 0.0) -> np.ndarray:
    """Plane-to-image homography of a camera at ``(dx, 0, -depth)`` looking along +z."""
    return plane_homography(pin.SE3(np.eye(3), np.array([-dx, 0.0, depth])))


def test_a_fronto_parallel_view_samples_the_poster_where_its_pixels_look(rng):
    """Pixel (u, v) sees the plane point ((u - u0)/px Z, (v - v0)/py Z): the warp returns the
    poster's bilinear value there (one sample per pixel)."""
    poster = smooth_poster(rng)
    d = warp(poster, fronto(), INTR, 1, 0)
    D = np.asarray(poster.darkness, dtype=float)
    t = poster.texel
    for u, v in [(10, 7), (80, 60), (151, 113)]:
        X = (u - INTR.u0) / INTR.px * 0.5
        Y = (v - INTR.v0) / INTR.py * 0.5
        c, r = (X + poster.width / 2) / t - 0.5, (Y + poster.height / 2) / t - 0.5
        c0, r0 = int(np.floor(c)), int(np.floor(r))
        fc, fr = c - c0, r - r0
        ref = (1 - fr) * ((1 - fc) * D[r0, c0] + fc * D[r0, c0 + 1]) + fr * (
            (1 - fc) * D[r0 + 1, c0] + fc * D[r0 + 1, c0 + 1]
        )
        assert d[v, u] == __import__("pytest").approx(ref, abs=1e-6)


def test_off_the_poster_is_white():
    poster = Poster(np.ones((20, 20)), 0.1)  # a 10 cm black square seen from 0.5 m
    d = warp(poster, fronto(), INTR, 2, 0)
    assert d[0, 0] == 0.0 and d[60, 80] == 1.0


def test_the_view_moves_continuously_under_sub_pixel_motion(rng):
    """The frame's mean darkness along a 0.02-pixel sweep is smooth: its second differences
    stay at the level of a linear interpolation's (no fixed-point sub-texel grid)."""
    poster = smooth_poster(rng)
    step = 0.5 / INTR.px * 0.02  # 0.02 pixel at 0.5 m
    frames = [warp(poster, fronto(dx=k * step), INTR, 2, 0) for k in range(12)]
    m = np.array([f[:, 40:120].sum() for f in frames])
    first = np.diff(m)
    assert np.all(np.abs(np.diff(first)) < 0.05 * np.abs(first).mean())


def test_level_for_picks_the_largest_texel_not_above_the_sample():
    poster = Poster(np.zeros((256, 512)), 0.512)  # 1 mm texels
    assert poster.level_for(0.5e-3) == 0
    assert poster.level_for(1.9e-3) == 0
    assert poster.level_for(2.1e-3) == 1
    assert poster.level_for(9e-3) == 3
    assert poster.pyramid[1].shape == (128, 256)
