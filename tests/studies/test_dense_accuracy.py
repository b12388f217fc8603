"""The dense-accuracy study's measures: exact moments against themselves, and its poses."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from legvs import MultiPolygon
from studies import dense_accuracy as da


def test_errors_of_the_exact_moments_are_zero_and_scale_with_a_shift():
    shape = MultiPolygon.from_rings(da.PENTAGON)
    T_co = pin.SE3(np.eye(3), np.array([0.0, 0.0, da.DEPTH]))
    m = shape.moments(T_co, 4).m
    assert da.errors(m, m) == (0.0, 0.0, 0.0)
    grown = m * 1.01  # 1 % more area, the same centroid and shape
    dc, dm00, _ = da.errors(grown, m)
    assert dc == pytest.approx(0.0, abs=1e-9) and dm00 == pytest.approx(0.01)


def test_the_poses_look_at_the_target_from_the_goal_depth():
    shape = MultiPolygon.from_rings(da.PENTAGON)
    poses = da.poses(shape)
    assert set(poses) == {"centre", "tilted", "corner"}
    c = da.centre_of(shape)
    assert np.allclose(poses["centre"].translation, [c[0], c[1], -da.DEPTH])
    # the tilted view orbits the centroid: same distance to it
    pivot = np.r_[c, 0.0]
    assert np.linalg.norm(poses["tilted"].translation - pivot) == pytest.approx(da.DEPTH)


def test_the_targets_are_the_four_kinds():
    assert list(da.targets()) == ["polygon", "curve", "letter.png", "texture"]
