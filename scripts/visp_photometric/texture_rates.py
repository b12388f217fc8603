"""The reference example on any texture: ViSP's direct servoing against legvs's sets.

    apt-get install -y libvisp-dev g++ pkg-config      # ViSP 3.5.0 on Debian
    python scripts/visp_photometric/texture_rates.py --image my_texture.png
        [--starts 20] [--seed 33] [--iterations 400]
        [--sets photometric,tchebichef@8,legendre-redundant@4] [--moment-gain 8]

The texture (any grey or colour image OpenCV reads) is mapped onto the example's rectangle
0.6 x 0.43 m as ViSP maps it (``studies/visp_photometric.py``): the camera, goal and law of
ViSP's ``photometricVisualServoing``, from the example's start and ``--starts`` random
starts about it (+-5 cm, +-5 deg per axis, ``--seed``). ViSP runs its loop without its stop
for ``--iterations``; each legvs set runs from the same starts for as many: ``photometric``
as the reference runs it (the scenario ``studies.visp_photometric.write_scene`` writes), a
moment set with the classic law (``L^`` mean, damped pseudo-inverse) at the gain written
after its name (``set@gain`` [1/s]) or ``--moment-gain``, at the example's 25 Hz. Prints,
for each, how many runs were within 1 mm / 0.1 deg of the goal (at any iteration within the
budget and at its end) with the 95 % Wilson interval, and the median iteration at which they
first were.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

from legvs import rate_text
from studies import visp_photometric as ref


def moment_law(name: str, gain: float) -> tuple[str, ...]:
    """The overrides that run the example's scene with moment set ``name``."""
    return (
        f"features.set={name}", "features.options={}", "control.interaction=mean",
        "control.pseudo_inverse=damped", "control.damping=0.0", "control.damping_schedule=[]",
        f"control.gain={gain}",
    )  # fmt: skip


def line(label: str, firsts: list[int], ends: list[bool]) -> str:
    n = len(firsts)
    k = sum(f > 0 for f in firsts)
    med = f"{np.median([f for f in firsts if f > 0]):.0f}" if k else "-"
    return f"| {label} | {n} | {k}/{n}, {rate_text(k, n)} | {sum(ends)}/{n} | {med} |"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--image", required=True, help="the texture (PNG, JPEG, PGM, ...)")
    ap.add_argument("--starts", type=int, default=20)
    ap.add_argument("--seed", type=int, default=33)
    ap.add_argument("--iterations", type=int, default=400)
    ap.add_argument("--sets", default="photometric,tchebichef@8,legendre-redundant@4")
    ap.add_argument("--moment-gain", type=float, default=8.0)
    args = ap.parse_args()
    import cv2

    grey = cv2.imread(args.image, cv2.IMREAD_GRAYSCALE)
    if grey is None or min(grey.shape) < 2:
        print(f"{args.image}: expected an image OpenCV reads (at least 2 x 2), got none",
              file=sys.stderr)  # fmt: skip
        return 2
    starts = np.vstack([np.concatenate([ref.START[0], ref.START[1]]),
                        ref.random_starts(args.starts, args.seed)])  # fmt: skip
    results: dict[str, tuple[list[int], list[bool]]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        exe, version = ref.build_visp(d)
        cv2.imwrite(str(d / "texture.pgm"), grey)
        runs = ref.run_visp(exe, d / "texture.pgm", starts, args.iterations + 1, 0.0, d)
        firsts = [ref.first_within(rows) for rows, _ in runs]
        ends = [all(e <= t for e, t in zip(ref.pose_errors(end[2:5], end[5:8]), (1.0, 0.1),
                                           strict=True)) for _, end in runs]  # fmt: skip
        results[f"ViSP {version} direct servoing (its example's law)"] = (firsts, ends)
        path = ref.write_scene(d / "scene", ref.square_texels(grey), args.iterations)
        for item in filter(None, args.sets.split(",")):
            name, _, g = item.partition("@")
            gain = float(g) if g else args.moment_gain
            over = () if name == "photometric" else moment_law(name, gain)
            label = ("legvs photometric (the reference's law)" if name == "photometric"
                     else f"legvs {name} (L^ mean, gain {gain:g} at 25 Hz)")  # fmt: skip
            fs, es = [], []
            for s in starts:
                first, mm, deg, _ = ref.run_legvs(path, s, over)
                fs.append(first)
                es.append(mm <= 1.0 and deg <= 0.1)
            results[label] = (fs, es)
            print(f"{label}: done", flush=True)
    print(f"\n{args.image}: the example's start and {args.starts} random starts (seed "
          f"{args.seed}), {args.iterations} iterations\n")  # fmt: skip
    print("| run | starts | within 1 mm / 0.1 deg [95 % interval] | there at the end | "
          "median first iteration |\n|---|---|---|---|---|")  # fmt: skip
    for label, (fs, es) in results.items():
        print(line(label, fs, es))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
