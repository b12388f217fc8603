"""The reference example's scene: its texture, poses and starts (no run)."""

from __future__ import annotations

import numpy as np
import pytest

from legvs import load_scenario
from studies import visp_photometric as ref


def test_the_goal_pose_has_no_error_and_the_start_its_own():
    assert ref.pose_errors(np.array([0.0, 0.0, ref.Z_STAR]), np.zeros(3)) == (0.0, 0.0)
    t, tu = np.array(ref.START[0]), np.radians(ref.START[1])
    mm, deg = ref.pose_errors(t, tu)
    assert deg == pytest.approx(np.degrees(np.linalg.norm(tu)))
    T_oc = ref.start_pose(*ref.START)  # the camera centre, seen from the target
    assert np.linalg.norm(T_oc.translation - [0.0, 0.0, -ref.Z_STAR]) * 1e3 == pytest.approx(mm)


def test_random_starts_lie_in_their_box_about_the_example():
    s = ref.random_starts(50, seed=1)
    base = np.r_[ref.START[0], ref.START[1]]
    assert s.shape == (50, 6) and np.array_equal(s, ref.random_starts(50, seed=1))
    assert np.all(np.abs(s - base) <= [0.05] * 3 + [5.0] * 3)


def test_square_texels_keep_the_corners_and_the_scene_reads(tmp_path):
    grey = np.random.default_rng(0).integers(0, 256, (43, 61)).astype(np.uint8)
    fine = ref.square_texels(grey, 1)
    assert fine.shape == (431, 601)
    assert fine[0, 0] == grey[0, 0] and fine[-1, -1] == grey[-1, -1]
    sc = load_scenario(ref.write_scene(tmp_path, fine, 5))
    assert sc.features.set == "photometric" and sc.control.max_iterations == 5
