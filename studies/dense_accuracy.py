"""Accuracy, continuity and cost of dense moments measured in rendered MuJoCo frames.

For a polygon (the pentagon of ``scenarios/region.yaml``), a curve (a non-convex,
non-symmetric three-lobed Fourier star), a binary image (``scenarios/images/letter.png``)
and a grey texture (``scenarios/images/blobs.png``), at 640x480, this renders the target
seen from a free camera (:class:`studies.probes.FreeCamera`: the plate, the scene's
lights and floor, no arm) and compares the measured moments with the exact ones
(:mod:`legvs`):

* methods: ``binary`` (the target as black geometry, threshold + pixel-footprint moments,
  :func:`legvs.detect_region`; polygon and curve only), ``texture-1x`` (the target as
  a texture, grey-level weights, :func:`legvs.dense_moments`), ``texture-2x``
  (the same rendered at 1280x960 and area-averaged), ``texture-*-blur`` (the print blurred
  by a Gaussian of one pixel at the goal, compared with the printed texture's exact
  moments);
* accuracy at a centre, a tilted and a near-corner pose: centroid error [px], relative
  ``m00`` error, second-order error ``max |d mu_ij| / (mu20 + mu02)``;
* continuity: the camera moved in 200 steps along the weakest twist of the legendre ``L*``
  (goal: parallel at 0.5 m) until the target's image has moved 2 px: largest error of
  ``xn, yn`` [px] and of the other legendre features;
* cost: median time per frame (render + measurement).

Prints a Markdown table (``reports/dense-targets.md``).
``--quick``: 40 continuity steps instead of 200. ``--exact``: instead, the convergence of
the curve moments (trapezoid rule against polygonization) and the cost of the exact
moments of each kind.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from legvs import (
    T_WO_DEFAULT,
    DenseConfig,
    Intrinsics,
    Moments,
    MultiPolygon,
    RasterTarget,
    RegionTarget,
    TargetModel,
    VisionConfig,
    area_downsample,
    central_moments,
    curve_sums,
    dense_moments,
    detect_region,
    ellipse,
    exact_texture_target,
    fourier_star,
    grey_levels,
    load_grey,
    make_feature_set,
    plane_homography,
    plane_parameters,
    polygon_moments,
    project_plane,
    rasterize,
    superellipse,
    textured_target,
)
from studies.probes import FreeCamera

ROOT = Path(__file__).resolve().parents[1]  # the repository
W, H, FOVY, DEPTH = 640, 480, 75.0, 0.5
INTR = Intrinsics.from_fovy(W, H, FOVY)
PENTAGON = np.array([[-0.12, 0.08], [0.1, 0.05], [0.15, -0.1], [0.0, -0.02], [-0.1, -0.12]])


def targets() -> dict[str, object]:
    """The test targets: a polygon, a curve, a binary image, a grey texture."""
    star = fourier_star(0.1, [(3, 0.22, 0.0), (2, 0.12, 0.5)], center=(0.01, 0.0))
    letter = RasterTarget.binary(load_grey(ROOT / "scenarios/images/letter.png"), 0.2)
    blobs = RasterTarget.texture(load_grey(ROOT / "scenarios/images/blobs.png"), 0.25)
    return {
        "polygon": MultiPolygon.from_rings(PENTAGON),
        "curve": star,
        "letter.png": letter,
        "texture": blobs,
    }


#: Blur of the band-limited print: one pixel at the goal depth [m].
BLUR = DEPTH / INTR.px


def probe(shape: object, method: str, texel: float = 2.5e-4) -> tuple[FreeCamera, object]:
    """The free camera for a method, and the exact model of what it sees.

    ``binary``: the shape as black geometry (curves as 384-gons: the model is that
    polygon). ``texture-*``: the shape as a texture (model: the shape). ``*-blur``: the
    print blurred by :data:`BLUR` (model: the printed texture, exactly).
    """
    if method == "binary":
        ink = shape.start if isinstance(shape, MultiPolygon) else shape.polygon(384)
        tm = TargetModel(RegionTarget(ink), T_WO_DEFAULT, plate_margin=0.6)
        exact = shape if isinstance(shape, MultiPolygon) else MultiPolygon.from_rings(ink)
        return FreeCamera(tm, W, H, FOVY, (1,)), exact
    blur = BLUR if method.endswith("blur") else 0.0
    tex = rasterize(shape, texel=max(texel, 5e-4) if blur else texel, blur=blur)
    tm = TargetModel(RegionTarget(PENTAGON), T_WO_DEFAULT, plate_margin=0.6)
    exact = exact_texture_target(tex) if blur else shape
    return FreeCamera(tm, W, H, FOVY, (1, 2), textured_target(tex, 2, (W, H))), exact


def measure(probe: FreeCamera, method: str, order: int):
    """Measured moments of the current view, and the time it took [s]."""
    t0 = time.perf_counter()
    if method == "binary":
        m = detect_region(probe.render(1), INTR, order, VisionConfig()).moments
    else:
        k = 2 if method.startswith("texture-2x") else 1
        g = area_downsample(grey_levels(probe.render(k)), k)
        margin = 8 if method.endswith("blur") else 4
        m = dense_moments(g, INTR, order, DenseConfig(supersample=k, margin_px=margin)).moments
    return m, time.perf_counter() - t0


def errors(m: np.ndarray, ref: np.ndarray) -> tuple[float, float, float]:
    """(centroid [px], relative m00, second order relative to mu20 + mu02)."""
    c, cr = m[[1, 0], [0, 1]] / m[0, 0], ref[[1, 0], [0, 1]] / ref[0, 0]
    dc = float(np.hypot((c[0] - cr[0]) * INTR.px, (c[1] - cr[1]) * INTR.py))
    mu, mur = (central_moments(Moments(x, "region")) for x in (m, ref))
    d2 = np.abs(np.array([mu[2, 0] - mur[2, 0], mu[1, 1] - mur[1, 1], mu[0, 2] - mur[0, 2]]))
    return dc, float(m[0, 0] / ref[0, 0] - 1), float(d2.max() / (mur[2, 0] + mur[0, 2]))


def centre_of(shape) -> np.ndarray:
    """The centroid ``(2,)`` [m] of a shape's plane moments."""
    m = shape.plane_moments(1).m
    return np.array([m[1, 0], m[0, 1]]) / m[0, 0]


def poses(shape) -> dict[str, pin.SE3]:
    """``T_oc`` of the centre, tilted and near-corner views."""
    c = centre_of(shape)
    centre = pin.SE3(np.eye(3), np.array([c[0], c[1], -DEPTH]))
    pivot = pin.SE3(np.eye(3), np.array([c[0], c[1], 0.0]))
    R = pin.rpy.rpyToMatrix(*np.radians([22.0, -17.0, 30.0]))
    tilted = pivot * pin.SE3(R, np.zeros(3)) * pivot.inverse() * centre
    # near the top-left corner: the target's bounding box 12 px from the image corner
    pts = sample_points(shape)
    uv = INTR.to_pixels(project_plane(centre.inverse(), pts))
    shift = (uv.min(0) - 12.0) / INTR.px * DEPTH
    corner = centre * pin.SE3(np.eye(3), np.array([shift[0], shift[1], 0.0]))
    return {"centre": centre, "tilted": tilted, "corner": corner}


def sample_points(shape) -> np.ndarray:
    """``(n, 2)`` points of the shape's plane [m]: its ink texels, or its outline."""
    if isinstance(shape, RasterTarget):
        w = shape.weights > 0
        rows, cols = np.nonzero(w)
        s = shape.width / w.shape[1]
        return np.c_[(cols - w.shape[1] / 2) * s, (rows - w.shape[0] / 2) * s]
    return shape.polygon(256) if hasattr(shape, "polygon") else shape.start


def continuity(probe: FreeCamera, method: str, shape, exact, steps: int) -> tuple[float, ...]:
    """Largest ``xn, yn`` error [px] and other-feature error along the weakest twist, and
    their largest deviations from their means along the path."""
    fs = make_feature_set("legendre")
    order = fs.moment_order() + 1
    goal = poses(shape)["centre"]
    desired = exact.moments(goal.inverse(), order)
    fs = fs.bind(desired, DEPTH)
    L = fs.evaluate(desired, plane_parameters(goal.inverse())).L
    v = np.linalg.svd(L)[2][-1]
    pts = sample_points(shape)
    uv0 = INTR.to_pixels(project_plane(goal.inverse(), pts))
    h = 1e-4
    uv1 = INTR.to_pixels(project_plane((goal * pin.exp6(v * h)).inverse(), pts))
    t_end = 2.0 / (np.abs(uv1 - uv0).max() / h)  # 2 px of image motion, to first order
    err = []
    for t in np.linspace(0.0, t_end, steps):
        T_oc = goal * pin.exp6(v * t)
        probe.place(T_oc)
        m, _ = measure(probe, method, order)
        T_co = T_oc.inverse()
        plane = plane_parameters(T_co)
        ref = exact.moments(T_co, order)
        s, s_ref = fs.evaluate(m, plane).s, fs.evaluate(ref, plane).s
        d = s - s_ref
        d[:2] *= INTR.px / s_ref[2]  # xn = an xg: in pixels
        err.append(d)
    err = np.array(err)
    jitter = err - err.mean(axis=0)  # what the controller sees as motion
    return (
        float(np.abs(err[:, :2]).max()),
        float(np.abs(err[:, 2:]).max()),
        float(np.abs(jitter[:, :2]).max()),
        float(np.abs(jitter[:, 2:]).max()),
    )


def median_us(fn, n: int = 30) -> float:
    """Median time of ``n`` calls of ``fn`` (after one call) [us]."""
    fn()
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return 1e6 * float(np.median(ts))


def exact_tables() -> None:
    """Curve convergence (trapezoid vs polygon) and the cost of exact moments."""
    T_co = pin.SE3(pin.rpy.rpyToMatrix(*np.radians([35, -25, 30])), np.array([0.03, -0.02, 0.5]))
    H = plane_homography(T_co)
    curves = [
        ellipse(0.12, 0.06, angle=0.4),
        superellipse(0.1, 0.07, 6),
        fourier_star(0.1, [(3, 0.22, 0.0), (2, 0.12, 0.5)]),
    ]
    ns = (32, 64, 128, 256, 1024)
    print(
        "| curve | "
        + " | ".join(f"N = {n}" for n in ns)
        + " | polygon N = 1024 | adaptive N | us |"
    )
    print("|---|" + "---|" * (len(ns) + 3))
    for c in curves:
        c.tol, c.nodes = 1e-14, 4096
        ref = c.moments(T_co, 6).m
        scale = np.abs(ref).max()
        errs = []
        for n in ns:
            m = curve_sums(*c.samples(n), H, 6)[0]
            errs.append(np.abs(m * np.sign(m[0, 0]) - ref).max() / scale)
        xy = project_plane(T_co, c.polygon(1024))
        poly = polygon_moments(xy, 6).m
        c.tol, c.nodes = 1e-10, 64
        us = median_us(lambda c=c: c.moments(T_co, 6))
        cells = " | ".join(f"{e:.1e}" for e in [*errs, np.abs(poly - ref).max() / scale])
        print(f"| {c.name} | {cells} | {c.nodes} | {us:.0f} |")
    print("\n| target | edges | us per call (order 7) |\n|---|---|---|")
    kinds = {
        "pentagon": MultiPolygon.from_rings(PENTAGON),
        "letter.png binary 0.2 m": RasterTarget.binary(
            load_grey(ROOT / "scenarios/images/letter.png"), 0.2
        ),
        "blobs.png texture 0.25 m": RasterTarget.texture(
            load_grey(ROOT / "scenarios/images/blobs.png"), 0.25
        ),
    }
    for name, k in kinds.items():
        edges = len(k.jump) if isinstance(k, RasterTarget) else len(k.start)
        print(f"| {name} | {edges} | {median_us(lambda k=k: k.moments(T_co, 7)):.0f} |")


def main(argv: list[str] | None = None) -> int:
    """``python scripts/dense_accuracy.py``: print the table."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="40 continuity steps instead of 200")
    ap.add_argument("--exact", action="store_true", help="exact-moment convergence and cost")
    ap.add_argument("--targets", help="comma-separated subset of: " + ", ".join(targets()))
    ap.add_argument("--methods", help="comma-separated subset of the methods (texture-2x, ...)")
    ap.add_argument(
        "--texel",
        type=float,
        default=2.5e-4,
        help="texel of the printed textures [m] (scenario key target.texel; images: at most)",
    )
    args = ap.parse_args(argv)
    if args.exact:
        exact_tables()
        return 0
    steps = 40 if args.quick else 200
    rows = []
    chosen = targets()
    if args.targets:
        chosen = {k: chosen[k] for k in args.targets.split(",")}
    for name, shape in chosen.items():
        methods = [] if isinstance(shape, RasterTarget) else ["binary"]
        methods += ["texture-1x", "texture-2x", "texture-1x-blur", "texture-2x-blur"]
        if args.methods:
            methods = [m for m in methods if m in args.methods.split(",")]
        for method in methods:
            cam, exact = probe(shape, method, args.texel)
            worst = [0.0, 0.0, 0.0]
            costs = []
            for T_oc in poses(shape).values():
                cam.place(T_oc)
                for _ in range(5):
                    m, dt = measure(cam, method, 4)
                    costs.append(dt)
                e = errors(m.m, exact.moments(T_oc.inverse(), 4).m)
                worst = [max(a, abs(b)) for a, b in zip(worst, e, strict=True)]
            cont = continuity(cam, method, shape, exact, steps)
            cam.close()
            rows.append((name, method, *worst, *cont, 1e3 * float(np.median(costs))))
            print(f"  {name} {method} done", flush=True)
    print()
    print(
        "| target | method | centroid [px] | m00 | 2nd order | xn, yn [px] | others |"
        " xn, yn jitter [px] | others jitter | ms / frame |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, method, c, a, s2, exy, eo, jxy, jo, ms in rows:
        print(
            f"| {name} | {method} | {c:.4f} | {100 * a:.4f} % | {100 * s2:.4f} % | {exy:.4f} "
            f"| {eo:.1e} | {jxy:.4f} | {jo:.1e} | {ms:.1f} |"
        )
    print(
        "\nWorst over the centre, tilted and near-corner poses. Targets: centroid"
        " <= 0.02 px, m00 <= 0.05 %, second order <= 0.1 %, xn/yn <= 0.01 px, others <= 3e-5."
        "\nAlong the weakest twist: largest error to the exact features, and largest deviation"
        " of that error from its mean over the path (jitter)."
    )
    return 0
