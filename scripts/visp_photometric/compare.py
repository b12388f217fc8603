"""legvs's ``photometric`` on the reference example's own poster (Klimt), against ViSP's runs.

    apt-get install -y visp-images-data        # Klimt/Klimt.pgm (GPL-2: never stored here)
    python scripts/visp_photometric/compare.py [--starts 20] [--max-iterations 400]

Prints, from the example's start and from the random starts that
``make_fixture.py`` recorded ViSP from (``tests/data/visp_photometric.json``, ``klimt``):
the iteration at which each run is first within 1 mm / 0.1 deg of the goal, its errors after
the budget, and the rates with their 95 % Wilson intervals. legvs reads Klimt as ViSP maps
it, resampled to square texels 3 times finer (``studies.visp_photometric.square_texels``),
so its bilinear reads match ViSP's to the rounding of the finer texels.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from studies import visp_photometric as ref

HERE = Path(__file__).resolve().parent
DATA = HERE.parents[1] / "tests" / "data"
KLIMT = Path("/usr/share/visp-images-data/ViSP-images/Klimt/Klimt.pgm")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--starts", type=int, default=20)
    ap.add_argument("--max-iterations", type=int, default=400)
    args = ap.parse_args()
    import cv2

    if not KLIMT.exists():
        sys.exit(f"{KLIMT} not found: apt-get install visp-images-data")
    fixture = json.loads((DATA / "visp_photometric.json").read_text())["klimt"]
    grey = ref.square_texels(cv2.imread(str(KLIMT), cv2.IMREAD_GRAYSCALE))
    with tempfile.TemporaryDirectory() as tmp:
        path = ref.write_scene(Path(tmp), grey, args.max_iterations)
        visp_rows = np.array(fixture["rows"])
        mm, deg = ref.pose_errors(np.array(fixture["end"][2:5]), np.array(fixture["end"][5:8]))
        first, fmm, fdeg, _ = ref.run_legvs(path, np.concatenate([ref.START[0], ref.START[1]]))
        print(f"example start: ViSP stops after {len(visp_rows)} iterations at {mm:.3f} mm / "
              f"{deg:.4f} deg; legvs within 1 mm / 0.1 deg at iteration {first}, after "
              f"{args.max_iterations}: {fmm:.4f} mm / {fdeg:.5f} deg")  # fmt: skip
        runs = fixture["random"]["runs"][: args.starts]
        ok_v = ok_l = ok_native = 0
        for i, r in enumerate(runs):
            start = np.array(r[:6])
            first, fmm, fdeg, _ = ref.run_legvs(path, start)
            ok_l += first > 0
            ok_v += r[9] > 0
            ok_native += r[7] <= 1.0 and r[8] <= 0.1
            print(f"start {i:2d}: ViSP first within {r[9]:4d} (stops {r[6]} its at {r[7]:.3g} "
                  f"mm); legvs first within {first:4d}, final {fmm:.3g} mm / {fdeg:.3g} deg",
                  flush=True)  # fmt: skip
        n = len(runs)
        print(
            f"within 1 mm / 0.1 deg in <= {args.max_iterations} iterations: "
            f"ViSP {ref.rate(ok_v, n)}"
            f" (ending so at its own stop: {ref.rate(ok_native, n)}), legvs {ref.rate(ok_l, n)}"
        )


if __name__ == "__main__":
    main()
