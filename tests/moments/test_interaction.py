"""Every interaction matrix against central finite differences of the real geometry.

The reference moves the camera by ``exp6(+-h e_j)``, re-projects the 3-D points with plain
numpy (not legvs.core.geometry) and differentiates the feature values numerically (Richardson
extrapolation of central differences). Poses are generic: tilted planes (A, B != 0) and
rotations up to 40 degrees.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import fd_jacobian, generic_pose, moments_of, observe, random_polygon

from legvs.features import FEATURE_SETS, make_feature_set, wrap_angle
from legvs.moments import moment_interaction
from legvs.targets import QUADRILATERAL, SQUARE

N_POSES = 20

CASES = [
    ("legendre", {}),
    ("legendre", {"orientation": "theta4", "rho": 0.2, "sigma": -0.7}),
    ("legendre-paper", {}),
    ("geometric", {"invariants": "pxpy"}),
    ("geometric", {"invariants": "sxsy"}),
    ("geometric", {"invariants": "points5"}),
    ("legendre-redundant", {}),
    ("legendre-redundant", {"extra": 3, "orientation": "theta4"}),
    ("zernike", {}),
    ("zernike", {"orientation": "theta4"}),
]


def assert_close(L: np.ndarray, L_fd: np.ndarray, label: str) -> None:
    err = np.abs(L - L_fd)
    bound = 1e-5 * np.abs(L_fd) + 1e-8
    assert np.all(err <= bound), f"{label}: max excess {np.max(err - bound):.3g}\n{L}\n{L_fd}"


@pytest.mark.parametrize("kind", ["points", "region"])
def test_raw_moment_interaction(kind, rng):
    pts = random_polygon(rng, 6)
    for _ in range(N_POSES):
        T = generic_pose(rng, pts.mean(0))
        xy, plane = observe(T, pts)
        n = 6
        L = moment_interaction(moments_of(xy, kind, n), plane)
        idx = [(p, q) for p in range(n) for q in range(n - p)]
        L = np.array([L[p, q] for p, q in idx])

        def value(Tm, idx=idx, n=n):
            m = moments_of(observe(Tm, pts)[0], kind, n).m
            return np.array([m[p, q] for p, q in idx])

        L_fd = fd_jacobian(value, T)
        scale = np.abs(value(T))[:, None] + 1e-300
        # raw moments span decades: compare relative to each moment's own size
        assert np.all(np.abs(L - L_fd) <= 1e-6 * np.abs(L_fd) + 1e-9 * scale), kind


def check_feature_set(
    fs, kind: str, rng: np.random.Generator, label: str, pts: np.ndarray | None = None
) -> None:
    """Bind ``fs`` at the goal of ``pts`` (default: the quadrilateral, plus a fifth dot for
    points); ``L_s`` vs finite differences at N_POSES poses."""
    if pts is None:
        pts = QUADRILATERAL if kind == "region" else np.r_[QUADRILATERAL, [[0.05, 0.02]]]
    T_star = pin.SE3(np.eye(3), np.r_[pts.mean(0), -0.5])
    xy_star, _ = observe(T_star, pts)
    bound = fs.bind(moments_of(xy_star, kind, fs.moment_order()), 0.5)
    checked = 0
    for _ in range(N_POSES):
        T = generic_pose(rng, pts.mean(0))
        xy, plane = observe(T, pts)
        assert abs(plane[0]) > 1e-3 or abs(plane[1]) > 1e-3  # tilted
        fv = bound.evaluate(moments_of(xy, kind, bound.moment_order()), plane)
        ang = np.asarray(fv.angles)

        def value(Tm, fv=fv, ang=ang):
            xy_m, plane_m = observe(Tm, pts)  # the moved pose's own image and plane
            s = bound.evaluate(moments_of(xy_m, kind, bound.moment_order()), plane_m).s
            d = s - fv.s
            d[ang] = wrap_angle(d[ang])
            return fv.s + d

        assert_close(fv.L, fd_jacobian(value, T), f"{label} {kind}")
        checked += 1
    assert checked == N_POSES


@pytest.mark.parametrize("name,options", CASES)
@pytest.mark.parametrize("kind", ["points", "region"])
def test_feature_interaction_matrices(name, options, kind, rng):
    check_feature_set(make_feature_set(name, options), kind, rng, f"{name} {options}")


@pytest.mark.parametrize("kind", ["points", "region"])
def test_theta4_interaction_on_the_square(kind, rng):
    """The square's set (orientation theta4, chosen by auto) against finite differences."""
    fs = make_feature_set("legendre")
    pts = SQUARE
    bound = fs.bind(moments_of(observe(pin.SE3(np.eye(3), np.r_[pts.mean(0), -0.5]), pts)[0],
                               kind, 5), 0.5)  # fmt: skip
    assert bound.names()[-1] == "theta4"
    check_feature_set(fs, kind, rng, f"legendre theta4 {kind}", pts=pts)


def test_every_registered_set_is_checked():
    assert {name for name, _ in CASES + SCENE_CASES} == set(FEATURE_SETS)


#: Sets on a scene's weighted photometric moments and frame (rendered by warping a poster).
SCENE_CASES = [
    ("legendre", {}),
    ("geometric", {"invariants": "pxpy"}),
    ("legendre-redundant", {}),
    ("tchebichef", {"order": 4}),
    ("tchebichef", {"normalize": True}),
    ("photometric", {}),
]


@pytest.mark.parametrize("name,options", SCENE_CASES)
def test_scene_feature_interaction_matrices(name, options, rng):
    """``L_s`` on a scene against finite differences of the features of rendered frames
    (3 x 3 samples per pixel, steps of 2 mm / 2 mrad, 0.3 mm / 0.3 mrad for pixels) at tilted
    poses. Moment sets: each
    feature's row within 2 % of its largest entry (the pixel sums' discretization, amplified
    by the feature formulas); photometric: the pixel features' matrix within 3 % (Frobenius;
    the image gradient is a 3 x 3 Sobel filter of the frame, 1.4 % measured)."""
    import dataclasses

    from helpers import smooth_poster

    from legvs.camera.intrinsics import Intrinsics
    from legvs.core.geometry import plane_parameters
    from legvs.moments.planar import plane_homography
    from legvs.targets.scene import SceneTarget
    from legvs.vision.config import VisionConfig

    intr = Intrinsics.from_fovy(320, 240, 60.0)
    sc = dataclasses.replace(SceneTarget.of(smooth_poster(rng)), subsamples=3).for_camera(intr, 0.5)
    fs = make_feature_set(name, options)
    order = fs.moment_order()

    def seen(T_oc):
        T_co = T_oc.inverse()
        frame = sc.render(plane_homography(T_co))
        return sc.measure(frame, intr, order, VisionConfig()).moments, plane_parameters(T_co)

    T_star = pin.SE3(np.eye(3), np.array([0.0, 0.0, -0.5]))
    m_star, plane_star = seen(T_star)
    bound = fs.bind(m_star, 1.0 / plane_star[2])
    for _ in range(2):
        R = pin.rpy.rpyToMatrix(*np.radians(rng.uniform(-15, 15, 3)))
        T = pin.SE3(R, np.r_[rng.uniform(-0.04, 0.04, 2), 0.0] - R[:, 2] * rng.uniform(0.45, 0.55))
        fv = bound.evaluate(*seen(T))
        ang = np.asarray(fv.angles)

        def value(Tm, fv=fv, ang=ang):
            d = bound.evaluate(*seen(Tm)).s - fv.s
            d[ang] = wrap_angle(d[ang])
            return fv.s + d

        # pixels: a step of 0.1 pixel (intensities are not linear over a pixel)
        L_fd = fd_jacobian(value, T, h=3e-4 if name == "photometric" else 2e-3)
        if name == "photometric":
            rel = np.linalg.norm(fv.L - L_fd) / np.linalg.norm(L_fd)
            assert rel < 0.03, rel
        else:
            err = np.abs(fv.L - L_fd).max(axis=1) / np.abs(L_fd).max(axis=1)
            assert err.max() < 2e-2, (name, err)
