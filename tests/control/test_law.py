"""The servo law."""

from __future__ import annotations

import numpy as np
import pytest

from legvs.control.law import AdaptiveGain, ServoLaw, servo
from legvs.errors import InputError


def test_adaptive_gain_limits_and_slope():
    g = AdaptiveGain(l0=4.0, linf=0.4, l0_slope=30.0)
    assert g(0.0) == pytest.approx(4.0)
    assert g(1e6) == pytest.approx(0.4)
    h = 1e-7
    assert (g(h) - g(0.0)) / h == pytest.approx(-30.0, rel=1e-4)


def test_square_full_rank_law_gives_exponential_decrease():
    rng = np.random.default_rng(0)
    L = rng.normal(size=(6, 6))
    e = rng.normal(size=6)
    r = servo(e, L, L, ServoLaw(gain=0.7, interaction="current"))
    assert np.allclose(L @ r.v_c, -0.7 * e)  # de/dt = L v = -lambda e


def test_interaction_choices():
    L, Ls = np.eye(6) * 2.0, np.eye(6)
    e = np.ones(6)
    v = {
        w: servo(e, L, Ls, ServoLaw(gain=1.0, interaction=w)).v_c[0]
        for w in ("current", "desired", "mean")
    }
    assert v == pytest.approx({"current": -0.5, "desired": -1.0, "mean": -1 / 1.5})


def test_truncated_and_damped_inverses_handle_rank_deficiency():
    L = np.diag([1.0, 1.0, 1.0, 1.0, 1.0, 0.0])
    e = np.ones(6)
    v = servo(e, L, L, ServoLaw(gain=1.0, interaction="current", pseudo_inverse="truncated")).v_c
    assert np.allclose(v, [-1, -1, -1, -1, -1, 0])
    vd = servo(e, L, L, ServoLaw(gain=1.0, interaction="current", damping=0.1)).v_c
    assert np.all(np.isfinite(vd)) and abs(vd[5]) < 1e-12


def test_saturation_keeps_direction():
    L = np.eye(6)
    e = np.array([10.0, 0, 0, 0, 0, 1.0])
    r = servo(e, L, L, ServoLaw(gain=1.0, max_linear=0.1, max_angular=1.0))
    assert r.saturated
    assert np.linalg.norm(r.v_c[:3]) == pytest.approx(0.1)
    assert r.v_c[5] / r.v_c[0] == pytest.approx(0.1)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"gain": -1.0}, "control.gain"),
        ({"interaction": "best"}, "one of"),
        ({"pseudo_inverse": "magic"}, "one of"),
        ({"max_linear": 0.0}, "max_linear"),
    ],
)
def test_invalid_law(kwargs, match):
    with pytest.raises(InputError, match=match):
        ServoLaw(**kwargs)


def test_levenberg_marquardt_scales_the_diagonal_of_the_hessian(rng):
    """``v = -lambda (H + mu diag(H))^-1 L^T e``, ``H = L^T L`` (Collewet & Marchand 2011);
    ``mu = 0`` is least squares."""
    L = rng.normal(size=(40, 6)) * np.array([1, 2, 3, 0.5, 0.2, 4])
    e = rng.normal(size=40)
    H = L.T @ L
    lm = "levenberg-marquardt"
    law = ServoLaw(gain=0.7, interaction="current", pseudo_inverse=lm, damping=0.3)
    v = servo(e, L, L, law).v_c
    np.testing.assert_allclose(v, -0.7 * np.linalg.solve(H + 0.3 * np.diag(np.diag(H)), L.T @ e))
    ls = ServoLaw(gain=0.7, interaction="current", pseudo_inverse=lm)
    np.testing.assert_allclose(servo(e, L, L, ls).v_c, -0.7 * np.linalg.lstsq(L, e, rcond=None)[0])


def test_damping_schedule_sets_mu_from_its_iterations_on():
    """The reference library's photometric example: ``mu = 0.01``, then ``1e-4`` from the
    90th iteration on."""
    lm = "levenberg-marquardt"
    law = ServoLaw(pseudo_inverse=lm, damping=0.01, damping_schedule=((90, 1e-4), (200, 0.0)))
    assert [law.damping_at(k) for k in (1, 89, 90, 199, 200, 10**6)] == [
        0.01, 0.01, 1e-4, 1e-4, 0.0, 0.0
    ]  # fmt: skip
    assert ServoLaw(damping=0.3).damping_at(1000) == 0.3


def test_a_scheduled_law_damps_by_the_iteration_it_is_given(rng):
    """``servo(..., iteration=k)`` uses the schedule's damping at ``k``; without an
    iteration, the law's base damping."""
    L = rng.normal(size=(30, 6))
    e = rng.normal(size=30)
    lm = "levenberg-marquardt"
    law = ServoLaw(gain=1.0, interaction="desired", pseudo_inverse=lm, damping=10.0,
                   damping_schedule=((3, 0.0),))  # fmt: skip
    damped = servo(e, L, L, ServoLaw(gain=1.0, interaction="desired", pseudo_inverse=lm,
                                      damping=10.0)).v_c  # fmt: skip
    plain = -np.linalg.lstsq(L, e, rcond=None)[0]
    got = [servo(e, L, L, law, iteration=k).v_c for k in (1, 2, 3, 4)]
    for v, want in zip(got, (damped, damped, plain, plain), strict=True):
        np.testing.assert_allclose(v, want, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(servo(e, L, L, law).v_c, damped, rtol=1e-9)


@pytest.mark.parametrize(
    "schedule", [((0, 1e-4),), ((90, -1.0),), ((90, 1e-4), (90, 0.0)), ((90, 1e-4), (10, 0.0))]
)
def test_bad_damping_schedules_are_refused(schedule):
    with pytest.raises(InputError, match=r"control\.damping_schedule"):
        ServoLaw(pseudo_inverse="levenberg-marquardt", damping_schedule=schedule)


def test_a_damping_schedule_needs_the_levenberg_marquardt_inverse():
    with pytest.raises(InputError, match="levenberg-marquardt only"):
        ServoLaw(pseudo_inverse="damped", damping=0.1, damping_schedule=((10, 0.0),))
