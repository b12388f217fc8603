"""Do the two simulators agree? The arm and the free-flying camera from the same starts.

    python scripts/agreement.py SCENARIO... [--runs 20] [--seed 11] [--workers 2] [--out DIR]

For each scenario, ``legvs sweep SCENARIO --runs N --seed S --noise 0 --features SETS`` on
the rendered arm in ``robot.mode: kinematic`` (joint positions integrated exactly), then the
same sweep on the free-flying camera (``backend: kinematic``, exact moments) from the arm's
starts (``--starts`` its ``sweep.csv``: a start the arm redrew because its first frame
missed the target is the one both run). Prints, per set, how many starts end with the same
status, each simulator's convergence rate with its 95 % Wilson interval, and the starts that
differ (Markdown, the table of ``reports/accuracy.md``).
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
from pathlib import Path

from legvs.core.stats import wilson_interval

ROOT = Path(__file__).resolve().parents[1]
SETS = "legendre,geometric:invariants=pxpy"


def sweep(
    scenario: Path, backend: str, args: argparse.Namespace, starts: Path | None = None
) -> dict[str, list[dict]]:
    """Rows of one ``legvs sweep`` by feature set, in run order."""
    folder = args.out / f"{scenario.stem}-{backend}"
    override = "robot.mode=kinematic" if backend == "arm" else "backend=kinematic"
    cmd = [sys.executable, "-m", "legvs", "sweep", str(scenario), "--runs", str(args.runs)]
    cmd += [] if starts is None else ["--starts", str(starts)]
    cmd += ["--seed", str(args.seed), "--noise", "0", "--features", args.features]
    cmd += ["--workers", str(args.workers), "--set", override, "--out", str(folder)]
    subprocess.run(cmd, check=True, capture_output=True)  # the sweep resumes its own folder
    rows: dict[str, list[dict]] = {}
    with (folder / "sweep.csv").open() as f:
        for row in csv.DictReader(f):
            rows.setdefault(row["features"], []).append(row)
    for runs in rows.values():
        runs.sort(key=lambda r: int(r["run"]))
    return rows


def rate(runs: list[dict]) -> str:
    k = sum(r["status"] == "converged" for r in runs)
    lo, hi = wilson_interval(k, len(runs))
    return f"{100 * k / len(runs):.0f} % [{100 * lo:.0f}-{100 * hi:.0f}]"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("scenarios", nargs="+", type=Path)
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--features", default=SETS)
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "agreement")
    args = ap.parse_args()
    print(
        "| scenario | features | same status | arm converged | free-flying converged | "
        "differing runs (arm, free-flying) |"
    )
    print("|---|---|---|---|---|---|")
    for scenario in args.scenarios:
        arm = sweep(scenario, "arm", args)
        free = sweep(scenario, "free", args, args.out / f"{scenario.stem}-arm" / "sweep.csv")
        for features, a_runs in arm.items():
            pairs = list(zip(a_runs, free[features], strict=True))
            if any(_start(a) != _start(f) for a, f in pairs):  # --starts gives the arm's
                raise SystemExit(f"{scenario}: the two sweeps ran different starts")
            differ = [
                (a["run"], a["status"], f["status"]) for a, f in pairs if a["status"] != f["status"]
            ]
            shown = "; ".join(f"run {n}: {x}, {y}" for n, x, y in differ) or "none"
            print(
                f"| {scenario.stem} | `{features}` | {len(pairs) - len(differ)} / {len(pairs)} "
                f"| {rate([a for a, _ in pairs])} | {rate([f for _, f in pairs])} | {shown} |",
                flush=True,
            )


def _start(row: dict) -> tuple[str, ...]:
    return tuple(row[k] for k in ("tx_m", "ty_m", "tz_m", "roll_deg", "pitch_deg", "yaw_deg"))


if __name__ == "__main__":
    main()
