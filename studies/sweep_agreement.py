"""Do the two simulators agree? The arm and the free-flying camera from the same starts.

    python scripts/agreement.py SCENARIO... [--runs 20] [--seeds 11,5,777] [--workers 2]
                                [--out DIR]

For each scenario and seed, ``legvs sweep SCENARIO --runs N --seed S --noise 0 --features SETS`` on
the rendered arm in ``robot.mode: kinematic`` (joint positions integrated exactly), then the
same sweep on the free-flying camera (``backend: kinematic``, exact moments) from the arm's
starts (``--starts`` its ``sweep.csv``: a start the arm redrew because its first frame
missed the target is the one both run). Prints, per set, how many starts end with the same
status (pooled over the seeds), each simulator's convergence rate with its 95 % Wilson
interval, per seed and pooled, and the starts that differ as ``seed/run`` (Markdown, the
table of ``reports/accuracy.md``).
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
from pathlib import Path

from legvs import rate_text
from studies.stats import converged_percent

ROOT = Path(__file__).resolve().parents[1]  # the repository
SETS = "legendre,geometric:invariants=pxpy"


def sweep(
    scenario: Path, backend: str, seed: int, args: argparse.Namespace, starts: Path | None = None
) -> dict[str, list[dict]]:
    """Rows of one ``legvs sweep`` by feature set, in run order."""
    folder = args.out / f"{scenario.stem}-{backend}-{seed}"
    override = "robot.mode=kinematic" if backend == "arm" else "backend=kinematic"
    cmd = [sys.executable, "-m", "legvs", "sweep", str(scenario), "--runs", str(args.runs)]
    cmd += [] if starts is None else ["--starts", str(starts)]
    cmd += ["--seed", str(seed), "--noise", "0", "--features", args.features]
    cmd += ["--workers", str(args.workers), "--set", override, "--out", str(folder)]
    res = subprocess.run(cmd, capture_output=True, text=True)  # resumes its own folder
    if res.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)}: exit {res.returncode}\n{res.stderr[-3000:]}")
    rows: dict[str, list[dict]] = {}
    wanted = args.features.split(",")
    with (folder / "sweep.csv").open() as f:
        for row in csv.DictReader(f):  # this request's cells only (a folder may hold more)
            if int(row["run"]) < args.runs and row["features"] in wanted:
                rows.setdefault(row["features"], []).append(row)
    for runs in rows.values():
        runs.sort(key=lambda r: int(r["run"]))
    return rows


def rate(runs: list[dict]) -> str:
    """The share of ``runs`` that converged, with its 95 % Wilson interval."""
    return rate_text(sum(r["status"] == "converged" for r in runs), len(runs))


def agreement_row(
    scenario: str, features: str, runs: list[tuple[int, dict, dict]], seeds: list[int]
) -> str:
    """One row of the table from the pairs ``(seed, arm row, free-flying row)`` of one set."""
    differ = [(s, a["run"], a["status"], f["status"]) for s, a, f in runs
              if a["status"] != f["status"]]  # fmt: skip
    shown = "; ".join(f"{s}/{n}: {x}, {y}" for s, n, x, y in differ) or "none"
    per = [[(a, f) for s, a, f in runs if s == seed] for seed in seeds]
    arm_seeds = ", ".join(converged_percent([a for a, _ in p]) for p in per)
    free_seeds = ", ".join(converged_percent([f for _, f in p]) for p in per)
    return (
        f"| {scenario} | `{features}` | {len(runs) - len(differ)} / {len(runs)} "
        f"| {rate([a for _, a, _ in runs])} | {rate([f for _, _, f in runs])} "
        f"| {arm_seeds} | {free_seeds} | {shown} |"
    )


def main(argv: list[str] | None = None) -> int:
    """``python scripts/agreement.py``: print the agreement table."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("scenarios", nargs="+", type=Path)
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--seeds", default="11,5,777", help="comma-separated sweep seeds")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--features", default=SETS)
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "agreement")
    args = ap.parse_args(argv)
    seeds = [int(s) for s in args.seeds.split(",")]
    print(
        "| scenario | features | same status | arm converged | free-flying converged | "
        "arm per seed | free-flying per seed | differing starts seed/run (arm, free-flying) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for scenario in args.scenarios:
        pairs: dict[str, list[tuple[int, dict, dict]]] = {}
        for seed in seeds:
            arm = sweep(scenario, "arm", seed, args)
            starts = args.out / f"{scenario.stem}-arm-{seed}" / "sweep.csv"
            free = sweep(scenario, "free", seed, args, starts)
            for features, a_runs in arm.items():
                for a, f in zip(a_runs, free[features], strict=True):
                    if _start(a) != _start(f):  # --starts gives the arm's
                        raise SystemExit(f"{scenario}: the two sweeps ran different starts")
                    pairs.setdefault(features, []).append((seed, a, f))
        for features, runs in pairs.items():
            print(agreement_row(scenario.stem, features, runs, seeds), flush=True)
    return 0


def _start(row: dict) -> tuple[str, ...]:
    """A row's start pose, as written."""
    return tuple(row[k] for k in ("tx_m", "ty_m", "tz_m", "roll_deg", "pitch_deg", "yaw_deg"))
