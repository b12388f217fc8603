"""A photograph as a printed texture: exact moments by grid lines against edges.

    python scripts/photo_texture.py [--iterations 300] [--skip-arm] [--skip-runs]

A photograph's every grey-level step is a jump edge of its exact moments (about 263,000
for the 451 x 300 test photo). This study measures, on that photo (``synthetic_photo``:
deterministic, photo-like: shaded objects with soft and sharp edges, an illumination
gradient, film grain, 8-bit), what ``reports/dense-targets.md`` states:

* the cost of one exact view by edges and by grid lines (order 6, a tilted pose), on the
  photo and on crops of it (where the automatic choice switches);
* their agreement: moments, ``legendre`` features and their interaction matrix at tilted
  poses (max relative error against the largest entry, and entry by entry);
* a free-flying run of ``scenarios/texture.yaml`` with the photo as ``target.image``
  summed both ways (final pose, iterations, per-iteration cost), and the rendered arm on
  the same scenario (per-iteration cost over ``--iterations``; ``--skip-arm`` leaves it
  out). The edge-by-edge run is the slow one: the point of the line sums;
* the alternative not kept, a Gauss-Legendre rule on each texel: its error.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from legvs import (
    RasterTarget,
    TextureTarget,
    desired_pose,
    load_scenario,
    make_feature_set,
    offset_pose,
    plane_homography,
    plane_parameters,
    prepare,
    run_loop,
    teach,
)

ROOT = Path(__file__).resolve().parents[1]  # the repository


def synthetic_photo(height: int = 300, width: int = 451, seed: int = 0) -> np.ndarray:
    """A deterministic photo-like grey image ``(height, width)`` in ``[0, 1]``, 8-bit levels.

    Sixteen shaded ellipses (soft or sharp edges, random grey, a linear shading each) on an
    illuminated background, smooth clutter and film grain, so that nearly every texel
    differs from its neighbours as in a photograph.
    """
    import cv2

    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:height, 0:width].astype(float)
    g = 0.75 + 0.15 * x / width - 0.2 * y / height
    for _ in range(16):
        cx, cy = rng.uniform(0, width), rng.uniform(0, height)
        a, b = rng.uniform(0.05, 0.25, 2) * width
        th = rng.uniform(0, np.pi)
        u = ((x - cx) * np.cos(th) + (y - cy) * np.sin(th)) / a
        v = (-(x - cx) * np.sin(th) + (y - cy) * np.cos(th)) / b
        soft = rng.uniform(0.3, 8.0)  # edge width [texel]
        inside = 1.0 / (1.0 + np.exp(np.clip((np.hypot(u, v) - 1.0) * a / soft, -50, 50)))
        shade = rng.uniform(0.1, 0.8) + 0.2 * (u * rng.normal() + v * rng.normal())
        g = g * (1 - inside) + np.clip(shade, 0, 1) * inside
    clutter = cv2.GaussianBlur(rng.standard_normal((height, width)), (0, 0), 6.0)
    g += 0.6 * clutter + 0.03 * rng.standard_normal((height, width))
    return np.round(np.clip(g, 0.0, 1.0) * 255.0) / 255.0


def write_photo(folder: Path) -> Path:
    """The test photo as an 8-bit PNG in ``folder``."""
    import cv2

    path = Path(folder) / "photo.png"
    cv2.imwrite(str(path), np.round(synthetic_photo() * 255).astype(np.uint8))
    return path


def median_ms(fn, n: int) -> float:
    """Median time of ``n`` calls of ``fn`` [ms]."""
    times = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times)


def rel(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """Max error against the largest entry of ``b``, and the largest relative error of an
    entry (over the entries of ``b`` larger than 1e-6 of its largest)."""
    a, b = np.asarray(a), np.asarray(b)
    d = np.abs(a - b)
    big = np.max(np.abs(b))
    some = np.abs(b) > 1e-6 * big
    return float(np.max(d) / big), float(np.max(d[some] / np.abs(b[some])))


def exact_views() -> None:
    """Cost and agreement of the two exact paths (printed as Markdown rows)."""
    shape = RasterTarget.texture(synthetic_photo(), 0.3)
    paths = {k: dataclasses.replace(shape, method=k) for k in ("edges", "lines")}
    grid = paths["lines"].grid_lines
    h, w = shape.weights.shape
    print(f"photo {w}x{h}: {len(shape.jump)} edges, {len(grid.s)} grid vertices, "
          f"{len(grid.axis)} lines; auto sums by {shape.summed_by}")  # fmt: skip
    target = TextureTarget.of(shape)
    Ts = desired_pose(target)
    poses = [
        offset_pose(target, Ts, [0.03, -0.02, -0.1], [12, -8, 20]),
        offset_pose(target, Ts, [-0.05, 0.04, 0.05], [-25, 18, -40]),
        offset_pose(target, Ts, [0.0, 0.0, -0.2], [30, 25, 60]),
    ]
    print("| compared | max error / max entry | max entrywise |")
    print("|---|---|---|")
    for name in ("legendre", "legendre-redundant", "geometric"):
        fs = make_feature_set(name)
        n = fs.moment_order()
        fs = fs.bind(paths["edges"].moments(Ts.inverse(), n), 0.5)
        worst = {"moments": [0.0, 0.0], "features": [0.0, 0.0], "L": [0.0, 0.0]}
        for T in poses:
            T_co = T.inverse()
            abc = plane_parameters(T_co)
            m = {k: p.moments(T_co, n) for k, p in paths.items()}
            f = {k: fs.evaluate(m[k], abc) for k in paths}
            for key, (x, y) in {
                "moments": (m["lines"].m, m["edges"].m),
                "features": (f["lines"].s, f["edges"].s),
                "L": (f["lines"].L, f["edges"].L),
            }.items():
                worst[key] = [max(w, r) for w, r in zip(worst[key], rel(x, y), strict=True)]
        for key, (r_max, r_entry) in worst.items():
            print(f"| {name}: {key} (order {n}) | {r_max:.1e} | {r_entry:.1e} |")
    T_co = poses[0].inverse()
    print("| path | one view, order 6 |")
    print("|---|---|")
    for k, p in paths.items():
        p.moments(T_co, 6)  # compiled or loaded, grid lines built
        ms = median_ms(lambda p=p: p.moments(T_co, 6), 5 if k == "edges" else 30)
        print(f"| {k} | {ms:.2f} ms |")


def switch_costs() -> None:
    """Both exact paths on crops of the photo (order 6, a tilted pose): the switch's data."""
    photo = synthetic_photo()
    print("| crop | edges | by edges | by lines |")
    print("|---|---|---|---|")
    for h, w in ((16, 16), (40, 60), (64, 96), (80, 120), (150, 225)):
        shape = RasterTarget.texture(photo[:h, :w], 0.3 * w / photo.shape[1])
        Ts = desired_pose(TextureTarget.of(shape))
        T = offset_pose(TextureTarget.of(shape), Ts, [0.01, -0.01, -0.05], [12, -8, 20])
        H = plane_homography(T.inverse())
        ms = {}
        for k in ("edges", "lines"):
            p = dataclasses.replace(shape, method=k)
            p.view_moments(H, 6)  # compiled or loaded, grid lines built
            ms[k] = median_ms(lambda p=p, H=H: p.view_moments(H, 6), 20)
        print(f"| {w}x{h} | {len(shape.jump)} | {ms['edges']:.2f} ms | {ms['lines']:.3f} ms |")


def texel_quadrature(shape, H: np.ndarray, order: int, k: int) -> np.ndarray:
    """The alternative not kept: a ``k x k`` Gauss-Legendre rule on each texel of the plane,
    ``m_pq = sum_t w_t ∫∫_t x^p y^q |det H| / P_z^3 dX dY`` (numpy, for its error only)."""
    w = shape.weights
    rows, cols = w.shape
    s = shape.width / cols
    t, g = np.polynomial.legendre.leggauss(k)
    t, g = (t + 1.0) / 2.0, g / 2.0
    X = ((np.arange(cols)[:, None] + t) - cols / 2).ravel() * s
    Y = ((np.arange(rows)[:, None] + t) - rows / 2).ravel() * s
    gx, gy = np.tile(g, cols) * s, np.tile(g, rows) * s
    P = X[None, :, None] * H[:, 0] + Y[:, None, None] * H[:, 1] + H[:, 2]
    x, y, z = P[..., 0] / P[..., 2], P[..., 1] / P[..., 2], P[..., 2]
    a = np.kron(w, np.ones((k, k))) * np.outer(gy, gx) * abs(np.linalg.det(H)) / z**3
    m = np.zeros((order + 1, order + 1))
    for p in range(order + 1):
        for q in range(order + 1 - p):
            m[p, q] = np.sum(a * x**p * y**q)
    return m


def quadrature_errors() -> None:
    """The texel quadrature against the exact moments (Markdown rows)."""
    shape = RasterTarget.texture(synthetic_photo(), 0.3)
    Ts = desired_pose(TextureTarget.of(shape))
    T = offset_pose(TextureTarget.of(shape), Ts, [-0.05, 0.04, 0.05], [-25, 18, -40])
    H = plane_homography(T.inverse())
    exact = shape.view_moments(H, 6)
    print("| texel rule, order 6 | max error / max entry | max entrywise |")
    print("|---|---|---|")
    for k in (1, 2, 3):
        r_max, r_entry = rel(texel_quadrature(shape, H, 6, k), exact)
        print(f"| {k} x {k} nodes | {r_max:.1e} | {r_entry:.1e} |")


def runs(iterations: int, skip_arm: bool) -> None:
    """``texture.yaml`` with the photo: free-flying both ways, and the arm."""
    with tempfile.TemporaryDirectory() as tmp:
        image = write_photo(Path(tmp))
        base = load_scenario(ROOT / "scenarios" / "texture.yaml")
        target = dataclasses.replace(base.target, image=str(image))
        base = dataclasses.replace(base, target=target)
        arm_control = dataclasses.replace(base.control, max_iterations=iterations)
        backends = [("kinematic", m) for m in ("lines", "edges")]
        if not skip_arm:
            backends.append(("mujoco", "auto"))
        final = {}
        print("| backend | exact moments by | status | iterations | per iteration |")
        print("|---|---|---|---|---|")
        for name, method in backends:
            sc = dataclasses.replace(base, backend=name)
            if name == "mujoco":
                sc = dataclasses.replace(sc, control=arm_control)
            exp = prepare(sc, "texture.yaml")
            # the target the backend measures is exp.target itself: force the path on it
            shape = dataclasses.replace(exp.target.shape, method=method)
            object.__setattr__(exp.target, "shape", shape)
            backend = exp.plan.build(exp.features.moment_order())
            goal = teach(backend, exp.features, exp.plan.goal)
            backend.reset(exp.plan.start)
            t = time.perf_counter()
            tr = run_loop(backend, goal, exp.law, exp.config)
            dt = time.perf_counter() - t
            T = backend.T_wc
            final[(name, method)] = T
            print(f"| {name} | {method} | {tr.status} | {tr.iterations} | "
                  f"{1e3 * dt / tr.iterations:.1f} ms |")  # fmt: skip
            if hasattr(backend, "close"):
                backend.close()
        a, b = final[("kinematic", "lines")], final[("kinematic", "edges")]
        d = a.inverse() * b
        angle = np.degrees(np.linalg.norm(pin.log3(d.rotation)))
        print(f"final poses, lines vs edges: {1e3 * np.linalg.norm(d.translation):.2e} mm, "
              f"{angle:.2e} deg")  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    """``python scripts/photo_texture.py``: print every table."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--iterations", type=int, default=300, help="of the arm's run")
    ap.add_argument("--skip-arm", action="store_true")
    ap.add_argument("--skip-runs", action="store_true")
    args = ap.parse_args(argv)
    exact_views()
    switch_costs()
    quadrature_errors()
    if not args.skip_runs:
        runs(args.iterations, args.skip_arm)
    return 0
