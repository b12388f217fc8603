"""Region validity: one check (``MultiPolygon.from_rings``: a sweep line over every edge) for
everything measured, its work bounded by the region's size."""

from __future__ import annotations

import contextlib
import io
import json
import tracemalloc

import numpy as np
import pytest

from legvs.errors import InputError
from legvs.moments.multipolygon import (
    MAX_VERTICES,
    MultiPolygon,
    first_meeting,
    folds_back,
    segments_meet,
)


def _brute(start: np.ndarray, end: np.ndarray, adjacent) -> bool:
    """Every pair tested: the reference of the sweep."""
    n = len(start)
    for i in range(n):
        for j in range(i + 1, n):
            test = folds_back if adjacent(i, j) else segments_meet
            if test(start[i].tolist(), end[i].tolist(), start[j].tolist(), end[j].tolist()):
                return True
    return False


def _ring_adjacent(n: int):
    return lambda i, j: j == i + 1 or (i == 0 and j == n - 1)


def test_the_sweep_agrees_with_every_pair_on_degenerate_rings():
    """Integer vertices on a 4 x 4 grid: shared vertices, collinear edges, spikes, vertices
    on edges, vertical edges; and random real ones."""
    rng = np.random.default_rng(7)
    checked = 0
    for trial in range(3000):
        n = int(rng.integers(3, 10))
        pts = rng.integers(0, 4, (n, 2)).astype(float) if trial % 2 else rng.normal(size=(n, 2))
        if np.any(np.all(pts == np.roll(pts, -1, 0), axis=1)):
            continue
        start, end = pts, np.roll(pts, -1, 0)
        found = first_meeting(start, end, _ring_adjacent(n))
        assert (found is not None) == _brute(start, end, _ring_adjacent(n)), pts.tolist()
        checked += 1
    assert checked > 2000


def test_a_region_at_the_request_limit_is_checked_in_linear_memory():
    """10,000 vertices: every-pair tests took 4.8 GB; the sweep a few MB."""
    t = np.linspace(0.0, 2 * np.pi, 10_000, endpoint=False)
    r = 0.1 * (1 + 0.3 * np.cos(7 * t))
    ring = np.c_[r * np.cos(t), r * np.sin(t)]
    tracemalloc.start()
    try:
        MultiPolygon.from_rings(ring)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 64 * 1024**2, peak
    bent = ring.copy()
    bent[5000] = [0.2, 0.0]  # pulled across the ring: its two edges cross the far side
    with pytest.raises(InputError, match="expected a simple ring, got edges"):
        MultiPolygon.from_rings(bent)


def test_regions_beyond_the_vertex_bound_are_refused_before_any_work():
    ring = np.c_[np.cos(np.arange(MAX_VERTICES + 1)), np.sin(np.arange(MAX_VERTICES + 1))]
    with pytest.raises(InputError, match=f"at most {MAX_VERTICES} vertices"):
        MultiPolygon.from_rings(ring)


def test_spikes_and_repeated_vertices_are_not_simple_rings():
    with pytest.raises(InputError, match="expected a simple ring"):
        MultiPolygon.from_rings([[0, 0], [2, 0], [2, 2], [1, 1], [2, 2], [0, 2]])
    with pytest.raises(InputError, match="distinct consecutive vertices"):
        MultiPolygon.from_rings([[0, 0], [1, 0], [1, 0], [1, 1]])


def test_nesting_rules_hold_ring_against_ring():
    sq = lambda c, h: [[c - h, c - h], [c + h, c - h], [c + h, c + h], [c - h, c + h]]  # noqa: E731
    MultiPolygon.from_rings([(sq(0, 4), [sq(-2, 1), sq(2, 1)]), (sq(10, 1), [])])
    with pytest.raises(InputError, match=r"holes\[1\]: expected a hole inside its outer"):
        MultiPolygon.from_rings([(sq(0, 4), [sq(-2, 1), sq(7, 1)])])
    with pytest.raises(InputError, match=r"holes\[1\]: expected disjoint holes"):
        MultiPolygon.from_rings([(sq(0, 4), [sq(0, 2), sq(0, 1)])])
    with pytest.raises(InputError, match=r"components\[1\]: expected disjoint components"):
        MultiPolygon.from_rings([(sq(0, 4), []), (sq(1, 1), [])])
    MultiPolygon.from_rings([(sq(0, 4), [sq(0, 2)]), (sq(0, 1), [])])  # an island in a hole


def _serve(request: dict) -> tuple[int, str]:
    from legvs.cli import features_json

    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        rc = features_json.serve(io.StringIO(json.dumps(request)), io.StringIO())
    return rc, err.getvalue()


SQUARE = [[0.1, 0.1], [-0.1, 0.1], [-0.1, -0.1], [0.1, -0.12]]
BOW_TIE = [[0.1, 0.1], [-0.1, -0.1], [-0.1, 0.2], [0.1, -0.1]]


@pytest.mark.parametrize("side", ["points", "desired.points"])
def test_a_self_intersecting_polygon_is_refused_on_either_side(side):
    current, desired = (BOW_TIE, SQUARE) if side == "points" else (SQUARE, BOW_TIE)
    rc, err = _serve(
        {
            "set": "legendre",
            "kind": "region",
            "points": current,
            "plane": [0, 0, 2],
            "desired": {"points": desired, "plane": [0, 0, 2], "z": 0.5},
        }
    )
    assert rc == 2 and err.startswith(f"legvs features: {side}: expected a simple polygon"), err
    assert err.count("\n") == 1


def test_huge_coordinates_are_one_line_without_warnings(capfd):
    rc, err = _serve(
        {
            "set": "legendre",
            "points": [[1e5, 1e5], [-0.1, 0.1], [-0.1, -0.1], [0.1, -0.1]],
            "plane": [0, 0, 2],
            "desired": {"points": SQUARE, "plane": [0, 0, 2], "z": 0.5},
        }
    )
    assert "Warning" not in capfd.readouterr().err and "Warning" not in err
    assert rc in (0, 2) and err.count("\n") == (1 if rc else 0)
