"""The free camera renders its target where the pinhole model puts it."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from legvs import T_WO_DEFAULT, RegionTarget, TargetModel, grey_levels
from studies.probes import FreeCamera

SQUARE = np.array([[-0.05, -0.05], [0.05, -0.05], [0.05, 0.05], [-0.05, 0.05]])


def test_a_centred_square_renders_dark_at_the_image_centre_and_moves_with_the_camera():
    cam = FreeCamera(TargetModel(RegionTarget(SQUARE), T_WO_DEFAULT), 64, 48, 60.0)
    try:
        cam.place(pin.SE3(np.eye(3), np.array([0.0, 0.0, -0.5])))
        grey = grey_levels(cam.render())
        assert grey.shape == (48, 64)
        dark = grey < 0.5 * np.median(grey)
        rows, cols = np.nonzero(dark)
        c = cam.intrinsics
        assert abs(cols.mean() - c.u0) < 1.0 and abs(rows.mean() - c.v0) < 1.0
        # the square is 0.1 m wide at 0.5 m: 0.2 px_x pixels
        assert abs((cols.max() - cols.min() + 1) - 0.2 * c.px) <= 2
        cam.place(pin.SE3(np.eye(3), np.array([0.03, 0.0, -0.5])))  # camera to +x: image to -x
        moved = np.nonzero(grey_levels(cam.render()) < 0.5 * np.median(grey))[1]
        assert abs(moved.mean() - cols.mean() + 0.06 * c.px) < 1.0
    finally:
        cam.close()
