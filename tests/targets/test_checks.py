"""The checks a kind makes before a run: its defaults, and what each kind adds."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import smooth_poster

from legvs.camera.intrinsics import Intrinsics
from legvs.errors import InputError
from legvs.targets import QUADRILATERAL, SQUARE, PointsTarget, RegionTarget, SceneTarget
from legvs.targets.poses import desired_pose

VIEW = Intrinsics.from_fovy(640, 480, 45.0)


def test_dots_that_overlap_once_drawn_are_refused_only_where_drawn():
    dots = PointsTarget(SQUARE, dot_radius=0.15)
    dots.check(renders=False)
    with pytest.raises(InputError, match=r"target.dot_radius: expected dots that do not overlap"):
        dots.check(renders=True)
    with pytest.raises(InputError, match=r"target.points: expected distinct points"):
        PointsTarget(np.array([[0.0, 0.0], [0.0, 0.0]])).check(renders=False)


def test_a_dense_kind_needs_the_plate_its_goal_view_needs():
    PointsTarget(QUADRILATERAL).check_plate(0.0, 0.5)  # dots: no plate needed
    region = RegionTarget(QUADRILATERAL)
    region.check_plate(0.5, 0.5)
    with pytest.raises(InputError, match=r"target.plate_margin: expected at least 0.500 m"):
        region.check_plate(0.1, 0.5)


def test_the_views_a_kind_refuses():
    dots = PointsTarget(QUADRILATERAL)
    T = desired_pose(dots, 1.0)
    dots.check_view(VIEW, T, "start", goal=False)
    away = T * pin.SE3(np.eye(3), np.array([1.0, 0.0, 0.0]))
    assert dots.in_view(VIEW, T) and not dots.in_view(VIEW, away)
    with pytest.raises(InputError, match=r"start: expected a pose with the whole target in view"):
        dots.check_view(VIEW, away, "start", goal=False)


def test_a_scene_is_seen_by_its_image_centre_and_covers_its_goal_view():
    small = SceneTarget.of(smooth_poster(np.random.default_rng(0), 0.3))  # narrower than the view
    T = pin.SE3(np.eye(3), np.array([0.0, 0.0, -0.5]))
    assert small.in_view(VIEW, T)  # its corners out of view: the image centre on it
    small.check_view(VIEW, T, "start", goal=False)
    with pytest.raises(InputError, match=r"target.width: expected a poster that covers"):
        small.check_view(VIEW, T, "desired", goal=True)
    wide = SceneTarget.of(smooth_poster(np.random.default_rng(0), 3.0))
    wide.check_view(VIEW, T, "desired", goal=True)
