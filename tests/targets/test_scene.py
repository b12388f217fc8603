"""The scene kind: specs, bad input, the view check, and one measurement for both simulators."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import smooth_poster

from legvs.camera.intrinsics import Intrinsics
from legvs.errors import InputError, TargetLost
from legvs.moments.planar import plane_homography
from legvs.targets import TARGET_KINDS, SceneTarget
from legvs.targets.scene import check_texture
from legvs.vision.config import VisionConfig

INTR = Intrinsics.from_fovy(160, 120, 60.0)


def test_the_scene_kind_is_registered_and_fills_the_view():
    assert TARGET_KINDS["scene"] is SceneTarget
    assert SceneTarget.fills_view and SceneTarget.dense


def test_an_image_without_texture_is_refused():
    with pytest.raises(InputError, match="expected an image with texture"):
        check_texture(np.full((30, 40), 0.3), "target.image (flat.png)")
    check_texture(np.linspace(0, 1, 40)[None, :].repeat(30, 0), "target.image (ramp.png)")


def test_a_scene_has_no_symmetry_and_looks_at_its_centre(rng):
    sc = SceneTarget.of(smooth_poster(rng))
    assert sc.symmetry_order() == 1  # its corners form a rectangle; the image does not
    np.testing.assert_allclose(sc.centroid(), [0.0, 0.0])


def test_the_view_leaving_the_poster_is_a_lost_target(rng):
    sc = SceneTarget.of(smooth_poster(rng, width=0.2)).for_camera(INTR, 0.5)
    far = plane_homography(pin.SE3(np.eye(3), np.array([-2.0, 0.0, 0.5])))  # 2 m aside
    with pytest.raises(TargetLost, match="left the poster"):
        sc.measure(sc.render(far), INTR, 2, VisionConfig())


def test_lighting_and_noise_apply_to_the_frame(rng):
    sc = SceneTarget.of(smooth_poster(rng)).for_camera(INTR, 0.5)
    frame = sc.render(plane_homography(pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.5]))))
    m0 = sc.measure(frame, INTR, 2, VisionConfig()).moments.m
    lit = sc.measure(frame, INTR, 2, VisionConfig(lighting=(1.2, -10.0))).moments.m
    ref = sc.measure(1.2 * frame - 10.0, INTR, 2, VisionConfig()).moments.m
    np.testing.assert_allclose(lit, ref, rtol=1e-5)  # float32 frame against float64
    assert not np.allclose(lit, m0)
    noisy = sc.measure(frame, INTR, 2, VisionConfig(frame_noise=2.0), np.random.default_rng(1))
    assert 0 < np.abs(noisy.moments.m - m0).max() < 0.05 * np.abs(m0).max()


def test_a_supersampled_frame_is_area_averaged_first(rng):
    sc = SceneTarget.of(smooth_poster(rng)).for_camera(INTR, 0.5)
    frame = sc.render(plane_homography(pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.5]))))
    big = np.repeat(np.repeat(frame, 2, axis=0), 2, axis=1)  # 2x larger, same pixels
    a = sc.measure(frame, INTR, 2, VisionConfig()).moments.m
    b = sc.measure(big, INTR, 2, VisionConfig()).moments.m
    np.testing.assert_allclose(a, b, rtol=1e-6)
