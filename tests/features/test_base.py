"""Structural properties of the feature sets (beyond the finite-difference check)."""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest
from helpers import moments_of, observe

from legvs.errors import DegenerateError, InputError
from legvs.features import make_feature_set
from legvs.features.evaluate import SingularInteractionWarning, evaluate_pair
from legvs.targets import QUADRILATERAL, SQUARE, PointsTarget

TARGETS = {"square": SQUARE, "quadrilateral": QUADRILATERAL}


def desired(pts: np.ndarray) -> pin.SE3:
    return pin.SE3(np.eye(3), np.r_[pts.mean(0), -0.5])


def bound_at_goal(name: str, pts: np.ndarray, kind: str, options=None):
    fs = make_feature_set(name, options)
    xy, plane = observe(desired(pts), pts)
    b = fs.bind(moments_of(xy, kind, fs.moment_order()), 0.5)
    return b, b.evaluate(moments_of(xy, kind, b.moment_order()), plane)


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("kind", ["points", "region"])
def test_legendre_r1_r2_invariant_to_translation_at_parallel_poses(target, kind):
    pts = TARGETS[target]
    b, _ = bound_at_goal("legendre", pts, kind)
    rng = np.random.default_rng(3)
    for _ in range(10):
        yaw = rng.uniform(-0.6, 0.6)
        R = pin.rpy.rpyToMatrix(0.0, 0.0, yaw)  # parallel: rotation about the optical axis
        T = pin.SE3(R, np.r_[pts.mean(0) + rng.uniform(-0.05, 0.05, 2), -rng.uniform(0.4, 1.0)])
        xy, plane = observe(T, pts)
        assert abs(plane[0]) < 1e-12 and abs(plane[1]) < 1e-12
        fv = b.evaluate(moments_of(xy, kind, b.moment_order()), plane)
        assert np.all(np.abs(fv.L[3:5, :3]) < 1e-9), fv.L
        assert np.all(np.abs(fv.L[3:5, 5]) < 1e-9), fv.L  # and to the roll


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("kind", ["points", "region"])
def test_legendre_desired_interaction_is_full_rank(target, kind):
    b, fv = bound_at_goal("legendre", TARGETS[target], kind)
    assert np.linalg.matrix_rank(fv.L, tol=1e-8) == 6
    assert np.linalg.cond(fv.L) < 100
    expected = "theta4" if target == "square" else "alpha"
    assert b.names()[-1] == expected


def test_legendre_desired_structure_matches_eq30():
    # Parallel and centred: L = [[-I, B], [0, D]] with B's translational rows as for a point.
    _, fv = bound_at_goal("legendre", SQUARE, "points")
    assert np.allclose(fv.L[:3, :3], -np.eye(3), atol=1e-12)
    assert np.allclose(fv.L[3:, :3], 0.0, atol=1e-12)
    assert fv.L[5, 5] == pytest.approx(-1.0)


def test_paper_set_is_not_depth_invariant():
    # taken literally (docs/paper-errata.md), L_r1's vz entry is of order -7e4 at the
    # square's goal.
    _, fv = bound_at_goal("legendre-paper", SQUARE, "points")
    assert fv.L[3, 2] < -1e4


def test_square_is_singular_for_the_paper_and_geometric_sets():
    xy, plane = observe(desired(SQUARE), SQUARE)
    with pytest.warns(SingularInteractionWarning, match="near-singular"):
        ev = evaluate_pair(
            make_feature_set("legendre-paper"), PointsTarget(xy), xy, plane, xy, plane, 0.5
        )
    assert "condition number" in ev.warnings[0] and "features [" in ev.warnings[0]
    with pytest.raises(DegenerateError, match="alpha"):
        evaluate_pair(make_feature_set("geometric"), PointsTarget(xy), xy, plane, xy, plane, 0.5)


def test_no_warning_for_a_well_conditioned_goal():
    xy, plane = observe(desired(QUADRILATERAL), QUADRILATERAL)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ev = evaluate_pair(
            make_feature_set("legendre"), PointsTarget(xy), xy, plane, xy, plane, 0.5
        )
    assert ev.warnings == () and np.allclose(ev.error, 0.0)


@pytest.mark.parametrize("inv", ["pxpy", "points5"])
def test_geometric_invariants_are_invariant_to_similarities(inv):
    from legvs.features.base import centred
    from legvs.features.geometric import invariant_pair
    from legvs.features.moment_jet import moment_jet

    rng = np.random.default_rng(7)
    xy = rng.normal(size=(6, 2)) * 0.1
    c, s = np.cos(0.8), np.sin(0.8)
    xy2 = 1.7 * xy @ np.array([[c, s], [-s, c]]) + [0.2, -0.1]
    for kind in ("points", "region"):
        vals = []
        for pts in (xy, xy2):
            mj = moment_jet(moments_of(pts, kind, 6), (0.0, 0.0, 2.0))
            vals.append([float(j[0]) for j in invariant_pair(centred(mj), mj[0, 0], inv)])
        assert np.allclose(vals[0], vals[1], rtol=1e-9), (kind, vals)


def test_angle_error_is_wrapped():
    _, fv = bound_at_goal("geometric", QUADRILATERAL, "points")
    s = fv.s.copy()
    s[5] += 2 * np.pi - 0.1
    from dataclasses import replace

    assert replace(fv, s=s).error(fv.s)[5] == pytest.approx(-0.1)


def test_options_are_validated():
    with pytest.raises(InputError, match=r"orientation.*one of"):
        make_feature_set("legendre", {"orientation": "gamma"})
    with pytest.raises(InputError, match=r"options\.tau"):
        make_feature_set("legendre", {"tau": 1})
    with pytest.raises(InputError, match="expected float"):
        make_feature_set("legendre", {"rho": "big"})
    with pytest.raises(InputError, match="features: expected one of"):
        make_feature_set("hu")


def test_sxsy_as_transcribed_rotate_with_the_target():
    # (c2 + i s2) conj(c3 + i s3) has phase e^(-i theta): invariant to translation and scale
    # only. Documented in legvs.features.geometric.
    from legvs.features.base import centred
    from legvs.features.geometric import invariant_pair
    from legvs.features.moment_jet import moment_jet

    rng = np.random.default_rng(7)
    xy = rng.normal(size=(6, 2)) * 0.1
    th = 0.8
    c, s = np.cos(th), np.sin(th)
    rot = xy @ np.array([[c, s], [-s, c]])  # rotate by +theta
    out = []
    for pts in (xy, 2.0 * xy + 0.3, rot):
        mj = moment_jet(moments_of(pts, "points", 6), (0.0, 0.0, 2.0))
        sx, sy = invariant_pair(centred(mj), mj[0, 0], "sxsy")
        out.append(complex(float(sx[0]), float(sy[0])))
    assert out[1] == pytest.approx(out[0], rel=1e-9)
    assert out[2] == pytest.approx(out[0] * np.exp(-1j * th), rel=1e-9)


def test_the_documented_custom_feature_set(tmp_path, monkeypatch, rng):
    """The example of docs/features.md ("Writing a feature set"), compiled, passes the FD check."""
    import importlib.util
    import re
    from pathlib import Path

    import numba

    path = Path(__file__).parents[1] / "moments" / "test_interaction.py"
    spec = importlib.util.spec_from_file_location("interaction_checks", path)
    checks = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(checks)
    check_feature_set = checks.check_feature_set

    doc = (Path(__file__).parents[2] / "docs" / "features.md").read_text()
    section = doc.split("## Writing a feature set", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    (tmp_path / "second_moments.py").write_text(code)
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path / "cache"))  # keep it local
    spec = importlib.util.spec_from_file_location("second_moments", tmp_path / "second_moments.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    for kind in ("points", "region"):
        check_feature_set(module.SecondMomentFeatures(), kind, rng, "second-moments")


def test_kernel_parameters_take_the_types_the_kernel_annotates():
    from legvs.features.legendre import LegendreFeatures, legendre_features

    fn, args = LegendreFeatures(rho=1, sigma=2).compiled()  # ints, as a script may give
    assert fn is legendre_features
    assert [type(a) for a in args] == [float, float, bool, float] and args[:2] == (1.0, 2.0)


def test_a_kernel_is_named_by_its_module_and_a_foreign_one_by_its_file_too(tmp_path):
    import importlib.util

    from legvs.features.dispatch import KernelRef
    from legvs.features.geometric import geometric_features

    ref = KernelRef.of(geometric_features)
    assert ref.path == "legvs.features.geometric:geometric_features"
    assert KernelRef(ref.path).resolve() is geometric_features
    path = tmp_path / "mine.py"
    path.write_text("def k(m, dense, plane, a_star, z_star, ws=None):\n    return m, True\n")
    spec = importlib.util.spec_from_file_location("mine", path)
    mine = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mine)
    foreign = KernelRef.of(mine.k)
    assert foreign.path.startswith("mine:k@") and foreign.resolve() is mine.k
    with pytest.raises(InputError, match="importable kernel"):
        KernelRef("legvs.features.geometric:nothing").resolve()
