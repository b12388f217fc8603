"""Jets and the moment transforms against finite differences along random directions.

A jet ``(v, dv)`` is checked by moving its inputs along a line ``x(t) = x0 + t dx`` and
differentiating the value numerically: every elementary rule (``legvs.core.jet``) and every
table transform (``legvs.moments.transforms``, ``legendre_transform``) must carry the exact
derivative, including the terms from a moving centre, angle or scale.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from legvs.core import jet
from legvs.moments.geometric import Moments, central_moments, points_moments
from legvs.moments.legendre import legendre_transform
from legvs.moments.transforms import about, rotated, scaled

K = 4  # directions carried by the test jets


def line(x0: np.ndarray, dx: np.ndarray, t: float) -> np.ndarray:
    return x0 + t * dx


def numeric(f, x0s, dxs, h=1e-5):
    """Central difference of ``f`` (on plain values) along the inputs' first direction."""
    fp = f(*[line(x, d, h) for x, d in zip(x0s, dxs, strict=True)])
    fm = f(*[line(x, d, -h) for x, d in zip(x0s, dxs, strict=True)])
    return (fp - fm) / (2 * h)


def as_jet(v: np.ndarray, d: np.ndarray) -> np.ndarray:
    return np.concatenate([np.atleast_1d(v)[..., None], d], axis=-1)


def scalar_jet(rng: np.random.Generator, lo: float = 0.5, hi: float = 2.0) -> np.ndarray:
    return np.r_[rng.uniform(lo, hi), rng.normal(size=K)]


@pytest.mark.parametrize(
    ("name", "fn", "ref"),
    [
        ("mul", lambda a, b: jet.mul(a, b), lambda a, b: a * b),
        ("div", lambda a, b: jet.div(a, b), lambda a, b: a / b),
        ("power", lambda a, b: jet.power(a, 2.5), lambda a, b: a**2.5),
        ("rdiv", lambda a, b: jet.rdiv(3.0, a), lambda a, b: 3.0 / a),
        ("sqrt", lambda a, b: jet.sqrt(a), lambda a, b: np.sqrt(a)),
        (
            "atan2",
            lambda a, b: jet.atan2(jet.offset(a, -1.2), jet.offset(b, -0.9)),
            lambda a, b: np.arctan2(a - 1.2, b - 0.9),
        ),
        ("offset", lambda a, b: jet.offset(a, 0.7), lambda a, b: a + 0.7),
    ],
)
def test_elementary_rules(name, fn, ref, rng):
    for _ in range(10):
        a, b = scalar_jet(rng), scalar_jet(rng)
        out = fn(a, b)
        assert out[0] == pytest.approx(ref(a[0], b[0]), rel=1e-14), name
        for k in range(K):
            d = numeric(ref, [a[:1], b[:1]], [a[1 + k : 2 + k], b[1 + k : 2 + k]])
            assert out[1 + k] == pytest.approx(d[0], rel=1e-7, abs=1e-9), (name, k)


def test_linear_operations_are_jets(rng):
    a, b = scalar_jet(rng), scalar_jet(rng)
    assert np.allclose((2.0 * a - b)[1:], 2.0 * a[1:] - b[1:])
    assert jet.constant(4.0, a)[0] == 4.0 and not jet.constant(4.0, a)[1:].any()


def random_table(rng: np.random.Generator, n: int = 5) -> np.ndarray:
    """Moments of random points as a jet table with random derivatives (order n)."""
    m = points_moments(rng.normal(size=(6, 2)) * 0.3, n).m
    p, q = np.indices(m.shape)
    d = rng.normal(size=(*m.shape, K)) * (p + q <= n)[..., None]
    return as_jet(m, d)


@pytest.mark.parametrize("transform", ["about", "rotated", "scaled", "legendre"])
def test_table_transforms(transform, rng):
    M = random_table(rng)
    params = [scalar_jet(rng, 0.2, 0.6) for _ in range(3)]

    def apply(table, *ps):
        if transform == "about":
            return about(table, ps[0], ps[1])
        if transform == "rotated":
            return rotated(table, ps[0])
        if transform == "scaled":
            return scaled(table, ps[0], ps[1], ps[2])
        return legendre_transform(table)

    out = apply(M, *params)

    def values(table, *ps):
        return apply(table[..., None], *[np.atleast_1d(x) for x in ps])[..., 0]

    for k in range(K):
        d = numeric(
            values,
            [M[..., 0], *[x[:1] for x in params]],
            [M[..., 1 + k], *[x[1 + k : 2 + k] for x in params]],
        )
        assert np.allclose(out[..., 1 + k], d, rtol=1e-6, atol=1e-9), (transform, k)


def test_value_only_tables_match_direct_sums(rng):
    xy = rng.normal(size=(7, 2)) * 0.4
    c = (0.13, -0.21)
    mu = central_moments(points_moments(xy, 4), c)
    d = xy - c
    direct = np.array([[np.sum(d[:, 0] ** p * d[:, 1] ** q) for q in range(5)] for p in range(5)])
    p, q = np.indices(direct.shape)
    assert np.allclose(mu, np.where(p + q <= 4, direct, 0.0), atol=1e-12)
    assert isinstance(points_moments(xy, 2), Moments)


def _strict_run(extra: str = "pass") -> subprocess.CompletedProcess:
    script = Path(__file__).parents[1] / "strict_jets.py"
    run = f"runpy.run_path({str(script)!r}, run_name='__main__')"
    code = f"import runpy, sys; sys.argv = ['x']; {extra}; {run}"
    return subprocess.run(
        [sys.executable, "-c", code],
        env=dict(os.environ, NUMBA_DISABLE_JIT="1"),
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_no_kernel_multiplies_two_jets():
    """Every feature set, run on jets that refuse ``a * b`` between jets (plain-Python mode)."""
    res = _strict_run()
    assert res.returncode == 0, res.stderr[-3000:]
    assert int(res.stdout.split()[-1]) >= 48  # 3 sets x options x 2 kinds x 2 shapes x 3


def test_the_strict_jets_catch_a_product_of_two_jets():
    """The guard can fail: a kernel with ``a * b`` on jets is refused."""
    extra = (
        "import legvs.features.base as b; real = b.normalized_position; "
        "b.normalized_position = lambda xg, yg, a, s, z, ws=None: "
        "(lambda x, y, an: (an * x, y, an))(*real(xg, yg, a, s, z, ws))"
    )
    res = _strict_run(extra)
    assert res.returncode != 0 and "of two jets" in res.stderr


#: Three evaluations with a workspace reused against a new one (and, with ``plain``,
#: against none), to the last bit; ``theta4`` and ``plain`` are set by the caller.
_WORKSPACE_CHECK = """
import numpy as np
from legvs.features.legendre import LEGENDRE_ROOM, legendre_features, legendre_workspace
from legvs.moments.geometric import points_moments
rng = np.random.default_rng(4)
ws = legendre_workspace(theta4)
for _ in range(3):
    xy = rng.normal(size=(5, 2)) * 0.2 + rng.normal(size=2) * 0.1
    m = points_moments(xy, 5).m
    plane = np.array([0.1, -0.2, 2.0]) + rng.normal(size=3) * 0.1
    args = (m, False, plane, 0.05, 0.5, 0.1, 0.1, theta4, 0.3)
    fresh, ok = legendre_features(*args, legendre_workspace(theta4))
    fresh = fresh.copy()
    reused, ok_ws = legendre_features(*args, ws)
    assert ok and ok_ws and np.array_equal(fresh, reused)
    assert tuple(ws[4]) == LEGENDRE_ROOM
    if plain:
        alone, ok_alone = legendre_features(*args)
        assert ok_alone and np.array_equal(alone, reused)
print("same")
"""


@pytest.mark.parametrize("theta4", [False, True])
def test_a_legendre_evaluation_takes_its_whole_workspace_and_changes_nothing(theta4):
    """With a workspace every temporary comes from it (none allocated: exactly
    ``LEGENDRE_ROOM`` taken) and the features are the same to the last bit, call after call:
    compiled, a workspace reused against a new one; as Python (``NUMBA_DISABLE_JIT``, in a
    process of its own), also with a workspace against without (every legvs evaluation
    takes one, so the compiled form without one is not compiled for this test alone)."""
    exec(_WORKSPACE_CHECK, {"theta4": theta4, "plain": False})
    script = f"theta4, plain = {theta4}, True\n" + _WORKSPACE_CHECK
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    res = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True)
    assert res.returncode == 0 and res.stdout.split()[-1:] == ["same"], res.stderr[-3000:]
