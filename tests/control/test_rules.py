"""The compiled servo rules: gain schedule, L^, saturation, verdicts and stagnation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from legvs.control import rules
from legvs.control.law import AdaptiveGain, ServoLaw, interaction_estimate, servo


def test_gain_schedule_interaction_and_saturation():
    g = AdaptiveGain(4.0, 0.4, 30.0)
    p = rules.gain_parameters(g)
    assert rules.scheduled_gain(p, 0.0) == pytest.approx(4.0)
    assert rules.scheduled_gain(p, 0.1) == pytest.approx(3.6 * math.exp(-3.0 / 3.6) + 0.4)
    assert rules.scheduled_gain(rules.gain_parameters(0.7), 12.0) == 0.7
    assert rules.slowest_gain(p) == 0.4 and rules.slowest_gain(rules.gain_parameters(0.7)) == 0.7
    rng = np.random.default_rng(0)
    L, L_star = rng.normal(size=(5, 6)), rng.normal(size=(5, 6))
    assert np.array_equal(interaction_estimate(L, L_star, "current"), L)
    assert np.array_equal(interaction_estimate(L, L_star, "desired"), L_star)
    assert np.array_equal(interaction_estimate(L, L_star, "mean"), 0.5 * (L + L_star))
    v = np.array([0.3, 0.4, 0.0, 0.0, 0.0, 2.0])
    assert rules.saturation_scale(v, np.array([0.1, 0.0])) == pytest.approx(0.2)
    assert rules.saturation_scale(v, np.array([0.0, 1.0])) == pytest.approx(0.5)
    assert rules.saturation_scale(v, np.array([0.0, 0.0])) == 1.0
    law = ServoLaw(gain=g, max_linear=0.01)
    out = servo(rng.normal(size=5), L, L_star, law)
    assert out.saturated and np.linalg.norm(out.v_c[:3]) == pytest.approx(0.01)


def test_verdicts_in_order_of_precedence():
    args = dict(first_norm=1.0, settle=2, at_goal=False, divergence=100.0, stagnant=False)
    assert rules.verdict(0.5, below=0, **args) == rules.RUNNING
    assert rules.verdict(0.5, below=2, **args) == rules.CONVERGED
    assert rules.verdict(0.5, below=0, **{**args, "at_goal": True}) == rules.CONVERGED
    assert rules.verdict(200.0, below=0, **{**args, "stagnant": True}) == rules.DIVERGED
    assert rules.verdict(math.nan, below=0, **args) == rules.DIVERGED
    assert rules.verdict(0.5, below=0, **{**args, "stagnant": True}) == rules.STAGNATED
    assert rules.settle_count(3, 0.1, 1.0) == 4 and rules.settle_count(3, 2.0, 1.0) == 0


def first_stop(norms: np.ndarray, steps: np.ndarray, n: int, change: float = 0.01) -> int:
    """The first iteration the stagnation rule stops at (-1: never)."""
    history = np.zeros((2, n))
    for it, (x, d) in enumerate(zip(norms, steps, strict=True)):
        stagnant, _ = rules.stagnation(history, it, float(x), float(d), change)
        if stagnant:
            return it
    return -1


def test_stagnation_never_stops_a_falling_or_growing_error():
    n = 120
    t = np.arange(2000)
    decay = np.exp(-0.5 / 30 * t)  # gain 0.5 at 30 Hz: 1 / (lambda dt) = 60 iterations
    assert first_stop(decay, np.zeros_like(decay), n) == -1
    slow = np.exp(-0.05 / 30 * t)  # a tenth of that rate
    assert first_stop(slow, np.zeros_like(slow), n) == -1
    assert first_stop(1e-3 * np.exp(0.002 * t), np.zeros(2000), n) == -1  # growing


def test_stagnation_stops_at_the_floor_of_a_noisy_error_and_measures_its_jitter():
    rng = np.random.default_rng(3)
    t = np.arange(3000)
    sigma = 0.01  # per feature, 6 features
    e = np.exp(-0.5 / 30 * t)[:, None] * np.full(6, 0.3) + rng.normal(0, sigma, (3000, 6))
    norms = np.linalg.norm(e, axis=1)
    steps = np.r_[0.0, 0.0, (np.diff(e, n=2, axis=0) ** 2).sum(axis=1)]
    stop = first_stop(norms, steps, 120)
    # 0.3 sqrt(6) e^(-t / 60) reaches the floor sqrt(6) sigma ~ 0.024 at t ~ 200: the rule
    # waits while the deterministic part still shows, stops once the trend is gone
    assert 250 < stop < 900
    y = np.log(norms[stop - 119 : stop + 1])
    assert y[60:].mean() > y[:60].mean() - 0.01  # no lower than the half-window before
    history = np.zeros((2, 120))
    for it in range(stop + 1):
        _, jitter = rules.stagnation(history, it, norms[it], steps[it], 0.01)
    assert jitter == pytest.approx(math.sqrt(6) * sigma, rel=0.15)


def test_stagnation_stops_a_constant_error_after_one_window():
    norms = np.r_[np.linspace(1.0, 0.2, 50), np.full(500, 0.2)]
    # once the window holds (almost) only the plateau: less than 1 % change over it
    assert 50 + 55 <= first_stop(norms, np.zeros_like(norms), 60) <= 50 + 59
    # a smooth drift of e (|e| constant, e turning) is no jitter: a noise floor would be
    turning = 0.2 * np.c_[np.cos(0.1 * np.arange(200)), np.sin(0.1 * np.arange(200))]
    history = np.zeros((2, 60))
    for it in range(200):
        bend = turning[it] - 2 * turning[it - 1] + turning[it - 2] if it > 1 else np.zeros(2)
        stagnant, jitter = rules.stagnation(history, it, 0.2, float(bend @ bend), 0.01)
    assert stagnant and jitter < 0.2 * 0.1**2  # |e| w^2, a first difference: |e| w
    assert rules.stall_iterations(0.5, 1 / 30, 3.0) == 180
    assert rules.stall_iterations(30.0, 0.04, 3.0) == rules.MIN_STALL_ITERATIONS
    assert rules.stall_iterations(0.5, 1 / 30, None) == 0
    assert first_stop(norms, np.zeros_like(norms), 0) == -1
