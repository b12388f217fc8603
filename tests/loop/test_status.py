"""Honest statuses: false equilibria, goal tolerances, pose errors modulo symmetry."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

from legvs.cli import main as cli
from legvs.core.geometry import transform_points
from legvs.loop.status import (
    FALSE_EQUILIBRIUM,
    GOAL_TOLERANCE,
    NEAR_GOAL,
    REACH,
    STALLED,
    classify,
    goal_errors,
    goal_tolerance,
    law_reach,
    match_tolerance,
)
from legvs.targets import QUADRILATERAL, SQUARE, PointsTarget, desired_pose
from legvs.targets.poses import equivalent_goals, symmetry_order


def test_symmetry_orders():
    assert symmetry_order(SQUARE) == 4
    assert symmetry_order(QUADRILATERAL) == 1
    rect = np.array([[-0.2, 0.1], [0.2, 0.1], [0.2, -0.1], [-0.2, -0.1]])
    assert symmetry_order(rect) == 2
    hexagon = np.array([[np.cos(a), np.sin(a)] for a in np.arange(6) * np.pi / 3]) + 0.3
    assert symmetry_order(hexagon) == 6


def test_square_pose_errors_are_taken_modulo_its_symmetry():
    tg = PointsTarget(SQUARE)
    T_star = desired_pose(tg, 0.5)
    T_wo = pin.SE3(pin.rpy.rpyToMatrix(0.3, -0.2, 0.5), np.array([0.4, 0.1, 0.2]))
    goals = equivalent_goals(T_wo * T_star, SQUARE, T_wo)
    assert goals.shape == (4, 4, 4)
    # each equivalent goal sees the same image as the goal
    pts = np.c_[SQUARE, np.zeros(4)]
    for G in goals:
        p = transform_points(pin.SE3(G).inverse() * T_wo, pts)
        q = transform_points(T_star.inverse(), pts)
        xy, xy_star = p[:, :2] / p[:, 2:], q[:, :2] / q[:, 2:]
        d = np.linalg.norm(xy[:, None] - xy_star[None], axis=-1)
        assert d.min(axis=1).max() < 1e-12
    # a camera turned by 90 deg + 3 deg about the optical axis is 3 deg from the goal
    turned = T_wo * T_star * pin.SE3(pin.rpy.rpyToMatrix(0, 0, np.radians(93.0)), np.zeros(3))
    et, er = goal_errors(turned.homogeneous[None], goals)
    assert er[0] == pytest.approx(3.0, abs=1e-9) and et[0] < 1e-12
    # the non-symmetric target has one goal: the same pose is 93 deg away
    q = equivalent_goals(T_star, QUADRILATERAL)
    assert q.shape == (1, 4, 4)
    T = T_star * pin.SE3(pin.rpy.rpyToMatrix(0, 0, np.radians(93.0)), np.zeros(3))
    assert goal_errors(T.homogeneous[None], q)[1][0] == pytest.approx(93.0, abs=1e-9)


def test_classification_rule():
    tol = goal_tolerance()
    assert tol == GOAL_TOLERANCE == (1e-3, 0.1) and goal_tolerance(0.002) == (0.002, 0.1)
    ok = classify("converged", "converged after 9 iterations", 5e-7, 1e-6, 1e-7, 1e-5, tol)
    assert ok[0] == "converged"
    fe = classify("converged", "converged after 9 iterations", 5e-7, 1e-6, 0.345, 40.2, tol)
    assert fe[0] == FALSE_EQUILIBRIUM and "345 mm" in fe[1] and "40.2 deg" in fe[1]
    # rotation alone beyond the near-goal tolerance is enough
    assert classify("converged", "", 5e-7, 1e-6, 1e-7, 0.6, tol)[0] == FALSE_EQUILIBRIUM
    # at s*, beyond the goal tolerance, within 5 mm and 0.5 deg: near the goal, never a
    # false equilibrium
    near = classify("stagnated", "m", 3e-3, 1e-2, 2e-3, 0.2, tol)
    assert near[0] == NEAR_GOAL and "within the near-goal tolerance 5 mm" in near[1]
    assert classify("stagnated", "", 3e-3, 1e-2, 4.9e-3, 0.49, tol)[0] == NEAR_GOAL
    assert classify("stagnated", "", 3e-3, 1e-2, 5.1e-3, 0.1, tol)[0] == FALSE_EQUILIBRIUM
    # stopped away from s* (above the match tolerance): stalled, wherever the camera is
    assert classify("stagnated", "", 0.5, 1e-2, 0.176, 10.0, tol)[0] == STALLED
    assert classify("stagnated", "", 0.5, 1e-2, 2e-3, 0.2, tol)[0] == STALLED
    # a stop within the goal tolerance is converged, whatever |s - s*|
    assert classify("stagnated", "m", 0.5, 1e-2, 5e-4, 0.05, tol) == ("converged", "m")
    # the budget: converged within the goal tolerance, else left alone
    assert classify("max_iterations", "m", 5e-7, 1e-6, 5e-4, 0.05, tol)[0] == "converged"
    assert classify("max_iterations", "m", 5e-7, 1e-6, 0.3, 40.0, tol) == ("max_iterations", "m")
    assert classify("target_lost", "m", 5e-7, 1e-6, 1e-7, 0.0, tol) == ("target_lost", "m")
    # a real camera (pose unknown): at s* within the match tolerance, or stalled
    assert classify("stagnated", "m", 0.004, 0.01, None, None, tol)[0] == "converged"
    assert classify("stagnated", "m", 0.04, 0.01, None, None, tol)[0] == STALLED


def test_the_law_reach_tells_noise_from_a_local_minimum():
    rng = np.random.default_rng(1)
    L = rng.normal(size=(10, 6))
    assert law_reach(L[:6], rng.normal(size=6)) == pytest.approx(1.0)  # 6 features: any e
    noise = np.mean([law_reach(L, rng.normal(size=10)) for _ in range(200)])
    assert noise == pytest.approx(1.0, abs=0.1) and noise >= REACH
    q = np.linalg.qr(L, mode="complete")[0][:, 6:]  # outside the range of L: L^+ e = 0
    stuck = q @ rng.normal(size=4) + 0.05 * rng.normal(size=10)
    assert law_reach(L, stuck) < 0.2


def test_match_tolerance_is_the_floor_or_the_jitter_never_below_feature_tol():
    assert match_tolerance(1e-6, 3.0, None, 0.0) == 1e-6
    assert match_tolerance(1e-6, 3.0, 1e-3, 2e-4) == pytest.approx(3e-3)
    assert match_tolerance(1e-6, 3.0, 1e-4, 2e-3) == pytest.approx(6e-3)
    assert match_tolerance(1e-6, 0.0, 1e-3, 2e-3) == 1e-6


def test_the_reported_start_ends_as_a_false_equilibrium(tmp_path):
    """A start where legendre reaches s = s* 345 mm from the goal; exit status 1."""
    args = [
        "run",
        "scenarios/sim_quad.yaml",
        *("--set", "noise.pixel_sigma=0", "--set", "control.max_iterations=1500"),
        *("--set", "start.translation=[-0.1146,-0.1047,-0.0387]"),
        *("--set", "start.rpy_deg=[-10.01,-14.46,10.89]", "--set", "output.plots=false"),
    ]
    assert cli.main([*args, "--out", str(tmp_path / "a")]) == 1
    s = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert s["status"] == FALSE_EQUILIBRIUM and not s["converged"]
    assert s["final_feature_error"] < 1e-6 and s["final_translation_error_m"] > 0.3
    # a looser goal tolerance (key control.goal_translation_tol / goal_rotation_tol) accepts it
    loose = ["--set", "control.goal_translation_tol=1.0", "--set", "control.goal_rotation_tol=90"]
    assert cli.main([*args, *loose, "--out", str(tmp_path / "b")]) == 0
    # the geometric set reaches the goal pose from there
    assert cli.main([*args, "--features", "geometric", "--out", str(tmp_path / "c")]) == 0
