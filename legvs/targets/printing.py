"""Dense targets drawn as a texture on the white plate (MuJoCo), and their rasterization.

A target printed on paper is a texture: MuJoCo samples textures with trilinear mipmapping,
so the rendered edges are area-filtered and move continuously under sub-pixel motion, where
geometry (meshes) is point-sampled and its moments move in steps (``reports/dense-targets.md``).

:func:`rasterize` turns any dense target (multi-polygon, parametric curve, printed image)
into a darkness image (1 = black ink, 0 = white) on a metric grid, anti-aliased by its exact
scanline coverage; :func:`add_textured_plate` puts it on a plate with the MjSpec API.
The plate and the texture share one material whose light is almost all *emission*
(:data:`EMISSION`): the rendered grey level is then ``G (1 - darkness)`` with a gain ``G``
of 240.0 grey levels (no clipping) uniform to about 1e-4 over the plate whatever the lights,
which is what grey-level weights need (:mod:`legvs.vision.dense`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from legvs.core.mj import mujoco
from legvs.errors import InputError, expect
from legvs.moments.curves import ClosedCurve
from legvs.moments.multipolygon import MultiPolygon, signed_area
from legvs.moments.raster import RasterTarget

#: Emission of the plate material and its colour scale: the rendered grey is
#: ``255 RGB (EMISSION + lights) (1 - darkness)``. The scene's lights add about 1
#: (headlight ambient 0.5 + diffuse 0.4, key light), so the plate's white renders at
#: 240.0 +- 0.03 grey levels (no clipping, and a white level that is an integer, so the
#: rounded plate white is the true gain), and the lights' variations over the plate (the
#: key spotlight's cone edge: 0.4) change the gain by 1e-4 at most.
EMISSION = 4000.0
#: Grey level of the printed plate's white in rendered frames (the plate's material renders
#: it so) and in the frames :mod:`legvs.sim.frame_noise` models.
PLATE_WHITE = 240.0

RGB = PLATE_WHITE / 255.0 / (EMISSION + 1.0)

DenseShape = MultiPolygon | ClosedCurve | RasterTarget


@dataclass(frozen=True)
class PlateTexture:
    """A darkness image laid on the plane ``z_o = 0``.

    Attributes:
        darkness: ``(H, W)`` in ``[0, 1]`` (row ``r`` along ``+Y``, column ``c`` along ``+X``).
        lo: ``(X, Y)`` of the texture's corner at texel ``(0, 0)``'s outer corner [m].
        size: ``(width, height)`` covered [m].
    """

    darkness: np.ndarray
    lo: np.ndarray
    size: np.ndarray


def coverage(
    start: np.ndarray, end: np.ndarray, lo: np.ndarray, texel: float, shape: tuple[int, int], k: int
) -> np.ndarray:
    """Fraction of each texel covered by the region bounded by directed edges.

    Scanline coverage, exact along ``X`` and sampled at ``k`` row centres per texel along
    ``Y`` (midpoint rule, unbiased). With the region on the left of every edge, the
    indicator along a row steps by ``+1`` where an edge going ``-Y`` crosses it and by
    ``-1`` for ``+Y``; texel ``c`` then holds ``sum_crossings d * clamp(c + 1 - x, 0, 1)``,
    which is the running sum of ``(1 - f) d`` at ``floor(x)`` and ``f d`` at
    ``floor(x) + 1`` (``f`` the fractional part of ``x``).

    Args:
        start, end: ``(E, 2)`` edges [m], region on their left (positive area).
        lo: ``(X, Y)`` of the grid's corner [m].
        texel: Texel side [m].
        shape: ``(H, W)`` texels.
        k: Sample rows per texel.
    """
    H, W = shape
    a = (np.asarray(start) - lo) / texel * [1.0, k]
    b = (np.asarray(end) - lo) / texel * [1.0, k]
    pts = np.r_[a, b]
    if pts.min() < 0 or pts[:, 0].max() > W or pts[:, 1].max() > H * k:
        raise InputError(f"texture: expected edges inside the grid of {W}x{H} texels, got some out")
    ya, yb = a[:, 1] - 0.5, b[:, 1] - 0.5  # fine row j has its centre at j + 0.5
    j0 = np.ceil(np.minimum(ya, yb)).astype(int)
    j1 = np.ceil(np.maximum(ya, yb)).astype(int)  # rows j0 .. j1 - 1 are crossed
    n = j1 - j0
    e = np.repeat(np.arange(len(a)), n)
    j = np.repeat(j0 - np.cumsum(n) + n, n) + np.arange(n.sum())
    t = (j - ya[e]) / (yb[e] - ya[e])
    x = a[e, 0] + t * (b[e, 0] - a[e, 0])
    d = np.where(yb[e] > ya[e], -1.0, 1.0) / k
    c = np.floor(x).astype(int)
    f = x - c
    rows = j // k
    D = np.bincount(rows * (W + 2) + c, d * (1 - f), H * (W + 2))
    D += np.bincount(rows * (W + 2) + c + 1, d * f, H * (W + 2))
    return np.cumsum(D.reshape(H, W + 2), axis=1)[:, :W]


def printed(darkness: np.ndarray) -> np.ndarray:
    """Darkness as the 8-bit texture holds it: ``1 - round(255 (1 - d)) / 255``."""
    return 1.0 - np.round(255.0 * (1.0 - np.clip(darkness, 0.0, 1.0))) / 255.0


def rasterize(
    shape: DenseShape,
    texel: float = 2.5e-4,
    margin: float = 0.01,
    supersample: int = 8,
    blur: float = 0.0,
) -> PlateTexture:
    """Darkness image of a dense target: each texel's exact ink coverage, as printed.

    Polygons (and curves, as 8192-gons: their chord error is far below a texel) by
    :func:`coverage` (exact along ``X``, ``supersample`` rows per texel along ``Y``). A
    :class:`RasterTarget` is its own texture: each of its texels repeated into blocks of
    at most ``texel`` (the renderer interpolates texels bilinearly: the blocks keep the
    printed image piecewise constant up to a blur of one small texel), white border.
    ``blur > 0`` prints the image convolved with a Gaussian of that standard deviation
    (a band-limited print; its exact moments are those of the blurred texture,
    :func:`exact_texture_target`). The darkness is quantized to the texture's 8 bits.

    Args:
        shape: The target.
        texel: Texel side [m] (polygons and curves; at most, for images).
        margin: White border around the target [m] (at least ``4 blur``).
        supersample: Sample rows per texel.
        blur: Standard deviation of the print's Gaussian blur [m].
    """
    import cv2

    expect(texel > 0, "texture.texel", "a texel size > 0 m", texel)
    expect(blur >= 0, "texture.blur", "a blur >= 0 m", blur)
    margin = max(margin, 4.0 * blur)
    if isinstance(shape, RasterTarget):
        rep = max(1, int(np.ceil(shape.width / shape.weights.shape[1] / texel)))
        s = shape.width / shape.weights.shape[1] / rep
        pad = int(np.ceil(margin / s))
        dark = np.pad(np.repeat(np.repeat(shape.weights, rep, axis=0), rep, axis=1), pad)
        lo = -np.array([shape.width, shape.height]) / 2 - pad * s
    else:
        if isinstance(shape, ClosedCurve):
            ring = shape.polygon(8192)
            ring = ring if signed_area(ring) > 0 else ring[::-1]
            start, end = ring, np.roll(ring, -1, axis=0)
        else:
            start, end = shape.start, shape.end
        lo, hi = start.min(0) - margin, start.max(0) + margin
        W, H = (int(np.ceil(v)) for v in (hi - lo) / texel)
        dark = coverage(start, end, lo, texel, (H, W), supersample)
        s = texel
    if blur > 0:
        dark = cv2.GaussianBlur(dark.astype(np.float64), (0, 0), blur / s)
    return PlateTexture(printed(dark), lo, np.array(dark.shape[::-1]) * s)


def exact_texture_target(tex: PlateTexture) -> RasterTarget:
    """The rasterized texture as a :class:`RasterTarget` (its own exact weighted moments),
    in the target's frame (translated by the texture's centre)."""
    r = RasterTarget.from_weights(tex.darkness, float(tex.size[0]), "texture")
    c = tex.lo + tex.size / 2
    return RasterTarget(r.weights, r.width, r.kind, r.start + c, r.end + c, r.jump)


def _quat_wxyz(R: np.ndarray) -> list[float]:
    q = pin.Quaternion(np.asarray(R, dtype=float))
    return [q.w, q.x, q.y, q.z]


def add_texture_quad(
    spec: mujoco.MjSpec, body: mujoco.MjsBody, tex: PlateTexture, plate: object = None
) -> None:
    """Print ``tex`` on ``body``: a quad mesh at ``z_o = 0`` with the texture, and the
    emissive white material (:data:`EMISSION`) given to ``plate`` too, if set, so texture
    white and plate white render alike (no seam).

    The quad's face normal is ``-z_o`` (``z_o`` points into the plate, towards the camera's
    back). Assets are named after the body.

    Args:
        spec: The scene being built.
        body: The target body.
        tex: The texture (:func:`rasterize`).
        plate: The plate geom (``mujoco.MjsGeom``) below the texture, or None.
    """
    name = body.name
    H, W = tex.darkness.shape
    grey = np.round(255.0 * (1.0 - printed(tex.darkness))).astype(np.uint8)
    t = spec.add_texture(name=f"{name}_tex", type=mujoco.mjtTexture.mjTEXTURE_2D)
    t.width, t.height, t.nchannel = W, H, 3
    t.colorspace = mujoco.mjtColorSpace.mjCOLORSPACE_LINEAR
    t.data = np.repeat(grey[:, :, None], 3, axis=2).tobytes()
    for mat_name, with_tex in ((f"{name}_ink", True), (f"{name}_plate", False)):
        mat = spec.add_material(name=mat_name)
        mat.rgba = [RGB, RGB, RGB, 1.0]
        mat.emission = EMISSION
        mat.specular = 0.0
        mat.shininess = 0.0
        mat.reflectance = 0.0
        if with_tex:
            mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = f"{name}_tex"
    x0, y0 = tex.lo
    x1, y1 = tex.lo + tex.size
    quad = [x0, y0, 0, x1, y0, 0, x1, y1, 0, x0, y1, 0]
    mesh = spec.add_mesh(name=f"{name}_quad", uservert=quad)
    # row r of the texture is along +Y; MuJoCo's texture v runs from the first row
    mesh.usertexcoord = [0, 0, 1, 0, 1, 1, 0, 1]
    mesh.userface = [0, 2, 1, 0, 3, 2]  # normal -z_o: towards the camera
    mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL
    body.add_geom(
        name=f"{name}_quad",
        type=mujoco.mjtGeom.mjGEOM_MESH,
        meshname=f"{name}_quad",
        material=f"{name}_ink",
        contype=0,
        conaffinity=0,
        mass=1e-3,
    )
    if plate is not None:
        plate.material = f"{name}_plate"


def add_textured_plate(
    spec: mujoco.MjSpec,
    tex: PlateTexture,
    T_wo: pin.SE3,
    plate_margin: float = 0.25,
    plate_thickness: float = 0.01,
    name: str = "target",
) -> None:
    """Add body ``name``: a white plate below ``z_o = 0`` and the texture on its top face
    (:func:`add_texture_quad`).

    Args:
        spec: The scene being built.
        tex: The texture (:func:`rasterize`).
        T_wo: Target frame in the world.
        plate_margin: Plate border around the texture [m].
        plate_thickness: [m].
        name: Name of the body (and prefix of its assets).
    """
    body = spec.worldbody.add_body(
        name=name, pos=T_wo.translation.tolist(), quat=_quat_wxyz(T_wo.rotation)
    )
    c = tex.lo + tex.size / 2
    half = tex.size / 2 + plate_margin
    h = plate_thickness / 2
    plate = body.add_geom(
        name=f"{name}_plate",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=[c[0], c[1], 1e-4 + h],
        size=[half[0], half[1], h],
        contype=0,
        conaffinity=0,
    )
    add_texture_quad(spec, body, tex, plate)


def textured_target(
    tex: PlateTexture, supersample: int = 1, resolution: tuple[int, int] = (640, 480)
) -> Callable[[mujoco.MjSpec, object], None]:
    """An ``add_target`` hook of :func:`legvs.sim.scene.target_scene`: the textured plate at
    the target's pose (a printed :class:`legvs.targets.dense.DenseTarget` draws itself
    instead).

    It also raises the off-screen buffer to ``supersample`` times the camera's
    ``resolution`` (``(W, H)``) for supersampled rendering.
    """

    def add(spec: mujoco.MjSpec, tm: object) -> None:
        g = spec.visual.global_
        g.offwidth = max(g.offwidth, supersample * resolution[0])
        g.offheight = max(g.offheight, supersample * resolution[1])
        add_textured_plate(spec, tex, tm.T_wo, tm.plate_margin, tm.plate_thickness)

    return add
