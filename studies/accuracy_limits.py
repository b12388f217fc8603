"""The accuracy limit of each shipped scenario: what the measurement floor and the weakest
direction of L* allow, against what the run reaches.

    python scripts/accuracy_limits.py [--out DIR] [--scenarios er1,er2,...]

Near the goal the feature error is linear in the pose error, e = L* xi (xi the camera's
twist from the goal, in [m] and [rad]), so a run that stops with |e| at the feature floor
f (what the frames measure, ``feature_floor``) can be anywhere within |xi| <= f / s_min,
s_min the smallest singular value of L*: the pose error is worst along L*'s weakest right
singular vector u_min, whose translation and rotation parts give the limits

    translation <= f / s_min * |u_min[:3]|   [m],   rotation <= f / s_min * |u_min[3:]|   [rad].

The loop stops once |e| has stayed below floor_factor x f long enough for the exponential
decrease to bring it to about f (docs/statuses.md), so the final error is expected at or
below these limits, and far below them along the other directions. Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]  # the repository
SCENARIOS = ("er1", "er2", "er2_panda", "region", "region_hole", "curve", "image_region", "texture")


def limits(L_star: np.ndarray, floor: float) -> tuple[float, float, float]:
    """``(s_min, translation [m], rotation [rad])``: the smallest singular value of
    ``L_star`` ``(k, 6)`` and the pose error a feature error of norm ``floor`` allows along
    its weakest right singular vector (module docstring)."""
    _, sv, Vt = np.linalg.svd(L_star)
    u = Vt[-1]
    reach = floor / sv[-1]
    t, r = reach * np.linalg.norm(u[:3]), reach * np.linalg.norm(u[3:])
    return float(sv[-1]), float(t), float(r)


def main(argv: list[str] | None = None) -> int:
    """``python scripts/accuracy_limits.py``: run each scenario, print the table."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", default="runs/accuracy-limits")
    ap.add_argument("--scenarios", default=",".join(SCENARIOS))
    args = ap.parse_args(argv)
    rows = [
        "| scenario | feature floor | s_min(L*) | limit translation [mm] | limit rotation [deg] "
        "| reached translation [mm] | reached rotation [deg] | status |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name in args.scenarios.split(","):
        out = Path(args.out) / name
        cmd = [sys.executable, "-m", "legvs", "run", str(ROOT / "scenarios" / f"{name}.yaml")]
        subprocess.run([*cmd, "--out", str(out), "--set", "output.plots=false"], check=False,
                       capture_output=True)  # fmt: skip
        summary = json.loads((out / "summary.json").read_text())
        f = summary["feature_floor"] or float("nan")
        s_min, t, r = limits(np.load(out / "trajectory.npz")["L_star"], f)
        rows.append(
            f"| {name} | {f:.2g} | {s_min:.3g} | {1e3 * t:.3g} | {math.degrees(r):.3g} | "
            f"{1e3 * summary['final_translation_error_m']:.3g} | "
            f"{summary['final_rotation_error_deg']:.3g} | {summary['status']} |"
        )
    print("\n".join(rows))
    return 0
