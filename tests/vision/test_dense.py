"""Targets drawn as textures: exact rasterization, the MuJoCo plate, and grey-level moments
measured in rendered frames against the exact moments (the accuracy targets of
``reports/dense-targets.md`` at a centre and a tilted pose)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from legvs.errors import InputError, TargetLost
from legvs.moments import Moments, central_moments
from legvs.moments.curves import fourier_star
from legvs.moments.multipolygon import MultiPolygon
from legvs.moments.raster import RasterTarget
from legvs.sim.models import T_WO_DEFAULT, TargetModel
from legvs.targets import RegionTarget
from legvs.targets.printing import (
    PlateTexture,
    coverage,
    exact_texture_target,
    rasterize,
    textured_target,
)
from legvs.vision.dense import DenseConfig, area_downsample, dense_moments, grey_levels

OUTER = np.array([[-0.12, 0.08], [0.1, 0.05], [0.15, -0.1], [0.0, -0.02], [-0.1, -0.12]])
HOLE = np.array([[-0.08, 0.0], [-0.03, -0.01], [-0.06, 0.05]])


def test_coverage_is_exact_and_the_print_is_8_bit():
    shape = MultiPolygon.from_rings([(OUTER, [HOLE])])
    lo, texel = np.array([-0.13, -0.13]), 1e-3
    cover = coverage(shape.start, shape.end, lo, texel, (270, 300), 4)
    tex = PlateTexture(cover, lo, np.array([300, 270]) * texel)
    m = exact_texture_target(tex).plane_moments(2).m
    exact = shape.plane_moments(2).m
    assert m[0, 0] == pytest.approx(exact[0, 0], rel=1e-12)  # area: exact
    c, ce = m[[1, 0], [0, 1]] / m[0, 0], exact[[1, 0], [0, 1]] / exact[0, 0]
    assert np.abs(c - ce).max() < 5e-7  # 5e-4 texel: rows sampled at their centres
    assert cover.min() >= -1e-12 and cover.max() <= 1 + 1e-12
    with pytest.raises(InputError, match="texture: expected edges inside the grid"):
        coverage(shape.start, shape.end, lo, texel, (200, 300), 4)
    printed = rasterize(shape, texel=texel, supersample=4).darkness
    assert np.allclose(np.round(255 * printed), 255 * printed, atol=1e-9)
    assert np.abs(printed.sum() * texel**2 / exact[0, 0] - 1) < 1e-4


def test_rasterize_image_target_keeps_its_texels():
    grey = np.random.default_rng(3).integers(0, 256, (6, 9)) / 255.0  # as read from a PNG
    target = RasterTarget.texture(grey, 0.09)
    tex = rasterize(target, texel=2.5e-3)  # texels of 1 cm -> blocks of 4 x 4
    assert tex.darkness.shape == (6 * 4 + 8, 9 * 4 + 8)
    m, ref = exact_texture_target(tex).plane_moments(3).m, target.plane_moments(3).m
    assert np.max(np.abs(m - ref)) < 1e-15


@pytest.fixture(scope="module")
def camera():
    from studies.probes import FreeCamera

    shape = fourier_star(0.1, [(3, 0.22, 0.0), (2, 0.12, 0.5)])
    tm = TargetModel(RegionTarget(OUTER), T_WO_DEFAULT, plate_margin=0.6)
    cam = FreeCamera(tm, supersamples=(1, 2), add_target=textured_target(rasterize(shape), 2))
    yield cam, shape
    cam.close()


@pytest.mark.parametrize("rpy_deg", [(0.0, 0.0, 0.0), (22.0, -17.0, 30.0)])
def test_rendered_texture_moments_are_accurate(camera, rpy_deg):
    cam, shape = camera
    pivot = pin.SE3(np.eye(3), np.zeros(3))
    R = pin.rpy.rpyToMatrix(*np.radians(rpy_deg))
    T_oc = pivot * pin.SE3(R, np.zeros(3)) * pin.SE3(np.eye(3), np.array([0, 0, -0.5]))
    cam.place(T_oc)
    grey = area_downsample(grey_levels(cam.render(2)), 2)
    det = dense_moments(grey, cam.intrinsics, 4, DenseConfig(supersample=2))
    m, ref = det.moments.m, shape.moments(T_oc.inverse(), 4).m
    px = cam.intrinsics.px
    dc = (m[[1, 0], [0, 1]] / m[0, 0] - ref[[1, 0], [0, 1]] / ref[0, 0]) * px
    assert np.abs(dc).max() < 0.02  # px
    assert abs(m[0, 0] / ref[0, 0] - 1) < 5e-4
    mu, mur = central_moments(det.moments), central_moments(Moments(ref, "region"))
    d2 = [mu[2, 0] - mur[2, 0], mu[1, 1] - mur[1, 1], mu[0, 2] - mur[0, 2]]
    assert np.abs(d2).max() / (mur[2, 0] + mur[0, 2]) < 1e-3
    assert det.white == pytest.approx(240.0, abs=1.0)


def test_dense_moments_lost_and_config_errors():
    grey = np.full((48, 64), 240.0, np.float32)
    with pytest.raises(TargetLost, match="no dark target"):
        dense_moments(grey, _intr(), 2)
    grey[:10, :10] = 0.0  # a dark patch cut by the border is not the target
    with pytest.raises(TargetLost, match="no dark target"):
        dense_moments(grey, _intr(), 2)
    grey[20:30, 4:14] = 0.0  # inside, but its margin reaches the border
    with pytest.raises(TargetLost, match="touches the image border"):
        dense_moments(grey, _intr(), 2)
    with pytest.raises(InputError, match=r"vision\.supersample"):
        DenseConfig(supersample=0)


def test_dense_moments_of_a_synthetic_frame_are_its_weights():
    grey = np.full((48, 64), 200.0, np.float32)
    grey[20:26, 30:40] = 50.0  # darkness 0.75
    grey[26, 30:40] = 150.0  # 0.25
    det = dense_moments(grey, _intr(), 1)
    assert det.white == 200.0
    assert det.moments.m[0, 0] == pytest.approx((60 * 0.75 + 10 * 0.25) / _intr().px ** 2)


def _intr():
    from legvs.camera.intrinsics import Intrinsics

    return Intrinsics(50.0, 50.0, 31.5, 23.5, 64, 48)


def test_plate_renders_grey_levels_linearly():
    """Every printed level k renders as round(G (1 - k/255)): linear, no clipping, uniform."""
    from studies.probes import FreeCamera

    ks = np.arange(256).reshape(16, 16)
    dark = np.repeat(np.repeat(ks / 255.0, 20, axis=0), 20, axis=1)  # 16 x 16 patches of 1 cm
    tex = PlateTexture(dark, np.array([-0.08, -0.08]), np.array([0.16, 0.16]))
    tm = TargetModel(RegionTarget(OUTER), T_WO_DEFAULT, plate_margin=0.3)
    cam = FreeCamera(tm, add_target=textured_target(tex))
    try:
        cam.place(pin.SE3(np.eye(3), np.array([0.0, 0.0, -0.3])))
        grey = grey_levels(cam.render())
    finally:
        cam.close()
    white = float(np.median(grey[::8, ::8]))
    assert white == 240.0  # the gain 255 RGB (EMISSION + lights) is 240.0 +- 0.03
    levels, rendered = [], []
    for k in range(0, 256, 5):
        r, c = divmod(k, 16)
        xy = (np.array([c, r]) + 0.5) * 0.01 - 0.08
        u, v = cam.intrinsics.to_pixels(xy / 0.3)
        patch = grey[int(v) - 3 : int(v) + 4, int(u) - 3 : int(u) + 4]
        assert np.ptp(patch) == 0, k  # uniform: the lights do not show
        levels.append(1 - k / 255)
        rendered.append(float(patch[0, 0]))
    gain = np.dot(levels, rendered) / np.dot(levels, levels)
    assert abs(gain - 240.0) < 0.1
    assert np.abs(np.array(rendered) - gain * np.array(levels)).max() <= 0.5 + 1e-2  # rounding


def test_blurred_print_keeps_area_and_centroid():
    shape = MultiPolygon.from_rings([(OUTER, [HOLE])])
    tex = rasterize(shape, texel=1e-3, supersample=4, blur=2e-3)
    assert tex.lo[0] <= OUTER[:, 0].min() - 8e-3  # margin >= 4 blur
    m = exact_texture_target(tex).plane_moments(1).m
    exact = shape.plane_moments(1).m
    assert m[0, 0] == pytest.approx(exact[0, 0], rel=2e-4)  # 8-bit print of the tails
    c, ce = m[[1, 0], [0, 1]] / m[0, 0], exact[[1, 0], [0, 1]] / exact[0, 0]
    assert np.abs(c - ce).max() < 2e-6


def test_frame_noise_leaves_the_moments_unbiased():
    grey = np.full((48, 64), 240.0, np.float32)
    grey[18:30, 24:44] = 0.0
    exact = dense_moments(grey, _intr(), 2).moments.m
    rng = np.random.default_rng(7)
    cfg = DenseConfig(frame_noise=4.0)
    noisy = np.mean([dense_moments(grey, _intr(), 2, cfg, rng).moments.m for _ in range(40)], 0)
    assert noisy[0, 0] == pytest.approx(exact[0, 0], rel=5e-3)
    assert noisy[1, 0] / noisy[0, 0] == pytest.approx(exact[1, 0] / exact[0, 0], abs=2e-3)
