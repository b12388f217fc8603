"""The reference library's photometric servoing example, and the same scene in legvs.

ViSP's example ``photometricVisualServoing`` (3.5): a texture mapped onto the rectangle
0.6 x 0.43 m of the plane ``Z_o = 0`` (``vpImageSimulator``, bilinear, black beyond it), seen
by a free-flying 320x240 camera (``px = py = 870``, ``u0 = 160``, ``v0 = 120``) at 25 Hz; the
goal ``cdMo`` 1 m in front of the plane's centre, the start ``cMo`` = translation (0, 0, 1.2) m
and theta-u (15, -5, 20) deg; luminance features (``vpFeatureLuminance``, ``Z = 1``, 10-pixel
border, 7-tap derivative), ``L`` at the goal, Levenberg-Marquardt with ``mu = 0.01`` then
``1e-4`` from the 90th iteration, gain 30; it stops when the sum of squared grey-level errors
is at most 1e4.

ViSP maps the texture's pixel centres ``0 .. W - 1`` (``0 .. H - 1``) onto the rectangle's
edges, so the same texels printed by legvs (texel centres at the rectangle's edges, square
texels: ``(H - 1) / (W - 1) = 0.43 / 0.6``, e.g. 601 x 431 at 1 mm) make the same image. legvs
prints the white plate beyond a poster, ViSP black: the legvs poster is padded with black
texels. Used by ``scripts/visp_photometric/make_fixture.py``,
``scripts/visp_photometric/compare.py``, ``scripts/visp_photometric/texture_rates.py`` and
``tests/features/test_photometric_fidelity.py``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from legvs import load_scenario, prepare, replan_start, simulate, wilson_interval

WIDTH, HEIGHT = 0.6, 0.43  # the textured rectangle [m]
PX, PY, U0, V0, IMAGE_W, IMAGE_H = 870.0, 870.0, 160.0, 120.0, 320, 240
Z_STAR = 1.0  # [m]
START = ((0.0, 0.0, 1.2), (15.0, -5.0, 20.0))  # cMo: translation [m], theta-u [deg]
GAIN, RATE_HZ, DAMPING, SCHEDULE, STOP_COST = 30.0, 25.0, 0.01, ((90, 1e-4),), 1e4
#: The test texture: ``(rows, cols)`` with 1 mm square texels over the rectangle.
TEXTURE_SHAPE = (431, 601)
#: Black texels around the printed poster (the reference's background).
PAD = 150


def texture(seed: int = 2011, n: int = 400) -> np.ndarray:
    """``(431, 601)`` uint8 test texture: ``n`` plane waves of random direction and phase,
    frequencies log-uniform in [1/150, 1/3] cycles per texel, amplitude ``f^-1/2`` (a pink
    spectrum like a photograph's), normalized to mean 128 and standard deviation 40."""
    rng = np.random.default_rng(seed)
    f = np.exp(rng.uniform(np.log(1 / 150.0), np.log(1 / 3.0), n))
    th = rng.uniform(0.0, np.pi, n)
    ph = rng.uniform(0.0, 2.0 * np.pi, n)
    r, c = np.mgrid[0 : TEXTURE_SHAPE[0], 0 : TEXTURE_SHAPE[1]].astype(float)
    g = np.zeros(TEXTURE_SHAPE)
    for k in range(n):
        phase = 2.0 * np.pi * f[k] * (c * np.cos(th[k]) + r * np.sin(th[k])) + ph[k]
        g += np.cos(phase) / np.sqrt(f[k] * 150.0)
    g = (g - g.mean()) / g.std()
    return np.clip(np.rint(128.0 + 40.0 * g), 0, 255).astype(np.uint8)


def square_texels(grey: np.ndarray, factor: int = 3) -> np.ndarray:
    """Any texture as ViSP maps it (bilinear, rounded to 8 bits), resampled to square texels
    ``factor`` times finer than 1 mm: ``(430 factor + 1, 600 factor + 1)`` uint8."""
    H, W = grey.shape
    g = grey.astype(float)
    C, R = np.meshgrid(np.arange(600 * factor + 1) * (W - 1) / (600.0 * factor),
                       np.arange(430 * factor + 1) * (H - 1) / (430.0 * factor))  # fmt: skip
    ic = np.minimum(np.floor(C).astype(int), W - 2)
    ir = np.minimum(np.floor(R).astype(int), H - 2)
    fc, fr = C - ic, R - ir
    top = g[ir, ic] * (1 - fc) + g[ir, ic + 1] * fc
    bottom = g[ir + 1, ic] * (1 - fc) + g[ir + 1, ic + 1] * fc
    return np.clip(np.floor(top * (1 - fr) + bottom * fr + 0.5), 0, 255).astype(np.uint8)


def write_scene(directory: Path, grey: np.ndarray, max_iterations: int = 400) -> Path:
    """Write the legvs scenario of the example on ``grey`` (square texels over the
    rectangle, texel centres on its edges) into ``directory``; returns its path.

    The run goes on to ``max_iterations`` (no feature floor, a tolerance of 1e-12, no
    stagnation stop): the caller reads where it reached the goal from the trajectory.
    """
    import cv2

    H, W = grey.shape
    texel = WIDTH / (W - 1)
    if abs((H - 1) * texel - HEIGHT) > 1e-9:
        raise ValueError(f"texture {W}x{H}: expected (H - 1) / (W - 1) = {HEIGHT / WIDTH:.6g}")
    directory.mkdir(parents=True, exist_ok=True)
    pad = round(PAD * 1e-3 / texel)
    poster = np.zeros((H + 2 * pad, W + 2 * pad), np.uint8)
    poster[pad : pad + H, pad : pad + W] = grey
    cv2.imwrite(str(directory / "poster.png"), poster)
    (directory / "camera.yaml").write_text(
        f"image_width: {IMAGE_W}\nimage_height: {IMAGE_H}\ncamera_name: reference\n"
        f"camera_matrix: {{rows: 3, cols: 3, data: [{PX}, 0.0, {U0}, 0.0, {PY}, {V0}, 0.0, "
        "0.0, 1.0]}\ndistortion_model: plumb_bob\n"
        "distortion_coefficients: {rows: 1, cols: 5, data: [0.0, 0.0, 0.0, 0.0, 0.0]}\n"
    )
    schedule = [list(s) for s in SCHEDULE]
    (directory / "scene.yaml").write_text(
        "description: the reference library's photometric servoing example\n"
        "backend: kinematic\n"
        f"camera: {{calibration: camera.yaml, rate_hz: {RATE_HZ}}}\n"
        "target: {kind: scene, shape: image, image: poster.png, "
        f"width: {(W + 2 * pad) * texel!r}, texel_pixels: {texel * PY / Z_STAR!r}}}\n"
        f"desired: {{depth: {Z_STAR}}}\n"
        "features: {set: photometric, options: {gradient: 7tap, border: 10, stride: 1}}\n"
        f"control: {{gain: {GAIN}, interaction: desired, pseudo_inverse: levenberg-marquardt, "
        f"damping: {DAMPING}, damping_schedule: {schedule}, max_iterations: {max_iterations}, "
        "floor_factor: 0, feature_tol: 1.0e-12, stall_window: null}\n"
        "output: {plots: false}\n"
    )
    return directory / "scene.yaml"


def start_pose(t: tuple[float, ...], tu_deg: tuple[float, ...]) -> pin.SE3:
    """The camera in the target frame, ``T_oc = cMo^-1``, of a start ``cMo``."""
    return pin.SE3(pin.exp3(np.radians(tu_deg)), np.asarray(t, dtype=float)).inverse()


def pose_errors(t: np.ndarray, tu: np.ndarray) -> tuple[float, float]:
    """``(mm, deg)`` of a ``cMo`` (translation [m], theta-u [rad]) from the goal: the camera
    centre's distance to the goal's and the rotation angle."""
    p = -pin.exp3(np.asarray(tu, dtype=float)).T @ np.asarray(t, dtype=float)
    return float(np.linalg.norm(p - [0.0, 0.0, -Z_STAR]) * 1e3), float(
        np.degrees(np.linalg.norm(tu))
    )


def random_starts(n: int, seed: int, dt: float = 0.05, dtu: float = 5.0) -> np.ndarray:
    """``(n, 6)`` starts about the example's: its ``cMo`` translation +- ``dt`` [m] and
    theta-u +- ``dtu`` [deg] per axis, uniform."""
    rng = np.random.default_rng(seed)
    base = np.concatenate([START[0], START[1]])
    box = np.array([dt] * 3 + [dtu] * 3)
    return base + rng.uniform(-1.0, 1.0, (n, 6)) * box


def run_legvs(
    path: Path, start: np.ndarray, overrides: tuple[str, ...] = ()
) -> tuple[int, float, float, int]:
    """legvs on the scenario ``path`` (:func:`write_scene`, with ``--set`` ``overrides``)
    from the start ``cMo`` ``(6,)`` (translation [m], theta-u [deg]): ``(first iteration
    within 1 mm / 0.1 deg or -1, final mm, final deg, iterations)``."""
    exp = prepare(load_scenario(path, list(overrides)), str(path))
    tr = simulate(replan_start(exp, start_pose(tuple(start[:3]), tuple(start[3:]))))
    w = (tr.translation_error <= 1e-3) & (tr.rotation_error <= 0.1)
    first = int(np.argmax(w)) + 1 if w.any() else -1
    return first, float(tr.translation_error[-1] * 1e3), float(tr.rotation_error[-1]), len(tr.t)


#: The loop of ViSP's example without its display (compiled by :func:`build_visp`).
VISP_SOURCE = Path(__file__).resolve().parents[1] / "scripts" / "visp_photometric" / "visp_pvs.cpp"


def build_visp(directory: Path) -> tuple[Path, str]:
    """Compile :data:`VISP_SOURCE` against the installed ViSP into ``directory``: the
    executable's path and ViSP's version (Debian: ``libvisp-dev``, ``g++``, ``pkg-config``)."""
    import subprocess

    flags = subprocess.run(["pkg-config", "--cflags", "--libs", "visp"], check=True,
                           capture_output=True, text=True).stdout.split()  # fmt: skip
    exe = directory / "visp_pvs"
    subprocess.run(["g++", "-O2", "-o", str(exe), str(VISP_SOURCE), *flags], check=True)
    version = subprocess.run(["pkg-config", "--modversion", "visp"], check=True,
                             capture_output=True, text=True).stdout.strip()  # fmt: skip
    return exe, version


def run_visp(
    exe: Path, texture: Path, starts: np.ndarray, niter: int, stop: float, directory: Path
) -> list[tuple[np.ndarray, np.ndarray]]:
    """ViSP's runs on ``texture`` from ``starts`` (``(n, 6)``: ``cMo`` translation [m],
    theta-u [deg]), at most ``niter`` iterations, stopping at a cost ``<= stop``: per run
    ``(rows (k, 8), end (8,))``, rows ``[iteration, cost, cMo t (3) [m], theta-u (3) [rad]]``
    of the image each iteration saw, ``end`` the pose after the last step."""
    import subprocess

    lines = "".join(" ".join(f"{x:.12g}" for x in s) + "\n" for s in starts)
    (directory / "starts.txt").write_text(lines)
    out = directory / "out.txt"
    cmd = [str(exe), str(texture), str(directory / "starts.txt"), str(out), str(niter),
           f"{stop:g}"]  # fmt: skip
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    runs, rows = [], []
    for line in out.read_text().splitlines():
        f = line.split()
        if f[0] == "it":
            rows.append([float(x) for x in f[1:9]])
        elif f[0] == "end":
            runs.append((np.array(rows), np.array([float(x) for x in f[2:10]])))
            rows = []
    return runs


def first_within(rows: np.ndarray, tol_mm: float = 1.0, tol_deg: float = 0.1) -> int:
    """The iteration of ViSP's ``rows`` (:func:`run_visp`) first within ``tol_mm`` /
    ``tol_deg`` of the goal (-1: none)."""
    for r in rows:
        mm, deg = pose_errors(r[2:5], r[5:8])
        if mm <= tol_mm and deg <= tol_deg:
            return int(r[0])
    return -1


def rate(k: int, n: int) -> str:
    """``"18/20 (90 %, 95 % CI 70-97 %)"``: ``k`` of ``n`` runs with its Wilson interval."""
    lo, hi = wilson_interval(k, n)
    return f"{k}/{n} ({100 * k / n:.0f} %, 95 % CI {100 * lo:.0f}-{100 * hi:.0f} %)"
