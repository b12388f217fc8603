"""Feature values against their definitions, computed here from the image points alone.

Finite differences (``test_interaction.py``) only show that ``L`` matches ``s``; these tests
show that ``s`` is what ``docs/features.md`` defines: ``Px, Py`` (geometric ``pxpy``),
``alpha`` and ``theta4`` (orientation), ``r1, r2`` of the package's ``legendre`` set (the
shifted, normalized Legendre moments), and ``xn, yn, an``. Each is written with plain numpy
sums over the points (and ``numpy.polynomial.legendre``), not with legvs' moment kernels.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import fd_jacobian, generic_pose, moments_of, observe
from numpy.polynomial import legendre as npleg

from legvs.features import make_feature_set
from legvs.targets import QUADRILATERAL, SQUARE


def central(xy: np.ndarray, p: int, q: int) -> float:
    d = xy - xy.mean(0)
    return float(np.sum(d[:, 0] ** p * d[:, 1] ** q))


def wrapped(a: float, period: float) -> float:
    """``a`` to ``(-period/2, period/2]``."""
    return float((a + period / 2) % period - period / 2)


def P(n: int, x: np.ndarray) -> np.ndarray:
    return npleg.legval(x, [0] * n + [1])


def legendre_r(xy: np.ndarray, theta: float, rho: float, sigma: float) -> tuple[float, float]:
    """``r1 = L21 + L03``, ``r2 = L12 + L30`` of docs/features.md (legendre set), per unit m00."""
    m00 = len(xy)
    d = (xy - xy.mean(0)) @ np.array([[np.cos(theta), -np.sin(theta)],
                                      [np.sin(theta), np.cos(theta)]])  # e^(-i theta)  # fmt: skip
    mu20, mu02 = np.sum(d[:, 0] ** 2), np.sum(d[:, 1] ** 2)
    xs, ys = rho * np.sqrt(7.5 * mu20 / m00), sigma * np.sqrt(7.5 * mu02 / m00)
    s = np.sqrt((mu20 + mu02) / m00)
    xi, eta = (d[:, 0] + xs) / s, (d[:, 1] + ys) / s

    def lam(p: int, q: int) -> float:
        return (2 * p + 1) * (2 * q + 1) / 4 * float(np.sum(P(p, xi) * P(q, eta))) / m00

    return lam(2, 1) + lam(0, 3), lam(1, 2) + lam(3, 0)


def evaluate(name: str, options: dict, pts: np.ndarray, T: pin.SE3, T_star: pin.SE3):
    fs = make_feature_set(name, options)
    xy_star, _ = observe(T_star, pts)
    bound = fs.bind(moments_of(xy_star, "points", fs.moment_order()), -T_star.translation[2])
    xy, plane = observe(T, pts)
    fv = bound.evaluate(moments_of(xy, "points", bound.moment_order()), plane)
    values = dict(zip(fv.names, fv.s, strict=True))
    values["theta"] = fv.s[-1]  # the orientation, named alpha or theta4 once bound
    values["orientation"] = fv.names[-1]
    return values, xy, xy_star


def goal(pts: np.ndarray) -> pin.SE3:
    return pin.SE3(np.eye(3), np.r_[pts.mean(0), -0.5])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_translation_features_and_pxpy(seed):
    rng = np.random.default_rng(seed)
    pts = np.r_[QUADRILATERAL, [[0.05, 0.02]]]
    T = generic_pose(rng, pts.mean(0))
    s, xy, xy_star = evaluate("geometric", {"invariants": "pxpy"}, pts, T, goal(pts))
    a = central(xy, 2, 0) + central(xy, 0, 2)
    a_star = central(xy_star, 2, 0) + central(xy_star, 0, 2)
    an = 0.5 * np.sqrt(a_star / a)
    assert s["an"] == pytest.approx(an, rel=1e-12)
    assert s["xn"] == pytest.approx(an * xy[:, 0].mean(), rel=1e-12)
    assert s["yn"] == pytest.approx(an * xy[:, 1].mean(), rel=1e-12)
    c1, s1 = central(xy, 2, 0) - central(xy, 0, 2), 2 * central(xy, 1, 1)
    c2, s2 = central(xy, 0, 3) - 3 * central(xy, 2, 1), central(xy, 3, 0) - 3 * central(xy, 1, 2)
    H1, H2, H3 = c1**2 + s1**2, c2**2 + s2**2, central(xy, 2, 0) + central(xy, 0, 2)
    assert s["Px"] == pytest.approx(H1 / H3**2, rel=1e-10)
    assert s["Py"] == pytest.approx(len(xy) * H2 / H3**3, rel=1e-10)
    alpha = 0.5 * np.arctan2(s1, c1)
    assert wrapped(s["alpha"] - alpha, np.pi) == pytest.approx(0.0, abs=1e-12)  # mod a half-turn


@pytest.mark.parametrize("seed", [0, 1])
def test_legendre_r1_r2_on_the_quadrilateral(seed):
    rng = np.random.default_rng(10 + seed)
    pts = QUADRILATERAL
    T = generic_pose(rng, pts.mean(0), max_deg=25.0)
    s, xy, _ = evaluate("legendre", {"rho": 0.2, "sigma": -0.3}, pts, T, goal(pts))
    assert s["orientation"] == "alpha"
    theta = 0.5 * np.arctan2(2 * central(xy, 1, 1), central(xy, 2, 0) - central(xy, 0, 2))
    assert wrapped(s["theta"] - theta, np.pi) == pytest.approx(0.0, abs=1e-12)
    r1, r2 = legendre_r(xy, s["theta"], 0.2, -0.3)
    assert (s["r1"], s["r2"]) == pytest.approx((r1, r2), rel=1e-9, abs=1e-12)
    assert abs(r1) > 1e-3 and abs(r2) > 1e-3  # not trivially zero


def test_theta4_and_r1_on_the_square_rolled_about_the_optical_axis():
    pts = SQUARE
    roll = np.radians(20.0)
    T_star = goal(pts)
    T = T_star * pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, roll), np.zeros(3))
    s, xy, _ = evaluate("legendre", {}, pts, T, T_star)
    assert s["orientation"] == "theta4"  # auto: the square's second-order tensor is isotropic
    mu = {(p, q): central(xy, p, q) for p, q in ((3, 1), (1, 3), (4, 0), (2, 2), (0, 4))}
    theta4 = 0.25 * np.arctan2(4 * (mu[3, 1] - mu[1, 3]), mu[4, 0] - 6 * mu[2, 2] + mu[0, 4])
    assert wrapped(s["theta"] - theta4, np.pi / 2) == pytest.approx(0.0, abs=1e-12)
    s_star, _, _ = evaluate("legendre", {}, pts, T_star, T_star)
    # Rolling the camera by +20 deg turns the image by -20 deg: theta moves by -20 deg.
    assert wrapped(s["theta"] - s_star["theta"] + roll, np.pi / 2) == pytest.approx(0, abs=1e-9)
    r1, r2 = legendre_r(xy, s["theta"], 0.1, 0.1)
    assert (s["r1"], s["r2"]) == pytest.approx((r1, r2), rel=1e-9, abs=1e-12)
    assert (s["r1"], s["r2"]) == pytest.approx((s_star["r1"], s_star["r2"]), abs=1e-9)  # a roll


def features_json(req: dict) -> dict:
    """``legvs features --json`` on one request, in process."""
    import io
    import json

    from legvs.cli.features_json import serve

    out = io.StringIO()
    assert serve(io.StringIO(json.dumps(req)), out) == 0
    return json.loads(out.getvalue())


@pytest.mark.parametrize("kind", ["points", "region"])
def test_features_json_values_and_L_at_a_generic_pose(kind):
    """A current view that differs from the desired one: s and s* by definition, error = s - s*,
    and L against finite differences of the response's own s over camera motions."""
    rng = np.random.default_rng(3)
    pts = QUADRILATERAL
    T_star = goal(pts)
    T = generic_pose(rng, pts.mean(0))
    xy_star, plane_star = observe(T_star, pts)

    def request(Tm: pin.SE3) -> dict:
        xy, plane = observe(Tm, pts)
        return {"set": "geometric", "kind": kind, "points": xy.tolist(), "plane": plane.tolist(),
                "options": {"invariants": "pxpy"},
                "desired": {"points": xy_star.tolist(), "plane": plane_star.tolist(),
                            "z": 0.5}}  # fmt: skip

    r = features_json(request(T))
    s, s_star = np.array(r["s"]), np.array(r["s_star"])
    assert r["names"] == ["xn", "yn", "an", "Px", "Py", "alpha"]
    assert np.linalg.norm(s - s_star) > 0.05  # really another view
    err = s - s_star
    err[5] = wrapped(err[5], 2 * np.pi)
    assert np.allclose(r["error"], err, atol=1e-12)
    xy, _ = observe(T, pts)
    if kind == "points":  # the discrete definitions (regions: tested in test_moments)
        c1, s1 = central(xy, 2, 0) - central(xy, 0, 2), 2 * central(xy, 1, 1)
        assert s[3] == pytest.approx((c1**2 + s1**2) / (central(xy, 2, 0) + central(xy, 0, 2)) ** 2)
        a, a_star = (central(v, 2, 0) + central(v, 0, 2) for v in (xy, xy_star))
        assert s[2] == pytest.approx(0.5 * np.sqrt(a_star / a), rel=1e-12)

    def value(Tm: pin.SE3) -> np.ndarray:
        v = np.array(features_json(request(Tm))["s"])
        v[5] = s[5] + wrapped(v[5] - s[5], 2 * np.pi)
        return v

    L, L_fd = np.array(r["L"]), fd_jacobian(value, T)
    assert np.all(np.abs(L - L_fd) <= 1e-5 * np.abs(L_fd) + 1e-8), (L, L_fd)
    assert np.linalg.matrix_rank(np.array(r["L_star"])) == 6
