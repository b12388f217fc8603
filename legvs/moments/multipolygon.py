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

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.errors import InputError
from legvs.moments.geometric import Moments, edge_moments, triangle_mask
from legvs.moments.planar import project_plane


def signed_area(ring: np.ndarray) -> float:
    """Shoelace area of a closed ring ``(N, 2)`` (positive counter-clockwise in x-y)."""
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _orient(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Sign of the cross product ``(b - a) x (c - a)``, broadcast over leading axes."""
    d = (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (
        c[..., 0] - a[..., 0]
    )
    return np.sign(d)


def crossing_pairs(a0: np.ndarray, a1: np.ndarray, b0: np.ndarray, b1: np.ndarray) -> np.ndarray:
    """``(Ea, Eb)`` booleans: segment ``a0[i] a1[i]`` meets segment ``b0[j] b1[j]``.

    Proper crossings and touching (an endpoint on the other segment, collinear overlap) both
    count; the caller masks the pairs of adjacent edges of one ring, which share a vertex.
    """
    A0, A1 = a0[:, None, :], a1[:, None, :]
    B0, B1 = b0[None, :, :], b1[None, :, :]
    o1, o2 = _orient(A0, A1, B0), _orient(A0, A1, B1)
    o3, o4 = _orient(B0, B1, A0), _orient(B0, B1, A1)
    proper = (o1 * o2 < 0) & (o3 * o4 < 0)

    def on_segment(p0: np.ndarray, p1: np.ndarray, q: np.ndarray, o: np.ndarray) -> np.ndarray:
        lo, hi = np.minimum(p0, p1), np.maximum(p0, p1)
        return (o == 0) & np.all((q >= lo) & (q <= hi), axis=-1)

    touch = (
        on_segment(A0, A1, B0, o1)
        | on_segment(A0, A1, B1, o2)
        | on_segment(B0, B1, A0, o3)
        | on_segment(B0, B1, A1, o4)
    )
    return proper | touch


def point_in_ring(p: np.ndarray, ring: np.ndarray) -> bool:
    """Even-odd test of one point against a closed ring (the point not on the ring)."""
    x, y = ring[:, 0], ring[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    up = (y <= p[1]) != (yn <= p[1])
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = x + (p[1] - y) * (xn - x) / (yn - y)
    return bool(np.count_nonzero(up & (xc > p[0])) % 2)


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
    a = np.asarray(r, dtype=float)
    if a.ndim != 2 or a.shape[1] != 2 or len(a) < 3 or not np.all(np.isfinite(a)):
        raise InputError(f"{what}: expected an (N, 2) array of finite vertices, N >= 3, got {r!r}")
    if np.allclose(a[0], a[-1]):
        a = a[:-1]  # a closed ring: drop the repeated vertex
    if len(a) < 3 or abs(signed_area(a)) < 1e-300:
        raise InputError(f"{what}: expected a ring of non-zero area, got a degenerate one")
    return a


def _parse(components: object, what: str) -> list[tuple[np.ndarray, list[np.ndarray]]]:
    """Normalize the three accepted input forms to ``[(outer, [holes])]``."""
    try:
        single = np.asarray(components, dtype=float)
    except (ValueError, TypeError):
        single = None  # ragged: a list of rings or of (outer, holes) pairs
    if single is not None and single.ndim == 2:
        return [(_ring(single, f"{what}.components[0].outer"), [])]
    if not isinstance(components, list | tuple) or not components:
        raise InputError(
            f"{what}: expected a ring or a non-empty list of rings, got {components!r}"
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
    """No ring meets itself (except adjacent edges at their vertex) or another ring."""
    for a, (name_a, ra) in enumerate(rings):
        for name_b, rb in rings[a:]:
            hit = crossing_pairs(ra, np.roll(ra, -1, 0), rb, np.roll(rb, -1, 0))
            if rb is ra:
                n = len(ra)
                i, j = np.indices((n, n))
                hit &= (j > i + 1) & ~((i == 0) & (j == n - 1))  # skip adjacent edges
            if hit.any():
                i, j = (int(k) for k in np.argwhere(hit)[0])
                if rb is ra:
                    raise InputError(
                        f"{name_a}: expected a simple ring, got edges {i} and {j} intersecting "
                        f"(edge k joins vertices k and k+1)"
                    )
                raise InputError(
                    f"{name_a}: expected rings that do not touch, got its edge {i} meeting "
                    f"edge {j} of {name_b}"
                )


def _check_nesting(comps: list[tuple[np.ndarray, list[np.ndarray]]], what: str) -> None:
    """Holes inside their outer ring and not inside each other; components disjoint."""
    for i, (outer, holes) in enumerate(comps):
        for j, h in enumerate(holes):
            if not point_in_ring(h[0], outer):
                raise InputError(
                    f"{what}.components[{i}].holes[{j}]: expected a hole inside its outer "
                    "ring, got one outside"
                )
            for k, h2 in enumerate(holes):
                if k != j and point_in_ring(h[0], h2):
                    raise InputError(
                        f"{what}.components[{i}].holes[{j}]: expected disjoint holes, got one "
                        f"inside holes[{k}]"
                    )
    for i, (outer, _) in enumerate(comps):
        for k, (outer2, holes2) in enumerate(comps):
            if k == i or not point_in_ring(outer[0], outer2):
                continue
            if not any(point_in_ring(outer[0], h) for h in holes2):
                raise InputError(
                    f"{what}.components[{i}]: expected disjoint components, got one inside "
                    f"components[{k}]"
                )
