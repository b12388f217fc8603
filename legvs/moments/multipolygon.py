"""Filled multi-polygons: several disjoint components, each an outer ring with holes.

A region ``R = union_i (O_i minus union_j H_ij)`` is bounded by its rings. Green's theorem
turns its moments into a sum over directed edges with the region on their left
(:func:`legvs.moments.geometric.edge_moments`): outer rings counter-clockwise, holes
clockwise, in the orientation in which the signed area is positive. The caller may give
every ring in either orientation: each ring is re-oriented here from the sign of its own
area, so holes always subtract. A camera in front of the plane maps every ring with the
same orientation sign (the homography's Jacobian determinant has the sign of
``det H``, the same for every plane point in front of the camera), so the projected
moments are the projected edges' sum multiplied by the sign of the result's ``m00``.

Validation (once, on the plane, in metres) rejects with :class:`~legvs.errors.InputError`,
naming the ring and its edges: rings with fewer than 3 vertices or zero area,
self-intersecting rings, rings crossing each other, holes outside their outer ring or
inside another hole, and overlapping components.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.errors import InputError, float_array, quote
from legvs.moments.geometric import Moments, edge_moments, triangle_mask
from legvs.moments.planar import project_plane


def signed_area(ring: np.ndarray) -> float:
    """Shoelace area of a closed ring ``(N, 2)`` (positive counter-clockwise in x-y)."""
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


#: Most vertices of a region, all rings together: its validation takes
#: ``O(n log n)`` time for the crossings (a sweep line) and ``O(rings x n)`` for the nesting,
#: in ``O(n)`` memory.
MAX_VERTICES = 100_000


def _orient(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> int:
    """Sign of the cross product ``(b - a) x (c - a)``."""
    d = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    return (d > 0) - (d < 0)


def segments_meet(
    p0: Sequence[float], p1: Sequence[float], q0: Sequence[float], q1: Sequence[float]
) -> bool:
    """Closed segments ``p0 p1`` and ``q0 q1`` meet: a proper crossing, or touching (an
    endpoint on the other segment, a collinear overlap)."""
    o1 = _orient(*p0, *p1, *q0)
    o2 = _orient(*p0, *p1, *q1)
    o3 = _orient(*q0, *q1, *p0)
    o4 = _orient(*q0, *q1, *p1)
    if o1 * o2 < 0 and o3 * o4 < 0:
        return True

    def on(a: Sequence[float], b: Sequence[float], c: Sequence[float], o: int) -> bool:
        return (
            o == 0
            and min(a[0], b[0]) <= c[0] <= max(a[0], b[0])
            and min(a[1], b[1]) <= c[1] <= max(a[1], b[1])
        )

    return on(p0, p1, q0, o1) or on(p0, p1, q1, o2) or on(q0, q1, p0, o3) or on(q0, q1, p1, o4)


def folds_back(
    p0: Sequence[float], p1: Sequence[float], q0: Sequence[float], q1: Sequence[float]
) -> bool:
    """Two segments that share an endpoint overlap beyond it (collinear, the same way from
    it: a ring's spike of zero width)."""
    for v, u in ((p0, p1), (p1, p0)):
        for w_, w in ((q0, q1), (q1, q0)):
            if tuple(v) == tuple(w_):
                same_way = (u[0] - v[0]) * (w[0] - v[0]) + (u[1] - v[1]) * (w[1] - v[1]) > 0
                return _orient(*v, *u, *w) == 0 and same_way
    return segments_meet(p0, p1, q0, q1)  # no shared endpoint: any meeting counts


def first_meeting(
    start: np.ndarray, end: np.ndarray, adjacent: Callable[[int, int], bool]
) -> tuple[int, int] | None:
    """A pair ``(i, j)``, ``i < j``, of segments ``start[k] end[k]`` that meet
    (:func:`segments_meet`), or None when no two meet. Two ``adjacent(i, j)`` segments (the
    consecutive edges of a ring, which share a vertex) meet only where they overlap beyond
    it (:func:`folds_back`).

    Shamos and Hoey's sweep line (1976): the segments crossed by a vertical line sweeping
    left to right are kept sorted by height; two segments that meet are neighbours in that
    order just before the leftmost meeting point, so only neighbours are tested, when a
    segment enters (with its two neighbours) and when it leaves (its two neighbours
    together). ``O(n log n)`` comparisons for ``n`` segments (the order is a list: inserting
    moves at most the segments crossed by one vertical line), ``O(n)`` memory.
    """
    a = np.asarray(start, dtype=float)
    b = np.asarray(end, dtype=float)
    swap = (a[:, 0] > b[:, 0]) | ((a[:, 0] == b[:, 0]) & (a[:, 1] > b[:, 1]))
    left = np.where(swap[:, None], b, a).tolist()
    right = np.where(swap[:, None], a, b).tolist()
    n = len(left)
    events = sorted(
        [(left[k][0], left[k][1], 0, k) for k in range(n)]
        + [(right[k][0], right[k][1], 1, k) for k in range(n)]
    )  # by x, then y; at one point the segments starting there enter before others leave
    at = [0.0, 0.0]  # the sweep point

    def height(k: int) -> tuple[float, float]:
        (x0, y0), (x1, y1) = left[k], right[k]
        if x1 == x0:  # vertical: where the sweep point is on it, steepest of all
            return min(max(at[1], y0), y1), math.inf
        slope = (y1 - y0) / (x1 - x0)
        return y0 + (at[0] - x0) * slope, slope

    def meet(i: int, j: int) -> tuple[int, int] | None:
        i, j = min(i, j), max(i, j)
        test = folds_back if adjacent(i, j) else segments_meet
        return (i, j) if test(left[i], right[i], left[j], right[j]) else None

    order: list[int] = []
    for x, y, leaving, k in events:
        at[0], at[1] = x, y
        if not leaving:
            pos = bisect.bisect_left(order, height(k), key=height)
            order.insert(pos, k)
            for other in order[max(pos - 1, 0) : pos] + order[pos + 1 : pos + 2]:
                found = meet(k, other)
                if found:
                    return found
        else:
            pos = order.index(k)
            del order[pos]
            if 0 < pos < len(order):
                found = meet(order[pos - 1], order[pos])
                if found:
                    return found
    return None


def points_in_ring(points: np.ndarray, ring: np.ndarray, chunk: int = 256) -> np.ndarray:
    """Even-odd test of ``(P, 2)`` points against a closed ring (the points not on it):
    ``(P,)`` booleans, in chunks of ``chunk`` points (memory ``O(chunk x N)``)."""
    x, y = ring[:, 0], ring[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    out = np.zeros(len(points), dtype=bool)
    for c in range(0, len(points), chunk):
        p = points[c : c + chunk]
        px, py = p[:, 0:1], p[:, 1:2]
        up = (y <= py) != (yn <= py)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            xc = x + (py - y) * (xn - x) / (yn - y)
        out[c : c + chunk] = np.count_nonzero(up & (xc > px), axis=1) % 2 == 1
    return out


def point_in_ring(p: np.ndarray, ring: np.ndarray) -> bool:
    """Even-odd test of one point against a closed ring (the point not on the ring)."""
    return bool(points_in_ring(np.asarray(p, dtype=float).reshape(1, 2), ring)[0])


@dataclass(frozen=True)
class PolygonWithHoles:
    """One connected component: an outer ring and the holes cut out of it.

    Attributes:
        outer: ``(N, 2)`` vertices [m] in either orientation, not closed (last != first).
        holes: Rings ``(M, 2)`` [m] strictly inside ``outer``, disjoint, either orientation.
    """

    outer: np.ndarray
    holes: tuple[np.ndarray, ...] = ()


@dataclass(frozen=True)
class MultiPolygon:
    """A filled region made of disjoint :class:`PolygonWithHoles` on the plane ``z_o = 0``.

    Construct with :meth:`from_rings` (validated). Attributes:
        components: The components.
        start, end: ``(E, 2)`` directed edges [m], region on their left (positive area).
        area: Area of the region [m^2].
    """

    components: tuple[PolygonWithHoles, ...]
    start: np.ndarray
    end: np.ndarray
    area: float

    @classmethod
    def from_rings(
        cls,
        components: list[tuple[npt.ArrayLike, list[npt.ArrayLike]]]
        | list[npt.ArrayLike]
        | npt.ArrayLike,
        what: str = "target",
    ) -> MultiPolygon:
        """Validate and build a multi-polygon.

        Args:
            components: One ``(N, 2)`` ring (a simple polygon), a list of rings (disjoint
                components without holes), or a list of ``(outer, [hole, ...])`` pairs.
            what: Name of the input in error messages (e.g. ``"region.yaml: target"``).

        Raises:
            InputError: naming the ring (``what.components[i].outer`` or ``.holes[j]``) and
                the offending edges or vertex.
        """
        comps = _parse(components, what)
        total = sum(len(o) + sum(len(h) for h in hs) for o, hs in comps)
        if total > MAX_VERTICES:
            raise InputError(
                f"{what}: expected a region of at most {MAX_VERTICES} vertices, got {total}"
            )
        rings: list[tuple[str, np.ndarray]] = []
        for i, (outer, holes) in enumerate(comps):
            rings.append((f"{what}.components[{i}].outer", outer))
            rings += [(f"{what}.components[{i}].holes[{j}]", h) for j, h in enumerate(holes)]
        _check_rings(rings)
        _check_nesting(comps, what)
        starts, ends, area = [], [], 0.0
        for outer, holes in comps:
            for k, ring in enumerate((outer, *holes)):
                a = signed_area(ring)
                r = ring if (a > 0) == (k == 0) else ring[::-1]  # outer > 0, holes < 0
                starts.append(r)
                ends.append(np.roll(r, -1, axis=0))
                area += abs(a) if k == 0 else -abs(a)
        built = tuple(PolygonWithHoles(o, tuple(h)) for o, h in comps)
        return cls(built, np.vstack(starts), np.vstack(ends), area)

    def plane_moments(self, order: int) -> Moments:
        """Moments of the region on its own plane (``x = X``, ``y = Y`` [m])."""
        return Moments(_table(edge_moments(self.start, self.end, order), order, 1.0), "region")

    def moments(self, T_co: pin.SE3, order: int) -> Moments:
        """Exact moments of the region's image in normalized coordinates.

        Args:
            T_co: Pose of the object (target) frame in the camera frame.
            order: Highest total order.

        Raises:
            TargetLost: when a vertex is behind the camera.
        """
        xy0 = project_plane(T_co, self.start)
        xy1 = project_plane(T_co, self.end)
        m = edge_moments(xy0, xy1, order)
        return Moments(_table(m, order, np.sign(m[0, 0])), "region")


def _table(m: np.ndarray, order: int, sign: float) -> np.ndarray:
    return np.where(triangle_mask(order), m * sign, 0.0)


def _ring(r: npt.ArrayLike, what: str) -> np.ndarray:
    expected = "an (N, 2) array of finite vertices, N >= 3"
    a = float_array(r, what, expected)
    if a.ndim != 2 or a.shape[1] != 2 or len(a) < 3:
        raise InputError(f"{what}: expected {expected}, got {quote(r)}")
    if np.allclose(a[0], a[-1]):
        a = a[:-1]  # a closed ring: drop the repeated vertex
    repeated = np.all(a == np.roll(a, -1, 0), axis=1)
    if repeated.any():
        k = int(np.argmax(repeated))
        raise InputError(f"{what}: expected distinct consecutive vertices, got vertex {k} repeated")
    if len(a) < 3 or abs(signed_area(a)) < 1e-300:
        raise InputError(f"{what}: expected a ring of non-zero area, got a degenerate one")
    return a


def _parse(components: object, what: str) -> list[tuple[np.ndarray, list[np.ndarray]]]:
    """Normalize the three accepted input forms to ``[(outer, [holes])]``."""
    try:
        single = np.asarray(components, dtype=float)
    except (ValueError, TypeError, OverflowError):
        single = None  # ragged: a list of rings or of (outer, holes) pairs
    if single is not None and single.ndim == 2:
        return [(_ring(single, f"{what}.components[0].outer"), [])]
    if not isinstance(components, list | tuple) or not components:
        raise InputError(
            f"{what}: expected a ring or a non-empty list of rings, got {quote(components)}"
        )
    out = []
    for i, c in enumerate(components):
        pair = isinstance(c, tuple | list) and len(c) == 2 and isinstance(c[1], list | tuple)
        pair = pair and (len(c[1]) == 0 or np.asarray(c[1][0], dtype=object).ndim == 2)
        if pair and np.asarray(c[0], dtype=object).ndim == 2:
            outer = _ring(c[0], f"{what}.components[{i}].outer")
            holes = [_ring(h, f"{what}.components[{i}].holes[{j}]") for j, h in enumerate(c[1])]
        else:
            outer, holes = _ring(c, f"{what}.components[{i}].outer"), []
        out.append((outer, holes))
    return out


def _check_rings(rings: list[tuple[str, np.ndarray]]) -> None:
    """No ring meets itself (except adjacent edges at their vertex) or another ring:
    one sweep over every edge of every ring (:func:`first_meeting`)."""
    sizes = np.array([len(r) for _, r in rings])
    first = np.concatenate([[0], np.cumsum(sizes)])
    owner = np.repeat(np.arange(len(rings)), sizes)
    start = np.vstack([r for _, r in rings])
    end = np.vstack([np.roll(r, -1, 0) for _, r in rings])

    def adjacent(i: int, j: int) -> bool:  # i < j
        r = owner[i]
        if owner[j] != r:
            return False
        a, b, n = i - first[r], j - first[r], sizes[r]
        return bool(b == a + 1 or (a == 0 and b == n - 1))

    found = first_meeting(start, end, adjacent)
    if found is None:
        return
    i, j = found
    ra, rb = int(owner[i]), int(owner[j])
    ei, ej = int(i - first[ra]), int(j - first[rb])
    if ra == rb:
        raise InputError(
            f"{rings[ra][0]}: expected a simple ring, got edges {ei} and {ej} intersecting "
            f"(edge k joins vertices k and k+1)"
        )
    raise InputError(
        f"{rings[ra][0]}: expected rings that do not touch, got its edge {ei} meeting "
        f"edge {ej} of {rings[rb][0]}"
    )


def _check_nesting(comps: list[tuple[np.ndarray, list[np.ndarray]]], what: str) -> None:
    """Holes inside their outer ring and not inside each other; components disjoint.

    The rings do not meet (:func:`_check_rings`), so one vertex of a ring tells on which
    side of another ring the whole ring lies: each ring is tested once against the first
    vertices of all the others (``O(rings x vertices)``)."""
    for i, (outer, holes) in enumerate(comps):
        if not holes:
            continue
        firsts = np.array([h[0] for h in holes])
        outside = ~points_in_ring(firsts, outer)
        if outside.any():
            j = int(np.argmax(outside))
            raise InputError(
                f"{what}.components[{i}].holes[{j}]: expected a hole inside its outer "
                "ring, got one outside"
            )
        for k, h2 in enumerate(holes):
            inside = points_in_ring(firsts, h2)
            inside[k] = False
            if inside.any():
                j = int(np.argmax(inside))
                raise InputError(
                    f"{what}.components[{i}].holes[{j}]: expected disjoint holes, got one "
                    f"inside holes[{k}]"
                )
    firsts = np.array([outer[0] for outer, _ in comps])
    for k, (outer2, holes2) in enumerate(comps):
        inside = points_in_ring(firsts, outer2)
        inside[k] = False
        for h in holes2:  # inside a hole of components[k] is outside it
            inside[inside] &= ~points_in_ring(firsts[inside], h)
        if inside.any():
            i = int(np.argmax(inside))
            raise InputError(
                f"{what}.components[{i}]: expected disjoint components, got one inside "
                f"components[{k}]"
            )
