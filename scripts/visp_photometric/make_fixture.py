"""Rebuild ``tests/data/visp_photometric.json`` (and its texture): the reference C++ library's
photometric visual servoing example, iteration by iteration.

    apt-get install -y libvisp-dev visp-images-data g++ pkg-config   # ViSP 3.5.0 on Debian
    python scripts/visp_photometric/make_fixture.py [--starts 20] [--seed 33]

Compiles ``visp_pvs.cpp`` (the loop of ViSP's example ``photometricVisualServoing``, without
its display: ``studies/visp_photometric.py`` states what it does) and runs it

1. on the test texture (``studies.visp_photometric.texture()``, drawn here and written to
   ``tests/data/visp_photometric_texture.png``) from the example's start, as the example
   stops (sum of squared grey-level errors <= 1e4);
2. on ``Klimt/Klimt.pgm`` of ``visp-images-data``, the example itself, from its start;
3. on Klimt from ``--starts`` random starts about the example's
   (``studies.visp_photometric.random_starts``: +-5 cm, +-5 deg per axis), as the example
   stops and, again, for 400 iterations without the stop (where it first is within 1 mm /
   0.1 deg of the goal).

Klimt.pgm is distributed under the GPL-2 (``/usr/share/doc/visp-images-data/copyright``) and
legvs under the BSD-3-Clause licence, so neither the poster nor anything drawn from its
pixels is stored: only ViSP's poses and errors. Rows are ``[iteration, sum of squared
errors, cMo translation (3) [m], cMo theta-u (3) [rad]]`` of the image each iteration saw,
``end`` the pose after the last step; ``runs`` rows are ``[start (6: m, deg), iterations,
final mm, final deg, first iteration within 1 mm / 0.1 deg without the stop (-1: none),
mm and deg after 400 iterations]``.
``tests/features/test_photometric_fidelity.py`` checks legvs against it.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np

from studies import visp_photometric as ref

HERE = Path(__file__).resolve().parent

DATA = HERE.parents[1] / "tests" / "data"
KLIMT = Path("/usr/share/visp-images-data/ViSP-images/Klimt/Klimt.pgm")
TOL_MM, TOL_DEG = 1.0, 0.1


def g(v: float) -> float:
    return float(f"{v:.7g}")


def run(exe: Path, texture: Path, starts: np.ndarray, niter: int, stop: float, d: Path) -> list:
    """ViSP's runs from ``starts``: per run ``(rows (n, 8), end (8,))``."""
    return ref.run_visp(exe, texture, starts, niter, stop, d)


def errors(row: np.ndarray) -> tuple[float, float]:
    return ref.pose_errors(row[2:5], row[5:8])


def compact(rows: np.ndarray) -> list[list[float]]:
    return [[int(r[0])] + [g(x) for x in r[1:]] for r in rows]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--starts", type=int, default=20)
    ap.add_argument("--seed", type=int, default=33)
    args = ap.parse_args()
    import cv2

    tex = ref.texture()
    DATA.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(DATA / "visp_photometric_texture.png"), tex)
    start = np.concatenate([ref.START[0], ref.START[1]])[None]
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        exe, version = ref.build_visp(d)
        cv2.imwrite(str(d / "texture.pgm"), tex)
        ((rows, end),) = run(exe, d / "texture.pgm", start, 400, ref.STOP_COST, d)
        out: dict[str, object] = {
            "visp_version": version,
            "texture": {"image": "visp_photometric_texture.png", "rows": compact(rows),
                        "end": [g(x) for x in end]},
        }  # fmt: skip
        print(f"texture: {len(rows)} iterations, end {errors(end)}")
        if KLIMT.exists():
            ((rows, end),) = run(exe, KLIMT, start, 400, ref.STOP_COST, d)
            print(f"Klimt: {len(rows)} iterations, end {errors(end)}")
            starts = ref.random_starts(args.starts, args.seed)
            native = run(exe, KLIMT, starts, 400, ref.STOP_COST, d)
            free = run(exe, KLIMT, starts, 400, 0.0, d)
            table = []
            for s, (nr, ne), (fr, fe) in zip(starts, native, free, strict=True):
                within = [i for i, r in enumerate(fr) if all(
                    e <= t for e, t in zip(errors(r), (TOL_MM, TOL_DEG), strict=True))]  # fmt: skip
                first = int(fr[within[0], 0]) if within else -1
                table.append([g(x) for x in s] + [len(nr), *map(g, errors(ne)),
                             first, *map(g, errors(fe))])  # fmt: skip
            out["klimt"] = {
                "rows": compact(rows), "end": [g(x) for x in end],
                "random": {"seed": args.seed, "translation": 0.05, "theta_u_deg": 5.0,
                           "runs": table},
            }  # fmt: skip
            ok = sum(r[9] >= 0 for r in table)
            print(f"Klimt random starts: within {TOL_MM} mm / {TOL_DEG} deg in <= 400: "
                  f"{ok}/{len(table)}")  # fmt: skip
        else:
            print(f"{KLIMT} not found (apt-get install visp-images-data): Klimt left out")
    (DATA / "visp_photometric.json").write_text(json.dumps(out, separators=(",", ":")))
    print(f"wrote {DATA / 'visp_photometric.json'}")


if __name__ == "__main__":
    main()
