"""How continuously a rendered run measures its features: each feature's largest step
along the path against the median of its ten neighbouring steps, on the arm and on the
free-flying camera from the same start.

    python scripts/continuity.py [SCENARIO] [--set key=value ...]

Default: ``scenarios/curve.yaml`` with ``geometric:invariants=pxpy`` from the start of
``reports/accuracy.md`` (the arm in ``robot.mode: kinematic``, no noise).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from legvs.runs import build, execute
from legvs.scenario import spec

ROOT = Path(__file__).resolve().parents[1]
START = [
    "features.set=geometric", 'features.options={"invariants": "pxpy"}',
    "start.translation=[-0.000137,0.012482,-0.195863]", "start.rpy_deg=[18.158,-6.133,8.887]",
]  # fmt: skip


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("scenario", nargs="?", default=str(ROOT / "scenarios" / "curve.yaml"))
    ap.add_argument("--set", action="append", default=[], help="scenario override")
    args = ap.parse_args()
    base = (START if not args.set else []) + args.set
    base += ["noise.pixel_sigma=0", "noise.frame_sigma=0", "output.plots=false"]
    for backend, extra in (("mujoco", ["robot.mode=kinematic"]), ("kinematic", [])):
        sc = spec.load(args.scenario, [*base, f"backend={backend}", *extra])
        tr = execute.simulate(build.prepare(sc, args.scenario))
        print(f"{backend}: {tr.status}, {tr.iterations} iterations, "
              f"{tr.translation_error[-1] * 1e3:.2f} mm")  # fmt: skip
        steps = np.abs(np.diff(tr.s, axis=0))
        for j, name in enumerate(tr.names):
            d = steps[:, j]
            local = np.array([np.median(d[max(0, i - 5) : i + 6]) for i in range(len(d))])
            ratio = d / np.maximum(local, 1e-15)
            i = int(np.argmax(ratio))
            print(f"  {name}: largest step {d[i]:.2e} at iteration {i + 1}, "
                  f"{ratio[i]:.0f}x the local median {local[i]:.2e}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
