"""The sets that read a scene: the photometric pixels and the Tchebichef moments."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import smooth_poster

from legvs.camera.intrinsics import Intrinsics
from legvs.errors import InputError
from legvs.features import make_feature_set
from legvs.features.photometric import MAX_PIXELS
from legvs.features.tchebichef import normalized_basis, tchebichef_basis
from legvs.moments import polygon_moments
from legvs.moments.planar import plane_homography
from legvs.targets import SceneTarget
from legvs.vision.config import VisionConfig

INTR = Intrinsics.from_fovy(320, 240, 60.0)


@pytest.fixture
def goal(rng):
    sc = SceneTarget.of(smooth_poster(rng)).for_camera(INTR, 0.5)
    frame = sc.render(plane_homography(pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.5]))))
    return sc.measure(frame, INTR, 6, VisionConfig()).moments


def test_photometric_keeps_a_pixel_grid_inside_the_border(goal):
    fs = make_feature_set("photometric").bind(goal, 0.5)
    rows, cols = fs.grid
    assert len(rows) * len(cols) <= MAX_PIXELS
    assert min(rows) >= 8 and max(rows) < 240 - 8 and min(cols) >= 8 and max(cols) < 320 - 8
    fv = fs.evaluate(goal, (0.0, 0.0, 2.0))
    assert fv.s.shape == (len(rows) * len(cols),) and fv.L.shape == (len(fv.s), 6)
    full = make_feature_set("photometric", {"stride": 1, "border": 10}).bind(goal, 0.5)
    assert len(full.names()) == 220 * 300


def test_the_scene_sets_refuse_plain_moments():
    square = polygon_moments(np.array([[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]]), 6)
    for name in ("photometric", "tchebichef"):
        with pytest.raises(InputError, match="scene"):
            make_feature_set(name).bind(square, 0.5)


def test_tchebichef_polynomials_are_orthonormal_on_the_grid():
    N, n = 37, 6
    C = tchebichef_basis(N, n)
    t = (2.0 * np.arange(N) - N + 1) / N
    T = (t[:, None] ** np.arange(n + 1)) @ C.T  # T[u, p] = t_p(u)
    np.testing.assert_allclose(T.T @ T, np.eye(n + 1), atol=1e-10)
    # the same polynomials in the normalized coordinate of a camera
    B = normalized_basis(N, n, 50.0, 18.0)
    x = (np.arange(N) - 18.0) / 50.0
    np.testing.assert_allclose((x[:, None] ** np.arange(n + 1)) @ B.T, T, atol=1e-9)


def test_tchebichef_is_one_at_the_goal_and_lists_its_moments(goal):
    fs = make_feature_set("tchebichef", {"order": 2}).bind(goal, 0.5)
    assert fs.names() == ("T00", "T10", "T01", "T20", "T11", "T02")
    fv = fs.evaluate(goal, (0.0, 0.0, 2.0))
    assert fv.s[0] == pytest.approx(1.0)


@pytest.mark.parametrize("bad", [{"order": 0}, {"order": 9}, {"gradient": "canny"}])
def test_bad_options_are_refused(bad):
    name = "tchebichef" if "order" in bad else "photometric"
    with pytest.raises(InputError, match="options"):
        make_feature_set(name, bad)


def test_photometric_matches_the_reference_librarys_luminance_feature():
    """``tests/data/visp_luminance.json``: ``vpFeatureLuminance`` of ViSP 3.5.0 on an 80x60
    image (px 100, py 110, u0 39.5, v0 29.5, Z 0.7; its border of 10 pixels, its 7-tap
    derivative; rebuilt by ``scripts/visp_luminance/make_fixture.py``). Its ``s`` is the grey
    level ``g``, ours the darkness ``1 - g/255``: the
    same features up to that map, so ``L_ours = -L_visp / 255``."""
    import json
    from pathlib import Path

    from legvs.moments.photometric import BorderWeight, weighted_moments

    ref = json.loads((Path(__file__).parents[1] / "data" / "visp_luminance.json").read_text())
    g = np.array(ref["image"], dtype=float)
    H, W = g.shape
    intr = Intrinsics(ref["px"], ref["py"], ref["u0"], ref["v0"], W, H)
    m = weighted_moments(1.0 - g / 255.0, intr, 1, BorderWeight())
    fs = make_feature_set("photometric", {"gradient": "7tap", "stride": 1, "border": ref["border"]})
    fs = fs.bind(m, ref["Z"])
    rows, cols = fs.grid
    assert [[r, c] for r in rows for c in cols] == ref["pixels"]
    fv = fs.evaluate(m, (0.0, 0.0, 1.0 / ref["Z"]))
    np.testing.assert_allclose(1.0 - np.array(ref["s"]) / 255.0, fv.s, atol=1e-15)
    L = -np.array(ref["L"]) / 255.0
    assert np.abs(fv.L - L).max() <= 1e-9 * np.abs(L).max()  # the fixture's 10 digits


def test_normalized_tchebichef_is_invariant_to_a_lighting_change(rng):
    """``normalize``: a gain and offset of the grey levels leave ``s`` unchanged, exactly
    (up to the float32 frame), where the plain moments move."""
    sc = SceneTarget.of(smooth_poster(rng)).for_camera(INTR, 0.5)
    T = pin.SE3(pin.rpy.rpyToMatrix(0.1, -0.05, 0.2), np.array([0.02, -0.01, 0.5]))
    frame = sc.render(plane_homography(T))
    m = sc.measure(frame, INTR, 4, VisionConfig()).moments
    lit = sc.measure(frame, INTR, 4, VisionConfig(lighting=(1.3, -20.0))).moments
    for normalize, moved in ((True, False), (False, True)):
        fs = make_feature_set("tchebichef", {"normalize": normalize}).bind(m, 0.5)
        a, b = fs.evaluate(m, (0.0, 0.0, 2.0)).s, fs.evaluate(lit, (0.0, 0.0, 2.0)).s
        assert (np.abs(a - b).max() > 1e-2) == moved, np.abs(a - b).max()
        if normalize:
            np.testing.assert_allclose(a, b, atol=1e-6)
            assert len(a) == 9 and np.linalg.norm(a) == pytest.approx(1.0)
