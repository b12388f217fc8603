"""Free-flying camera and closed-loop convergence."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from legvs.control.law import ServoLaw
from legvs.core.geometry import integrate, plane_parameters, transform_points
from legvs.errors import LegvsError
from legvs.features import make_feature_set
from legvs.loop.runner import RunConfig, simulate_kinematic
from legvs.targets import (
    QUADRILATERAL,
    SQUARE,
    PointsTarget,
    desired_pose,
    make_target,
    offset_pose,
)

# Converged means |s - s*| < 1e-6; these runs then end within 1e-7 m and 7e-6 deg of the
# goal (measured: 4e-8 .. 1e-7 m, 0 .. 6.6e-6 deg), so a goal biased by a micrometre fails.
TOL_T, TOL_R = 5e-7, 5e-5  # [m], [deg]


def test_integration_is_exact_for_a_constant_twist():
    T0 = pin.SE3(pin.rpy.rpyToMatrix(0.1, -0.2, 0.3), np.array([0.1, 0.2, -0.5]))
    v = np.array([0.1, -0.05, 0.2, 0.3, -0.1, 0.2])
    T = T0
    for _ in range(100):
        T = integrate(T, v, 0.01)
    assert np.allclose(T.homogeneous, integrate(T0, v, 1.0).homogeneous, atol=1e-12)


def test_plane_parameters_give_point_depths():
    T_wc = pin.SE3(pin.rpy.rpyToMatrix(0.3, -0.2, 0.5), np.array([0.05, -0.1, -0.7]))
    T_cw = T_wc.inverse()
    p = transform_points(T_cw, np.c_[QUADRILATERAL, np.zeros(4)])
    A, B, C = plane_parameters(T_cw)
    x, y = p[:, 0] / p[:, 2], p[:, 1] / p[:, 2]
    assert np.allclose(1 / p[:, 2], A * x + B * y + C)


def run(name, pts, kind, T0, **law):
    tg = make_target(kind, pts)
    return simulate_kinematic(
        make_feature_set(name),
        tg,
        T0,
        ServoLaw(**law),
        RunConfig(dt=0.05, max_iterations=1500, feature_tol=1e-7),
    )


def starts(pts, kind):
    tg = make_target(kind, pts)
    Ts = desired_pose(tg, 0.5)
    return {
        "ER1": offset_pose(tg, Ts, [0.0, 0.0, -0.5]),
        "ER2": offset_pose(tg, Ts, [0.1, -0.1, -0.3], [15.0, -10.0, 30.0]),
    }


@pytest.mark.parametrize("target", ["square", "quadrilateral"])
@pytest.mark.parametrize("start", ["ER1", "ER2"])
def test_legendre_converges_in_pose(target, start):
    pts = SQUARE if target == "square" else QUADRILATERAL
    tr = run("legendre", pts, "points", starts(pts, "points")[start], gain=0.5)
    assert tr.status == "converged", tr.message
    assert tr.translation_error[-1] < TOL_T and tr.rotation_error[-1] < TOL_R


@pytest.mark.parametrize("start", ["ER1", "ER2"])
def test_geometric_converges_for_the_quadrilateral(start):
    tr = run("geometric", QUADRILATERAL, "points", starts(QUADRILATERAL, "points")[start], gain=0.5)
    assert tr.status == "converged", tr.message
    assert tr.translation_error[-1] < TOL_T and tr.rotation_error[-1] < TOL_R


def test_legendre_region_converges():
    tr = run("legendre", QUADRILATERAL, "region", starts(QUADRILATERAL, "region")["ER2"], gain=0.5)
    assert tr.converged and tr.translation_error[-1] < TOL_T and tr.rotation_error[-1] < TOL_R


def test_target_lost_is_a_status():
    tg = PointsTarget(QUADRILATERAL)
    T0 = offset_pose(tg, desired_pose(tg), [0.6, 0.0, 0.0])
    tr = simulate_kinematic(make_feature_set("legendre"), tg, T0)
    assert tr.status == "target_lost" and tr.iterations == 0 and "field of view" in tr.message


def test_noise_is_seeded():
    pts = QUADRILATERAL
    T0 = starts(pts, "points")["ER2"]
    kw = dict(config=RunConfig(dt=0.05, max_iterations=50), noise_px=0.5)
    a = simulate_kinematic(make_feature_set("legendre"), PointsTarget(pts), T0, seed=3, **kw)
    b = simulate_kinematic(make_feature_set("legendre"), PointsTarget(pts), T0, seed=3, **kw)
    c = simulate_kinematic(make_feature_set("legendre"), PointsTarget(pts), T0, seed=4, **kw)
    assert np.array_equal(a.v_c, b.v_c) and not np.array_equal(a.v_c, c.v_c)


@pytest.mark.parametrize("interaction", ["current", "desired", "mean"])
def test_record_has_one_row_per_iteration(interaction):
    tg = PointsTarget(QUADRILATERAL)
    T0 = offset_pose(tg, desired_pose(tg), [0.05, -0.05, -0.1], [5, -5, 10])
    law = ServoLaw(interaction=interaction)
    tr = simulate_kinematic(make_feature_set("legendre"), tg, T0, law, RunConfig(max_iterations=30))
    n = tr.iterations
    assert n == 30
    assert tr.condition.shape == tr.translation_error.shape == tr.rotation_error.shape == (n,)
    assert tr.L.shape == (n, 6, 6)
    L_hat = {"current": tr.L, "desired": tr.L_star, "mean": 0.5 * (tr.L + tr.L_star)}[interaction]
    assert np.allclose(tr.condition, np.linalg.cond(np.broadcast_to(L_hat, tr.L.shape)))


@pytest.mark.parametrize("sigma", [0.0, 0.5, 2.0])
def test_image_noise_has_the_requested_standard_deviation(sigma):
    """The free-flying camera's pixel noise: zero-mean, standard deviation sigma [px]."""
    from legvs.loop.runner import DEFAULT_INTRINSICS
    from legvs.sim.kinematic import FreeFlyingCamera

    tg = PointsTarget(QUADRILATERAL)
    T = offset_pose(tg, desired_pose(tg), [0.02, -0.01, -0.2], [5, -5, 10])
    cam = FreeFlyingCamera(tg, T, DEFAULT_INTRINSICS, 2, noise_px=sigma, seed=11)
    exact = DEFAULT_INTRINSICS.to_pixels(cam.observe(noisy=False).xy)
    d = np.array([DEFAULT_INTRINSICS.to_pixels(cam.observe().xy) - exact for _ in range(500)])
    if sigma == 0:
        assert np.array_equal(d, np.zeros_like(d))
        return
    # 4000 samples: the sample sd is within 3 % of sigma (5 standard errors), mean ~ 0.
    assert d.std() == pytest.approx(sigma, rel=0.03)
    assert abs(d.mean()) < 5 * sigma / np.sqrt(d.size)
    assert d[..., 0].std() == pytest.approx(d[..., 1].std(), rel=0.08)  # same in u and v


def test_settle_waits_below_the_tolerance_and_gets_closer():
    # A loose tolerance (as a measured floor would set): crossing it is not the goal yet.
    tg = PointsTarget(QUADRILATERAL)
    T0 = starts(QUADRILATERAL, "points")["ER2"]
    fs = make_feature_set("legendre")
    cfg = RunConfig(dt=0.05, feature_tol=1e-2, goal_translation_tol=0.05, goal_rotation_tol=5.0)
    once = simulate_kinematic(fs, tg, T0, config=cfg)
    wait = simulate_kinematic(fs, tg, T0, config=dataclasses.replace(cfg, settle_iterations=25))
    first = int(np.argmax(np.linalg.norm(wait.error, axis=1) < 1e-2))
    assert once.converged and wait.converged
    assert once.iterations == first + 1  # the same trajectory up to the first crossing
    assert wait.iterations == first + 25
    assert np.array_equal(wait.v_c[: once.iterations], once.v_c)
    assert wait.translation_error[-1] < 0.6 * once.translation_error[-1]


def test_settle_iterations_are_checked():
    with pytest.raises(LegvsError, match=r"run\.settle_iterations"):
        RunConfig(settle_iterations=0)
