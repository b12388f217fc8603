"""How continuously a rendered run measures its features: each feature's largest step
along the path against the median of its ten neighbouring steps, on the arm and on the
free-flying camera from the same start.

    python scripts/continuity.py [SCENARIO] [--set key=value ...]

Default: ``scenarios/curve.yaml`` with ``geometric:invariants=pxpy`` from the start of
``reports/accuracy.md`` (the arm in ``robot.mode: kinematic``, no noise).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from legvs import Trajectory, load_scenario, prepare, simulate

ROOT = Path(__file__).resolve().parents[1]  # the repository
START = [
    "features.set=geometric", 'features.options={"invariants": "pxpy"}',
    "start.translation=[-0.000137,0.012482,-0.195863]", "start.rpy_deg=[18.158,-6.133,8.887]",
]  # fmt: skip


def largest_steps(tr: Trajectory) -> list[tuple[str, float, int, float, float]]:
    """Per feature: its largest step along the run, the iteration it ends at, and its ratio
    to the median of the steps within five iterations of it (``name, step, k, ratio, median``)."""
    steps = np.abs(np.diff(tr.s, axis=0))
    out = []
    for j, name in enumerate(tr.names):
        d = steps[:, j]
        local = np.array([np.median(d[max(0, i - 5) : i + 6]) for i in range(len(d))])
        ratio = d / np.maximum(local, 1e-15)
        i = int(np.argmax(ratio))
        out.append((name, float(d[i]), i + 1, float(ratio[i]), float(local[i])))
    return out


def main(argv: list[str] | None = None) -> int:
    """``python scripts/continuity.py``: print each feature's largest step on both."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("scenario", nargs="?", default=str(ROOT / "scenarios" / "curve.yaml"))
    ap.add_argument("--set", action="append", default=[], help="scenario override")
    args = ap.parse_args(argv)
    base = (START if not args.set else []) + args.set
    base += ["noise.pixel_sigma=0", "noise.frame_sigma=0", "output.plots=false"]
    for backend, extra in (("mujoco", ["robot.mode=kinematic"]), ("kinematic", [])):
        sc = load_scenario(args.scenario, [*base, f"backend={backend}", *extra])
        tr = simulate(prepare(sc, args.scenario))
        print(f"{backend}: {tr.status}, {tr.iterations} iterations, "
              f"{tr.translation_error[-1] * 1e3:.2f} mm")  # fmt: skip
        for name, step, k, ratio, local in largest_steps(tr):
            print(f"  {name}: largest step {step:.2e} at iteration {k}, "
                  f"{ratio:.0f}x the local median {local:.2e}")  # fmt: skip
    return 0
