"""Exact moments of multi-polygons, parametric curves and printed images, and the dense
interaction matrix of each against finite differences of those moments at tilted poses."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from helpers import fd_jacobian, generic_pose

from legvs.camera.intrinsics import Intrinsics
from legvs.errors import InputError
from legvs.moments import image_moments, moment_interaction, polygon_moments
from legvs.moments.curves import ellipse, rounded_star, superellipse
from legvs.moments.geometric import edge_moments
from legvs.moments.multipolygon import MultiPolygon
from legvs.moments.planar import project_plane
from legvs.moments.raster import RasterTarget, load_grey

OUTER = np.array([[-0.12, -0.1], [0.14, -0.08], [0.1, 0.12], [-0.02, 0.04], [-0.1, 0.11]])
HOLE = np.array([[-0.05, -0.05], [0.05, -0.04], [0.06, 0.03]])
ISLAND = np.array([[0.2, 0.0], [0.3, 0.02], [0.25, 0.1]])


def T_co_of(T_wc: pin.SE3) -> pin.SE3:
    """Target frame = world frame: ``T_co = T_wc^-1``."""
    return T_wc.inverse()


def image_poly(T_wc: pin.SE3, ring: np.ndarray, order: int) -> np.ndarray:
    """Independent reference: ``polygon_moments`` of the projected ring."""
    R, t = T_wc.rotation, T_wc.translation
    Pc = (np.c_[ring, np.zeros(len(ring))] - t) @ R
    return polygon_moments(Pc[:, :2] / Pc[:, 2:], order).m


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def test_edge_moments_match_polygon_closed_form(rng):
    for order in (3, 6, 9):
        v = rng.normal(size=(9, 2)) * 0.3
        m = edge_moments(np.roll(v, 1, axis=0), v, order)
        assert rel(m * np.sign(m[0, 0]), polygon_moments(v, order).m) < 1e-14


def test_multipolygon_holes_and_components_any_orientation(rng):
    target = MultiPolygon.from_rings([(OUTER[::-1], [HOLE]), (ISLAND, [])])
    same = MultiPolygon.from_rings([(OUTER, [HOLE[::-1]]), (ISLAND[::-1], [])])
    expected_area = 0.0
    for ring, s in ((OUTER, 1), (HOLE, -1), (ISLAND, 1)):
        expected_area += s * polygon_moments(ring, 0).m[0, 0]
    assert target.area == pytest.approx(expected_area, rel=1e-14)
    for _ in range(5):
        T = generic_pose(rng, np.array([0.05, 0.0]))
        ref = image_poly(T, OUTER, 6) - image_poly(T, HOLE, 6) + image_poly(T, ISLAND, 6)
        assert rel(target.moments(T_co_of(T), 6).m, ref) < 1e-13
        assert rel(same.moments(T_co_of(T), 6).m, ref) < 1e-13


@pytest.mark.parametrize(
    "rings, message",
    [
        ([[0, 0], [2, 2], [2, 0], [0, 1]], r"components\[0\]\.outer: .*edges 0 and 2 intersecting"),
        (
            [(OUTER, [HOLE + np.array([0.08, 0.0])])],
            r"outer: expected rings that do not touch.*holes\[0\]",
        ),
        ([(OUTER, [HOLE + np.array([0.0, 0.6])])], r"holes\[0\]: expected a hole inside"),
        (
            [(OUTER, [HOLE, (HOLE - [0.02, -0.02]) * 0.3 + [0.02, -0.02]])],
            r"holes\[1\]: expected disjoint holes",
        ),
        ([OUTER, OUTER * 0.1], r"components\[1\]: expected disjoint components"),
        ([[0, 0], [1, 0], [2, 0]], r"components\[0\]\.outer: expected a ring of non-zero area"),
    ],
)
def test_multipolygon_validation_names_the_ring(rings, message):
    with pytest.raises(InputError, match=message):
        MultiPolygon.from_rings(rings, what="t.yaml: target")


def test_island_inside_a_hole_is_a_valid_component():
    MultiPolygon.from_rings([(OUTER, [HOLE]), (HOLE * 0.2 + [0.01, -0.005], [])])


def test_curve_closed_forms_on_the_plane():
    a, b = 0.11, 0.05
    m = ellipse(a, b).plane_moments(4).m
    assert m[0, 0] == pytest.approx(np.pi * a * b, rel=1e-13)
    assert m[2, 0] == pytest.approx(np.pi * a**3 * b / 4, rel=1e-13)
    assert m[0, 2] == pytest.approx(np.pi * a * b**3 / 4, rel=1e-13)
    assert rel(superellipse(a, b, 2).plane_moments(4).m, m) < 1e-13
    # |x/a|^4 + |y/b|^4 <= 1 has area 4 a b Gamma(1 + 1/4)^2 / Gamma(1 + 1/2)
    from math import gamma

    s4 = superellipse(a, b, 4).plane_moments(0).m[0, 0]
    assert s4 == pytest.approx(4 * a * b * gamma(1.25) ** 2 / gamma(1.5), rel=1e-12)


def richardson_polygon(curve, T: pin.SE3, order: int, n: int) -> np.ndarray:
    """Polygon moments of the projected N-gon and 2N-gon extrapolated (error N^-2 -> N^-4)."""
    T_co = T_co_of(T)

    def ngon(k: int) -> np.ndarray:
        xy = project_plane(T_co, curve.polygon(k))
        m = edge_moments(np.roll(xy, 1, axis=0), xy, order)
        return m * np.sign(m[0, 0])

    return (4 * ngon(2 * n) - ngon(n)) / 3


@pytest.mark.parametrize(
    "curve",
    [
        ellipse(0.12, 0.06, center=(0.02, -0.01), angle=0.4),
        superellipse(0.1, 0.07, 6, angle=-0.3),
        rounded_star(0.1, 0.25, 5, center=(0.01, 0.02)),
    ],
    ids=lambda c: c.name,
)
def test_curve_moments_exact_under_tilted_poses(curve, rng):
    curve.check_simple()
    for _ in range(4):
        T = generic_pose(rng, np.zeros(2), max_deg=50.0)
        m = curve.moments(T_co_of(T), 7).m
        assert rel(m, richardson_polygon(curve, T, 7, 20000)) < 2e-9


def test_rounded_star_is_not_convex():
    c = rounded_star(0.1, 0.25, 5)
    _, dxy = c.samples(256)
    turn = np.sign(dxy[:, 0] * np.roll(dxy[:, 1], -1) - dxy[:, 1] * np.roll(dxy[:, 0], -1))
    assert (turn > 0).any() and (turn < 0).any()


def test_raster_binary_and_texture_exact(rng):
    W, H, width = 12, 8, 0.24
    grey = rng.uniform(0, 1, (H, W))
    grey[grey > 0.7] = 1.0
    s = width / W
    # on the plane: texels are pixels of an image with 1/s pixels per metre
    intr = Intrinsics(1 / s, 1 / s, W / 2 - 0.5, H / 2 - 0.5, W, H)
    tex = RasterTarget.texture(grey, width)
    assert rel(tex.plane_moments(5).m, image_moments(1 - grey, intr, 5).m) < 1e-13
    binary = RasterTarget.binary(grey, width)
    assert rel(binary.plane_moments(5).m, image_moments(grey < 0.5, intr, 5).m) < 1e-13
    # under a homography: brute-force sum of every projected texel square
    T = generic_pose(rng, np.zeros(2))
    ref = np.zeros((6, 6))
    for r in range(H):
        for c in range(W):
            x0, y0 = (c - W / 2) * s, (r - H / 2) * s
            sq = np.array([[x0, y0], [x0 + s, y0], [x0 + s, y0 + s], [x0, y0 + s]])
            ref += (1 - grey[r, c]) * image_poly(T, sq, 5)
    assert rel(tex.moments(T_co_of(T), 5).m, ref) < 1e-12


def test_binary_image_with_hole_is_the_multipolygon():
    mask = np.zeros((10, 10))
    mask[2:8, 1:9] = 1
    mask[4:6, 3:5] = 0
    r = RasterTarget.from_weights(mask, 0.5, "region")
    assert len(r.jump) == 8  # four runs per ring
    s = 0.05
    outer = np.array([[1, 2], [9, 2], [9, 8], [1, 8]]) * s - 0.25
    hole = np.array([[3, 4], [5, 4], [5, 6], [3, 6]]) * s - 0.25
    mp = MultiPolygon.from_rings([(outer, [hole])])
    T = pin.SE3(pin.rpy.rpyToMatrix(0.4, -0.3, 0.2), np.array([0.01, 0.02, 0.7]))
    assert rel(r.moments(T, 6).m, mp.moments(T, 6).m) < 1e-13


def test_image_file_errors(tmp_path):
    import cv2

    with pytest.raises(InputError, match=r"target\.image: expected an image file.*nope\.png"):
        load_grey(tmp_path / "nope.png")
    bad = tmp_path / "bad.png"
    bad.write_text("not an image")
    with pytest.raises(InputError, match=r"target\.image: .*bad\.png: expected a readable image"):
        load_grey(bad)
    white = tmp_path / "white.png"
    cv2.imwrite(str(white), np.full((8, 8), 255, np.uint8))
    with pytest.raises(InputError, match="all-white"):
        RasterTarget.binary(load_grey(white), 0.2)
    rgba = np.zeros((4, 4, 4), np.uint8)  # transparent black = white plate
    cv2.imwrite(str(tmp_path / "a.png"), rgba)
    assert np.allclose(load_grey(tmp_path / "a.png"), 1.0)


# -- the dense interaction matrix against finite differences of the exact moments ----------
def plane_of(T_wc: pin.SE3) -> np.ndarray:
    R, t = T_wc.rotation, T_wc.translation
    n = R.T @ np.array([0.0, 0.0, 1.0])
    return n / (n @ (-(R.T @ t)))


def texture_target(rng) -> RasterTarget:
    grey = np.clip(rng.uniform(-0.2, 1.2, (9, 14)), 0, 1)
    return RasterTarget.texture(grey, 0.28)


@pytest.mark.parametrize(
    "make",
    [
        lambda rng: MultiPolygon.from_rings([(OUTER, [HOLE]), (ISLAND, [])]),
        lambda rng: rounded_star(0.1, 0.25, 5, center=(0.01, 0.02)),
        lambda rng: ellipse(0.12, 0.05, angle=0.3),
        texture_target,
    ],
    ids=["multipolygon", "rounded_star", "ellipse", "texture"],
)
def test_dense_interaction_matches_finite_differences(make, rng):
    target = make(rng)
    if hasattr(target, "tol"):
        target.tol = 1e-14  # finite differences divide the rounding by h
    n = 6
    p, q = np.indices((n + 1, n + 1))
    rows = p + q <= n - 1
    for _ in range(6):
        T = generic_pose(rng, np.array([0.02, 0.0]))
        L = moment_interaction(target.moments(T_co_of(T), n), plane_of(T))
        L_fd = fd_jacobian(lambda Tm: target.moments(T_co_of(Tm), n).m, T)
        err = np.abs(L - L_fd)[rows]
        bound = 1e-6 * np.abs(L_fd[rows]) + 1e-7 * np.abs(L_fd[0, 0]).max()
        assert np.all(err <= bound), f"max excess {np.max(err - bound):.3g}"
