"""Regenerate reports/core-results.md: L* at the desired pose and the convergence table.

    python scripts/core_report.py [--runs 100] [--out reports/core-results.md]

Every number in the output is computed here: L* (with rank and condition number) of each
feature set at the paper's desired pose (parallel, Z* = 0.5 m, target centred) for both
targets, and the free-flying convergence of each (set, target) pair from the ER1-like start,
the ER2-like start and N random starts within the ER2 bounds.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from legvs import (
    DEFAULT_INTRINSICS,
    TARGETS,
    FeatureValue,
    LegvsError,
    PointsTarget,
    RunConfig,
    ServoLaw,
    conditioning,
    desired_pose,
    desired_state,
    make_feature_set,
    offset_pose,
    simulate_kinematic,
)
from studies.stats import count_with_interval

SETS = ["legendre", "geometric", "legendre-paper"]
TOL_T, TOL_R = 5e-4, 0.05


def fmt_matrix(L: np.ndarray) -> str:
    """A matrix as indented rows of fixed-width numbers."""
    return "\n".join("    " + " ".join(f"{v:9.4f}" for v in row) for row in L)


def lstar_section() -> list[str]:
    """``L*`` of each set at the desired pose of each target, with rank and conditioning."""
    out = [
        "## L* at the desired pose",
        "",
        "Parallel, Z* = 0.5 m, target centred; discrete (point) moments. Columns: "
        "vx vy vz wx wy wz.",
        "",
    ]
    for tname, pts in TARGETS.items():
        for name in SETS:
            try:
                goal = desired_state(make_feature_set(name), PointsTarget(pts), DEFAULT_INTRINSICS)
            except LegvsError as exc:
                out += [f"### {name}, {tname}", "", f"undefined: {exc}", ""]
                continue
            sv = np.linalg.svd(goal.L_star, compute_uv=False)
            rank = int(np.sum(sv > 1e-8 * sv[0]))
            cond = sv[0] / sv[-1] if sv[-1] > 0 else np.inf
            note = conditioning(
                FeatureValue(
                    goal.features.names(), goal.s_star, goal.L_star, goal.features.angles()
                )
            )
            out += [
                f"### {name}, {tname}",
                "",
                f"features {list(goal.features.names())}, rank {rank}, condition number {cond:.3g}",
                "",
                "```",
                fmt_matrix(goal.L_star),
                "```",
                "",
            ]
            if note:
                out += [f"warning: {note}", ""]
    return out


def random_starts(n: int, seed: int = 0) -> list[tuple[np.ndarray, np.ndarray]]:
    """``n`` starts: translation [m] in [-0.1, 0.1]^2 x [-0.3, 0], rotation [deg] within
    +-(15, 10, 30)."""
    rng = np.random.default_rng(seed)
    return [
        (
            rng.uniform([-0.1, -0.1, -0.3], [0.1, 0.1, 0.0]),
            rng.uniform(-1, 1, 3) * [15.0, 10.0, 30.0],
        )
        for _ in range(n)
    ]


def convergence_section(n_random: int) -> list[str]:
    """The free-flying convergence table from ER1, ER2 and ``n_random`` random starts."""
    out = [
        "## Free-flying convergence",
        "",
        f"Gain 0.5, L^ = mean of current and desired, dt = 0.05 s, at most 1500 iterations; "
        f"success = converged with translation error < {TOL_T * 1e3:.1f} mm and rotation "
        f"error < {TOL_R} deg. ER1: pure translation from 1.0 m to 0.5 m. ER2: "
        f"translation (0.1, -0.1, -0.3) m and rotation (15, -10, 30) deg about the target "
        f"centre. Random: {n_random} starts, translation in [-0.1, 0.1]^2 x [-0.3, 0] m, "
        f"rotation within +-(15, 10, 30) deg (seed 0).",
        "",
        "| set | target | ER1 | ER2 | random | failures (status: count) |",
        "|---|---|---|---|---|---|",
    ]
    starts = random_starts(n_random)
    for name in SETS:
        for tname, pts in TARGETS.items():
            tg = PointsTarget(pts)
            Ts = desired_pose(tg, 0.5)
            cells, failures = [], {}
            named = [
                ("ER1", [([0, 0, -0.5], [0, 0, 0])]),
                ("ER2", [([0.1, -0.1, -0.3], [15, -10, 30])]),
                ("random", starts),
            ]
            for label, group in named:
                ok = 0
                for t, r in group:
                    try:
                        with warnings.catch_warnings():
                            warnings.simplefilter("ignore")
                            tr = simulate_kinematic(
                                make_feature_set(name),
                                tg,
                                offset_pose(tg, Ts, t, r),
                                ServoLaw(gain=0.5),
                                RunConfig(dt=0.05, max_iterations=1500),
                            )
                        good = (
                            tr.converged
                            and tr.translation_error[-1] < TOL_T
                            and tr.rotation_error[-1] < TOL_R
                        )
                        why = tr.status if not tr.converged else "wrong pose (s = s*)"
                    except LegvsError as exc:
                        good, why = False, f"undefined: {str(exc)[:60]}"
                    ok += good
                    if not good:
                        failures[why] = failures.get(why, 0) + 1
                # the single ER1 / ER2 starts stay k/n; the random starts carry the interval
                n = len(group)
                cells.append(count_with_interval(ok, n) if label == "random" else f"{ok}/{n}")
            fail = ", ".join(f"{k}: {v}" for k, v in failures.items()) or "-"
            out.append(f"| {name} | {tname} | {' | '.join(cells)} | {fail} |")
            print(out[-1], flush=True)
    return [*out, ""]


def main(argv: list[str] | None = None) -> int:
    """``python scripts/core_report.py``: write the report."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--out", default="reports/core-results.md")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    lines = [
        "# Core results (generated)",
        "",
        "Written by `python scripts/core_report.py`; do not edit by hand.",
        "",
    ]
    lines += lstar_section()
    lines += convergence_section(args.runs)
    lines += [f"Generated in {time.perf_counter() - t0:.0f} s."]
    with open(args.out, "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"wrote {args.out}")
    return 0
