"""The one measurement of a frame (Target.measure): camera frames checked, the lens of a
calibrated camera applied, bit for bit the pinhole's when there is no distortion."""

from __future__ import annotations

import numpy as np
import pytest

from legvs.camera.calibration import Calibration
from legvs.camera.intrinsics import Intrinsics
from legvs.errors import InputError
from legvs.targets import QUADRILATERAL, PointsTarget
from legvs.vision.segment import VisionConfig, camera_frame

INTR = Intrinsics.from_fovy(320, 240, 75.0)


def dots_frame(shift: float = 0.0) -> np.ndarray:
    """The quadrilateral's dots, drawn anti-aliased (4x, area-averaged)."""
    import cv2

    big = np.full((240 * 4, 320 * 4), 255, np.uint8)
    pts = np.array(QUADRILATERAL)
    for x, y in (pts - pts.mean(axis=0)) / 0.6:  # seen from 0.6 m, centred
        u, v = INTR.to_pixels(np.array([[x + shift, y]]))[0]
        cv2.circle(big, (round((4 * u + 1.5) * 16), round((4 * v + 1.5) * 16)), 4 * 6 * 16, 0, -1,
                   cv2.LINE_8, 4)  # fmt: skip
    return cv2.resize(big, (320, 240), interpolation=cv2.INTER_AREA)


def test_a_lens_without_distortion_measures_exactly_as_the_pinhole():
    target, frame = PointsTarget(QUADRILATERAL), dots_frame()
    vision = VisionConfig(centroid="weighted")
    pinhole = target.measure(frame, INTR, 4, vision)
    lens = target.measure(frame, INTR, 4, vision, lens=Calibration.from_intrinsics(INTR))
    assert np.array_equal(pinhole.xy, lens.xy) and np.array_equal(pinhole.moments.m, lens.moments.m)


def test_a_distorted_lens_undistorts_the_measured_points():
    target, frame = PointsTarget(QUADRILATERAL), dots_frame()
    vision = VisionConfig(centroid="weighted")
    cal = Calibration.from_intrinsics(INTR, [-0.2, 0.05, 0.0, 0.0, 0.0])
    det = target.measure(frame, INTR, 4, vision, lens=cal)
    assert np.allclose(det.xy, cal.undistort_points(det.uv), atol=0, rtol=0)
    assert not np.allclose(det.xy, INTR.to_normalized(det.uv))


@pytest.mark.parametrize(
    ("frame", "message"),
    [
        (np.zeros((4, 4, 2), np.uint8), "shape"),
        (np.zeros((4, 4), complex), "dtype"),
        (np.zeros((4, 4), bool), "dtype"),
        (np.full((4, 4), 0.5), r"\[0, 1\]"),
        (np.full((4, 4), np.nan), "finite"),
        (np.full((4, 4), 300), r"\[0, 255\]"),
        (np.array([[object()]]), "dtype"),
    ],
)
def test_frames_that_are_not_camera_images_are_refused(frame, message):
    with pytest.raises(InputError, match=message):
        camera_frame(frame)


def test_camera_frames_of_other_types_become_grey_levels():
    assert camera_frame(np.full((2, 2), 128, np.int64)).dtype == np.uint8
    assert camera_frame(np.full((2, 2), 128.0)).max() == 128
    assert camera_frame(np.full((2, 2), 65535, np.uint16)).max() == 255
