"""Printed images summed by grid lines: the same exact moments as edge by edge, the automatic
choice between the two, and the dense interaction matrix on them against finite differences."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from helpers import fd_jacobian, generic_pose

from legvs.errors import InputError, TargetLost
from legvs.moments import moment_interaction
from legvs.moments.geometric import edge_moments
from legvs.moments.lines import GridLines, _binomials, line_sums
from legvs.moments.planar import plane_homography, project_homography
from legvs.moments.raster import LINE_MIN_EDGES, RasterTarget
from legvs.targets.texture import TextureTarget


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def random_texture(rng: np.random.Generator, shape: tuple[int, int], width: float = 0.28):
    """Grey levels in [0, 1] with white texels (zero weight) and full-black ones."""
    return RasterTarget.texture(np.clip(rng.uniform(-0.2, 1.2, shape), 0, 1), width)


def by(target: RasterTarget, method: str) -> RasterTarget:
    return dataclasses.replace(target, method=method)


def test_lines_equal_edges_at_tilted_poses(rng):
    # Both sums are exact: they differ by rounding only, each a sum of about 10^3 terms of
    # relative rounding 1e-16 (1e-12 leaves a factor of 10 above the worst measured).
    tex = random_texture(rng, (13, 17))
    mask = np.zeros((12, 12))
    mask[2:10, 1:11] = 1
    mask[4:7, 3:6] = 0  # a hole
    binary = RasterTarget.from_weights(mask, 0.2, "region")
    for target in (tex, binary):
        for _ in range(4):
            T_co = generic_pose(rng, np.array([0.01, -0.02])).inverse()
            for order in (0, 3, 7):
                lines = by(target, "lines").moments(T_co, order).m
                edges = by(target, "edges").moments(T_co, order).m
                assert rel(lines, edges) < 1e-12
        plane = by(target, "lines").plane_moments(5).m
        assert rel(plane, by(target, "edges").plane_moments(5).m) < 1e-12


def test_lines_against_the_sum_of_projected_edges_off_centre(rng):
    # Shifted edges (as exact_texture_target builds them), and a mirrored view (X and Y
    # swapped: the signed sums change sign, the table does not).
    tex = random_texture(rng, (9, 11))
    shift = np.array([0.013, -0.021])
    moved = RasterTarget(tex.weights, tex.width, tex.kind, tex.start + shift, tex.end + shift,
                         tex.jump, "lines")  # fmt: skip
    T_co = generic_pose(rng, shift).inverse()
    H = plane_homography(T_co)
    ref = edge_moments(project_homography(H, moved.start), project_homography(H, moved.end), 6,
                       moved.jump)  # fmt: skip
    ref = ref * np.sign(ref[0, 0])
    assert rel(moved.view_moments(H, 6), ref) < 1e-12
    mirror = H[:, [1, 0, 2]]
    assert rel(moved.view_moments(mirror, 6), by(moved, "edges").view_moments(mirror, 6)) < 1e-12
    assert moved.view_moments(mirror, 6)[0, 0] > 0


def test_automatic_choice_by_edge_count(rng):
    small = random_texture(rng, (9, 14))
    assert len(small.jump) <= LINE_MIN_EDGES and small.summed_by == "edges"
    T_co = generic_pose(rng, np.zeros(2)).inverse()
    H = plane_homography(T_co)
    start, end = project_homography(H, small.start), project_homography(H, small.end)
    m = edge_moments(start, end, 5, small.jump)
    assert np.array_equal(small.moments(T_co, 5).m, np.where(m[0, 0] < 0, -m, m))  # the same bits
    large = random_texture(rng, (70, 70))
    assert len(large.jump) > LINE_MIN_EDGES and large.summed_by == "lines"
    assert by(large, "edges").summed_by == "edges" and by(small, "lines").summed_by == "lines"
    assert rel(large.moments(T_co, 5).m, by(large, "edges").moments(T_co, 5).m) < 1e-12
    with pytest.raises(InputError, match="method: expected one of auto, edges, lines"):
        by(small, "quadrature")


def test_texture_target_from_anchors_sums_by_lines(rng):
    # The kinds' moments from the images of the anchors (the free-flying camera's path).
    shape = random_texture(rng, (70, 70), 0.3)
    target = TextureTarget.of(shape)
    T_co = generic_pose(rng, np.zeros(2)).inverse()
    xy = project_homography(plane_homography(T_co), target.points)
    m = target.moments(xy, 6).m
    assert rel(m, by(shape, "edges").moments(T_co, 6).m) < 1e-12


def test_grid_lines_of_other_edges_and_views_behind():
    slanted = GridLines.from_edges([[0.0, 0.0]], [[1.0, 1.0]], [1.0])
    assert slanted is None
    tex = RasterTarget.texture(np.full((4, 4), 0.5), 0.2, "target")
    behind = pin.SE3(np.diag([1.0, -1.0, -1.0]), np.array([0.0, 0.0, -0.5]))
    with pytest.raises(TargetLost, match="behind the camera"):
        by(tex, "lines").moments(behind, 3)


def test_dense_interaction_by_lines_matches_finite_differences(rng):
    target = by(random_texture(rng, (9, 14)), "lines")
    n = 6
    p, q = np.indices((n + 1, n + 1))
    rows = p + q <= n - 1
    for _ in range(4):
        T = generic_pose(rng, np.array([0.02, 0.0]))
        R, t = T.rotation, T.translation
        normal = R.T @ np.array([0.0, 0.0, 1.0])
        L = moment_interaction(target.moments(T.inverse(), n), normal / (normal @ (-(R.T @ t))))
        L_fd = fd_jacobian(lambda Tm: target.moments(Tm.inverse(), n).m, T)
        err = np.abs(L - L_fd)[rows]
        bound = 1e-6 * np.abs(L_fd[rows]) + 1e-7 * np.abs(L_fd[0, 0]).max()
        assert np.all(err <= bound), f"max excess {np.max(err - bound):.3g}"


def test_line_sums_as_python_equal_compiled(rng):
    # A small image runs the kernel as Python until compiling pays (legvs.core.kernel).
    g = by(random_texture(rng, (5, 7)), "lines").grid_lines
    H = plane_homography(generic_pose(rng, np.zeros(2)).inverse())
    args = (H, g.axis, g.value, g.offsets, g.s, g.omega, _binomials(5))
    m_py, z_py = line_sums.py_func(*args)
    m, z = line_sums(*args)
    assert z_py == z and rel(m_py, m) < 1e-14
