"""Image files printed on the plane: exact moments of binary masks and of grey textures.

An image of ``W x H`` texels printed ``width`` metres wide (texel side ``s = width / W``,
height ``H s`` from the aspect ratio) is centred on the object origin, texel ``(row r,
column c)`` covering ``X in [(c - W/2) s, (c + 1 - W/2) s]``, ``Y in [(r - H/2) s,
(r + 1 - H/2) s]`` (rows go along ``+Y``: at the desired pose the camera sees it upright).

Its weight ``w`` is piecewise constant on texels: 0/1 for a binary mask (``kind: region``,
dark = 1), the darkness ``1 - grey`` for a texture (``kind: texture``, plate white = 0).
Green's theorem applied texel by texel turns ``∫ w x^p y^q`` into a sum over the texel
edges, and an edge shared by two texels appears twice with opposite directions: what is
left is each grid edge weighted by the **jump** of ``w`` across it (left minus right).
For a binary mask these are exactly the pixel-boundary polygons with their holes. The
homography maps every edge to a straight segment, so
:func:`legvs.moments.geometric.edge_moments` on the projected edges is exact under any
pose. Collinear neighbouring edges with the same jump are merged into one (runs), so a
binary letter costs its number of boundary runs, not its number of texels.

A photograph's every grey-level step is a jump: a 451 x 300 photo has about 260,000 edges.
All of them lie on the ``W + 1 + H + 1`` grid lines, and :class:`~legvs.moments.lines.
GridLines` sums them line by line, exactly too, in one compiled pass over the grid's
vertices: :meth:`RasterTarget.view_moments` takes that path for an image of more than
:data:`LINE_MIN_EDGES` edges (``method="auto"``), or as ``method`` says.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.errors import InputError, expect
from legvs.moments.geometric import Moments, edge_moments, triangle_mask
from legvs.moments.lines import GridLines
from legvs.moments.planar import plane_homography, project_homography

#: How :meth:`RasterTarget.view_moments` sums the jump edges: ``edges`` (Green's theorem
#: edge by edge, :func:`~legvs.moments.geometric.edge_moments`), ``lines`` (the vertices of
#: each grid line, :class:`~legvs.moments.lines.GridLines`, compiled) or ``auto``.
METHODS = ("auto", "edges", "lines")

#: Edges above which ``auto`` sums by lines. Both paths are exact and cost in proportion to
#: the edges. The edge path (numpy) needs nothing compiled; the line path is compiled once
#: (then read from the kernel cache) and far cheaper per edge. Above this count a servo run
#: of a few hundred iterations spends more on views by edges than the line kernel's one
#: compile costs (``reports/dense-targets.md``); below it the edges stay, and with them the
#: shipped images' moments (874 and 2,170 edges) bit for bit.
LINE_MIN_EDGES = 8192

#: Most pixels of a target image (a 4096 x 4096 print; 128 MiB as float64 grey levels).
MAX_TARGET_PIXELS = 4096 * 4096


def load_grey(path: str | Path, what: str = "target.image") -> np.ndarray:
    """Grey levels of an image file in ``[0, 1]`` (``(H, W)`` float; alpha composited on white).

    The file is read and checked before it is decoded (:func:`legvs.core.files.decode_image`:
    at most :data:`MAX_TARGET_PIXELS` pixels).

    Raises:
        InputError: naming the file and ``what`` if it is missing or unreadable.
    """
    import cv2  # only image targets need OpenCV

    from legvs.core.files import decode_image

    p = Path(path)
    if not p.is_file():
        raise InputError(f"{what}: expected an image file, got no file at {str(p)!r}")
    img = decode_image(p, what, cv2.IMREAD_UNCHANGED, MAX_TARGET_PIXELS)
    depth = 65535.0 if img.dtype == np.uint16 else 255.0
    img = img.astype(float) / depth
    if img.ndim == 3:
        alpha = img[..., 3] if img.shape[2] == 4 else 1.0
        bgr = img[..., :3] if img.shape[2] >= 3 else np.repeat(img[..., :1], 3, axis=2)
        grey = 0.114 * bgr[..., 0] + 0.587 * bgr[..., 1] + 0.299 * bgr[..., 2]
        img = grey * alpha + (1.0 - alpha)
    return img


def _runs(J: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Maximal runs of equal non-zero values along axis 1 of ``J`` ``(L, n)``.

    Returns:
        ``(line, start, stop, value)``: run ``k`` covers ``J[line, start:stop] == value``.
    """
    L, _ = J.shape
    pad = np.full((L, 1), np.nan)
    Jp = np.concatenate([pad, J, pad], axis=1)
    line, k = np.nonzero(Jp[:, 1:] != Jp[:, :-1])  # run boundaries, row-major order
    same = line[:-1] == line[1:]
    line, start, stop = line[:-1][same], k[:-1][same], k[1:][same]
    value = J[line, start]
    keep = value != 0
    return line[keep], start[keep], stop[keep], value[keep]


def jump_edges(weights: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Directed grid edges of a piecewise-constant density, weighted by its jumps.

    Grid coordinates: texel ``(r, c)`` is the square ``[c, c + 1] x [r, r + 1]`` in
    ``(u, v)``. Vertical edges ``(c, r) -> (c, r + 1)`` carry ``w[r, c - 1] - w[r, c]``;
    horizontal edges ``(c, r) -> (c + 1, r)`` carry ``w[r, c] - w[r - 1, c]`` (outside the
    image ``w = 0``). Then ``sum_e jump_e * edge term`` of Green's theorem equals
    ``∫ w u^p v^q`` (positive orientation: ``m00 = sum w``).

    Returns:
        ``(start, end, jump)``: ``(E, 2)`` grid points and ``(E,)`` jumps.
    """
    w = np.asarray(weights, dtype=float)
    wp = np.pad(w, 1)
    Jv = (wp[1:-1, :-1] - wp[1:-1, 1:]).T  # (W + 1, H): line c, along r
    Jh = wp[1:, 1:-1] - wp[:-1, 1:-1]  # (H + 1, W): line r, along c
    c, r0, r1, jv = _runs(Jv)
    r, c0, c1, jh = _runs(Jh)
    start = np.r_[np.c_[c, r0], np.c_[c0, r]].astype(float)
    end = np.r_[np.c_[c, r1], np.c_[c1, r]].astype(float)
    return start, end, np.r_[jv, jh]


@dataclass(frozen=True)
class RasterTarget:
    """An image printed on the plane ``z_o = 0``, with exact moments from any pose.

    Build with :meth:`binary` or :meth:`texture`. Attributes:
        weights: ``(H, W)`` texel weights (1 = black ink, 0 = white plate).
        width: Printed width [m]; the height is ``width * H / W``.
        kind: ``region`` (binary mask) or ``texture`` (grey-level weights).
        start, end: ``(E, 2)`` jump edges on the plane [m].
        jump: ``(E,)`` their jumps.
        method: How views are summed, one of :data:`METHODS` (``auto``: by lines above
            :data:`LINE_MIN_EDGES` edges, else by edges).
    """

    weights: np.ndarray
    width: float
    kind: str
    start: np.ndarray
    end: np.ndarray
    jump: np.ndarray
    method: str = "auto"

    def __post_init__(self) -> None:
        expect(self.method in METHODS, "method", f"one of {', '.join(METHODS)}", self.method)

    @classmethod
    def from_weights(
        cls, weights: npt.ArrayLike, width: float, kind: str, what: str = "target"
    ) -> RasterTarget:
        """From texel weights in ``[0, 1]`` (rows along ``+Y``)."""
        w = np.asarray(weights, dtype=float)
        expect(w.ndim == 2 and min(w.shape) >= 2, f"{what}.image", "a 2-D image", w.shape)
        expect(width > 0 and np.isfinite(width), f"{what}.width", "a width > 0 in metres", width)
        expect(kind in ("region", "texture"), f"{what}.kind", "region or texture", kind)
        if not np.any(w > 0):
            raise InputError(f"{what}.image: expected some dark pixels, got an all-white image")
        H, W = w.shape
        s = width / W
        g0, g1, jump = jump_edges(w)
        offset = np.array([W / 2, H / 2])
        return cls(w, float(width), kind, (g0 - offset) * s, (g1 - offset) * s, jump)

    @classmethod
    def binary(
        cls, grey: npt.ArrayLike, width: float, threshold: float = 0.5, what: str = "target"
    ) -> RasterTarget:
        """Dark texels (``grey < threshold``, grey in ``[0, 1]``) as the region."""
        w = (np.asarray(grey, dtype=float) < threshold).astype(float)
        return cls.from_weights(w, width, "region", what)

    @classmethod
    def texture(cls, grey: npt.ArrayLike, width: float, what: str = "target") -> RasterTarget:
        """Weights ``1 - grey`` (grey in ``[0, 1]``, white = 0)."""
        w = np.clip(1.0 - np.asarray(grey, dtype=float), 0.0, 1.0)
        return cls.from_weights(w, width, "texture", what)

    @property
    def height(self) -> float:
        """Printed height [m]."""
        return self.width * self.weights.shape[0] / self.weights.shape[1]

    @property
    def summed_by(self) -> str:
        """``edges`` or ``lines``: the path :meth:`view_moments` takes (see :data:`METHODS`)."""
        if self.method != "auto":
            return self.method
        return "lines" if len(self.jump) > LINE_MIN_EDGES else "edges"

    @functools.cached_property
    def grid_lines(self) -> GridLines:
        """The jump edges as weighted vertices on their grid lines (built once)."""
        lines = GridLines.from_edges(self.start, self.end, self.jump)
        expect(lines is not None, "jump edges", "vertical or horizontal edges", "others")
        return lines  # type: ignore[return-value]

    def view_moments(self, H: np.ndarray, order: int) -> np.ndarray:
        """Exact weighted moments ``(n + 1, n + 1)`` of the image seen through the
        plane-to-image homography ``H`` (``P = H (X, Y, 1)``, ``x = P_x / P_z``), either
        orientation of ``H`` giving the positive table; summed as :attr:`summed_by` says.

        Raises:
            TargetLost: when an edge end is not in front of the camera.
        """
        if self.summed_by == "lines":
            m = self.grid_lines.moments(H, order)
        else:
            m = edge_moments(
                project_homography(H, self.start), project_homography(H, self.end), order, self.jump
            )
        return np.where(triangle_mask(order), m * np.sign(m[0, 0]), 0.0)

    def plane_moments(self, order: int) -> Moments:
        """Weighted moments on the plane itself [m]."""
        return Moments(self.view_moments(np.eye(3), order), "region")

    def moments(self, T_co: pin.SE3, order: int) -> Moments:
        """Exact weighted moments of the image seen from ``T_co`` (normalized coordinates)."""
        return Moments(self.view_moments(plane_homography(T_co), order), "region")
