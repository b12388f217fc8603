"""The path bound between the two simulators: its propagation, its sensitivities against the
law's own linearization at the goal, and the rendered arm's path within it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from legvs.loop.runner import teach
from legvs.runs import build, execute
from legvs.scenario import spec
from studies import agreement

ROOT = Path(__file__).resolve().parents[2]


def test_the_bound_of_a_contraction_is_its_geometric_series():
    a, b, f, n = 0.9, 0.05, 1e-3, 40
    G = np.broadcast_to(a * np.eye(6), (n, 6, 6))
    B = np.broadcast_to(b * np.eye(6), (n, 6, 6))
    d0 = np.r_[3e-4, 0, 0, 0, 4e-4, 0]
    out = agreement.propagated_bound(G, B, f, d0)
    k = np.arange(n)
    series = f * b * (1 - a**k) / (1 - a)
    np.testing.assert_allclose(out[:, 0], 3e-4 * a**k + series, rtol=1e-12)
    np.testing.assert_allclose(out[:, 1], 4e-4 * a**k + series, rtol=1e-12)
    # a per-iteration error weighs each term by its own size: the last one counts at once
    eps = np.zeros(n)
    eps[5] = f
    one = agreement.propagated_bound(G, B, eps)
    np.testing.assert_allclose(one[6:, 0], f * b * a ** (k[6:] - 6), rtol=1e-12)
    assert not one[:6].any()


def test_no_error_sequence_within_the_floor_escapes_the_bound_and_one_reaches_it():
    rng = np.random.default_rng(3)
    n, f = 12, 1e-3
    G = np.eye(6) + 0.05 * rng.normal(size=(n, 6, 6))
    B = 0.1 * rng.normal(size=(n, 6, 6))
    bound = agreement.propagated_bound(G, B, f)
    for _ in range(200):
        d = np.zeros(6)
        for k in range(n):
            assert np.linalg.norm(d[:3]) <= bound[k, 0] * (1 + 1e-12)
            assert np.linalg.norm(d[3:]) <= bound[k, 1] * (1 + 1e-12)
            e = rng.normal(size=6)
            d = G[k] @ d + B[k] @ (f * e / np.linalg.norm(e))
    # tight where the terms align: a constant error along one axis of a diagonal system
    a, b = 0.9, 0.05
    d, e = np.zeros(6), np.r_[f, 0, 0, 0, 0, 0]
    diag = agreement.propagated_bound(np.broadcast_to(a * np.eye(6), (n, 6, 6)),
                                      np.broadcast_to(b * np.eye(6), (n, 6, 6)), f)  # fmt: skip
    for k in range(n):
        assert np.linalg.norm(d[:3]) == pytest.approx(diag[k, 0], rel=1e-12, abs=1e-18)
        d = a * d + b * e


@pytest.mark.parametrize("interaction", ["current", "mean", "desired"])
def test_the_sensitivities_at_the_goal_are_the_linearized_law(interaction):
    """At the goal ``L^ = L*`` whatever the estimate, so one iteration is
    ``x' = (1 - lambda dt) x - lambda dt L*^+ e``: the finite differences of the real loop
    must give ``G = (1 - lambda dt) I`` and ``B = -lambda dt L*^+``."""
    sc = spec.load(ROOT / "scenarios" / "sim_quad.yaml",
                   ["noise.pixel_sigma=0", f"control.interaction={interaction}"])  # fmt: skip
    exp = build.prepare(sc)
    backend = exp.plan.build(exp.features.moment_order())
    goal = teach(backend, exp.features, exp.plan.goal)
    lam, dt = exp.law.gain_at_goal, exp.config.dt
    T = goal.T_wc_star.homogeneous[None]
    G, B, C = agreement.sensitivities(backend, goal, exp.law, dt, T)
    np.testing.assert_allclose(G[0], (1 - lam * dt) * np.eye(6), atol=2e-6)
    np.testing.assert_allclose(B[0], -lam * dt * np.linalg.pinv(goal.L_star), atol=2e-6)
    np.testing.assert_allclose(C[0], dt * np.eye(6), atol=1e-9)  # x' = u dt from rest


def test_the_linear_model_predicts_a_constant_measurement_error_along_a_path():
    """Away from the goal: the real loop run with its goal moved by ``-e`` (a constant
    feature error ``e``) departs from the exact run as ``d_(k+1) = G_k d_k + B_k e``, with
    ``G``, ``B`` taken along the exact path (what the bound sums, term by term)."""
    import dataclasses

    from legvs.loop.runner import run_loop

    sc = spec.load(ROOT / "scenarios" / "sim_quad.yaml",
                   ["noise.pixel_sigma=0", "control.max_iterations=60"])  # fmt: skip
    exp = build.prepare(sc)
    backend = exp.plan.build(exp.features.moment_order())
    goal = teach(backend, exp.features, exp.plan.goal)
    e = 2e-5 * np.array([1.0, -2.0, 1.5, 3.0, -1.0, 2.0])
    paths = []
    for g in (goal, dataclasses.replace(goal, s_star=goal.s_star - e)):
        backend.reset(exp.plan.start)
        paths.append(run_loop(backend, g, exp.law, exp.config))
    assert paths[0].iterations == paths[1].iterations == 60
    G, B, _ = agreement.sensitivities(backend, goal, exp.law, exp.config.dt, paths[0].T_wc)
    x = [agreement.goal_relative(p.T_wc, goal.T_wc_star.homogeneous) for p in paths]
    actual = x[1] - x[0]
    d = np.zeros(6)
    for k in range(60):
        assert np.linalg.norm(actual[k] - d) <= 0.02 * np.linalg.norm(actual[k]) + 1e-12, k
        d = G[k] @ d + B[k] @ e
    assert np.linalg.norm(actual[-1]) > 1e-5  # the error moved the path, measurably


def test_goal_relative_poses():
    T_star = pin.SE3(pin.rpy.rpyToMatrix(0.1, -0.2, 0.3), np.r_[0.1, 0.2, -0.5])
    x = np.r_[0.01, -0.02, 0.03, 0.04, -0.05, 0.06]
    H = (T_star * pin.exp6(x)).homogeneous
    np.testing.assert_allclose(agreement.goal_relative(H[None], T_star.homogeneous)[0], x,
                               atol=1e-14)  # fmt: skip


def test_what_cannot_be_compared_is_refused():
    joints = ["start.joints=[0.0, -1.2, 1.6, -1.9, -1.57, 0.0]"]
    for name, extra, why in (("sim_quad", [], "backend: expected mujoco"),
                             ("scene", [], "target.kind: expected points or a printed region"),
                             ("er2", joints, "start.joints: expected a start pose")):  # fmt: skip
        with pytest.raises(agreement.InputError, match=why):
            agreement.compare_paths(str(ROOT / "scenarios" / f"{name}.yaml"), extra)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "start"),
    [
        ("er2", []),
        ("region", ["start.translation=[0.02,-0.01,-0.15]", "start.rpy_deg=[10,-8,15]"]),
    ],
)
def test_the_arm_stays_within_the_bound_of_its_measurement_error(name, start):
    """The rendered arm (``robot.mode: kinematic``) against the free-flying camera from one
    start, the first 100 iterations: its goal-relative pose never strays beyond the bound
    propagated from its own twist error along the path, and its measured ``s`` errs by more
    than the floor at the goal (why the floor alone bounds only the end of the path)."""
    path = str(ROOT / "scenarios" / f"{name}.yaml")
    c = agreement.compare_paths(path, [*start, "control.max_iterations=100"])
    assert len(c.deviation) == 100
    assert c.within(measured=True).all(), np.flatnonzero(~c.within(measured=True))
    # and not loose: the deviation comes within a fifth of it (0.3-0.7 measured)
    assert np.max(c.deviation[1:] / c.bound_measured[1:]) > 0.2
    assert c.deviation[1:].min() > 0  # two simulators, really
    assert c.error_parts[:, 0].max() > c.floor  # the arm's s errs by more than its floor


def test_an_exact_camera_has_no_measurement_error():
    """The free-flying camera against itself: its ``s``, its ``L`` and its motion are the
    exact ones, so every term of the error the law sees is zero (to rounding)."""
    sc = spec.load(ROOT / "scenarios" / "sim_quad.yaml",
                   ["noise.pixel_sigma=0", "control.max_iterations=40"])  # fmt: skip
    exp = build.prepare(sc)
    tr = execute.simulate(exp)
    backend = exp.plan.build(exp.features.moment_order())
    goal = teach(backend, exp.features, exp.plan.goal)
    assert tr.iterations >= 40
    parts = agreement.measurement_error(tr, backend, goal, exp.law, exp.config.dt, 40)
    assert parts.shape == (40, 3)
    assert parts.max() < 1e-9, parts.max(axis=0)
    with pytest.raises(agreement.InputError, match="at most the"):
        agreement.measurement_error(tr, backend, goal, exp.law, exp.config.dt, tr.iterations + 1)
