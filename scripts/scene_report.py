"""The "Textured scenes" section of reports/RESULTS.md: every set on a poster larger than the view.

    python scripts/scene_report.py [--runs 100] [--arm-runs 20] [--noise-runs 20] [--lm-runs N]
                                   [--grid 5] [--seed 2015] [--workers 2] [--quick] [--no-docs]

On the poster of ``scenarios/sim_scene.yaml`` / ``scene.yaml`` (1.2 x 0.9 m seen from 0.5 m),
for the weighted-moment sets (``legendre``, ``geometric``, ``legendre-redundant``), the
discrete orthogonal moments (``tchebichef``, and its zero-mean unit-norm variant
``tchebichef:normalize=true``, invariant to a gain and offset of the intensities) and direct
photometric servoing (``photometric``):

1. ``legvs sweep`` from ``--runs`` uniform random starts about the goal in the issue's two
   boxes, +-(0.05, 0.05, 0.1) m x +-(10, 10, 20) deg and +-(0.12, 0.12, 0.2) m x
   +-(20, 20, 40) deg, on the free-flying camera (320x240, the poster warped through the
   plane's homography), the two best sets with the widest weight (band 1.0), and
   ``photometric`` with the Levenberg-Marquardt law (mu 0.01,
   ``L^`` current) from ``--lm-runs`` (default ``--noise-runs``) starts of the first box;
2. ``--arm-runs`` starts of the first box on the UR5 in MuJoCo (640x480);
3. ``--noise-runs`` starts of the first box with grey-level noise (sigma 2 and 5 grey levels)
   and with a lighting change between the goal and the run (gain 1.2, offset -10);
4. ``legvs basin`` maps (slices tx:pitch and tz:yaw, ``--grid`` cells a side, +-2 x the
   first box) of ``legendre`` and ``tchebichef`` against ``photometric``.

A run reaches the goal pose when it ends within 5 mm / 0.5 deg of it (the sweep's rule,
whatever its status); rates carry their 95 % Wilson interval. Median and
p95 final errors are over the converged runs. Every number of the section is printed by
this script in the same run; rerunning it resumes the sweeps (their CSV tables).

``--operating`` adds (and ``--skip ff,arm,noise,basin --operating`` runs alone, rewriting only
its own subsection) every set at its operating point on the free-flying camera, box narrow:
``photometric`` as its authors run it (the reference library's example: Levenberg-Marquardt,
``L^`` desired, gain 30 at 25 Hz, ``mu`` 0.01 then 1e-4 from the 90th iteration, 7-tap
gradient, 10-pixel border, every pixel), each moment set with the classic law (``L^`` mean)
at the gain of :data:`TUNE_GAINS` that reaches 1 mm / 0.1 deg most often (then fastest) over
``--tune-runs`` starts of a separate seed; then ``--op-runs`` starts on each of ``--op-seeds``
seeds. Every run stops once within 1 mm / 0.1 deg of the goal (``control.translation_tol``,
``rotation_tol``; no feature-floor stop) or after its budget, so its iterations are the
iterations to converge.
"""

from __future__ import annotations

import argparse
import json
import shutil
import time
from collections import Counter
from pathlib import Path

import numpy as np

from legvs.core.stats import wilson_interval
from legvs.runs import basin, sweep
from legvs.scenario.spec import load

ROOT = Path(__file__).resolve().parents[1]
BOXES = {
    "narrow": ((0.05, 0.05, 0.1), (10.0, 10.0, 20.0)),
    "wide": ((0.12, 0.12, 0.2), (20.0, 20.0, 40.0)),
}
SETS = (
    "legendre",
    "geometric",
    "legendre-redundant",
    "tchebichef",
    "tchebichef:normalize=true",
    "photometric",
)
LM = ["control.pseudo_inverse=levenberg-marquardt", "control.damping=0.01",
      "control.interaction=current"]  # fmt: skip
START, END = "<!-- scenes:start -->", "<!-- scenes:end -->"
OP_START, OP_END = "<!-- scenes-operating:start -->", "<!-- scenes-operating:end -->"
#: ``photometric`` as the reference library's example runs it (docs/scenes.md).
PHOTOMETRIC_AUTHORS = (
    "photometric:gradient=7tap:border=10:stride=1",
    ["control.pseudo_inverse=levenberg-marquardt", "control.interaction=desired",
     "control.gain=30.0", "camera.rate_hz=25", "control.damping=0.01",
     "control.damping_schedule=[[90, 1.0e-4]]", "control.max_iterations=600"],
)  # fmt: skip
#: The moment sets tuned, and the gains [1/s] tried (30 Hz, ``L^`` mean).
TUNE_SETS = ("legendre", "legendre-redundant", "tchebichef")
TUNE_GAINS = (0.5, 1.0, 2.0, 4.0, 8.0, 16.0)
#: Every operating-point run stops at the goal pose, or after this budget (moment sets).
OP_STOP = ["control.floor_factor=0", "control.feature_tol=1.0e-12", "control.stall_window=null",
           "control.translation_tol=0.001", "control.rotation_tol=0.1",
           "control.max_iterations=1500"]  # fmt: skip
#: Iterations of every run (33 s simulated at 30 Hz; runs that reach the goal take 400-700).
MAX_ITERATIONS = 1000


def scenario(name: str, box: str, extra: list[str]) -> object:
    tr, rr = BOXES[box]
    return load(
        ROOT / "scenarios" / name,
        [
            "start.translation=[0.0, 0.0, 0.0]",
            "start.rpy_deg=[0.0, 0.0, 0.0]",
            f"sweep.translation_range={list(tr)}",
            f"sweep.rotation_range_deg={list(rr)}",
            "output.plots=false",
            f"control.max_iterations={MAX_ITERATIONS}",
            *extra,
        ],
    )


def ok(r: dict) -> bool:
    """The run ended within the sweep's 5 mm / 0.5 deg of the goal."""
    return r["converged"] in (True, "True", "true", 1)


def row(label: str, rows: list[dict], arm: bool = False) -> str:
    """``| set | runs | rate [CI] | median / p95 mm | median / p95 deg | statuses |``."""
    n = len(rows)
    good = [r for r in rows if ok(r)]
    lo, hi = wilson_interval(len(good), n) if n else (0.0, 0.0)
    if good:
        t = np.array([float(r["final_translation_error_m"]) for r in good]) * 1e3
        a = np.array([float(r["final_rotation_error_deg"]) for r in good])
        err = f"{np.median(t):.3g} / {np.percentile(t, 95):.3g} | "
        err += f"{np.median(a):.3g} / {np.percentile(a, 95):.3g}"
    else:
        err = "- | -"
    rate = f"{100 * len(good) / n:.0f} % [{100 * lo:.0f}-{100 * hi:.0f}]" if n else "-"
    extra = ""
    if arm and good:
        t = np.array([float(r["final_translation_error_m"]) for r in good])
        a = np.array([float(r["final_rotation_error_deg"]) for r in good])
        extra = f" | {int(np.sum((t < 5e-4) & (a < 0.05)))} of {n}"
    return f"| {label} | {n} | {rate} | {err}{extra} | {_statuses(rows)} |"


HEAD = "| set | runs | reach the goal pose | final mm (median / p95) | final deg (median / p95) |"


def table(arm: bool = False) -> list[str]:
    if arm:
        return [HEAD + " within 0.5 mm / 0.05 deg | statuses |", "|---|---|---|---|---|---|---|"]
    return [HEAD + " statuses |", "|---|---|---|---|---|---|"]


def run(sc: object, out: Path, runs: int, feats: list[str], seed: int, workers: int) -> list:
    rows = sweep.run_sweep(sc, out, runs, feats, (0.0,), seed, workers)
    print(f"{out.name}: {len(rows)} rows")
    return rows


def _statuses(rows: list[dict]) -> str:
    """``status count, ...`` in alphabetical order."""
    return ", ".join(f"{k} {v}" for k, v in sorted(Counter(r["status"] for r in rows).items()))


def _differences(f: str, arm: list[dict], free: list[dict]) -> str:
    """One line: the starts of set ``f`` whose outcome differs, where each simulator ended."""

    def where(rows: list[dict]) -> str:
        t = np.median([float(r["final_translation_error_m"]) for r in rows]) * 1e3
        a = np.median([float(r["final_rotation_error_deg"]) for r in rows])
        e = np.median([float(r["final_feature_error"]) for r in rows])
        return f"{t:.3g} mm / {a:.3g} deg, |s - s*| {e:.3g} ({_statuses(rows)})"

    return f"- `{f}`, {len(arm)} starts: arm {where(arm)}; free-flying {where(free)}."


def _thin(n: int, what: str) -> list[str]:
    """A warning above a table whose rates rest on fewer than 100 starts of one seed."""
    if n >= 100:
        return []
    return [f"*{n} {what}, one seed: fewer than the 100 starts (or three seeds) a rate is "
            "held to in these reports; read the intervals, not the percentages.*", ""]  # fmt: skip


def within(r: dict) -> bool:
    """The run ended within 1 mm / 0.1 deg of the goal."""
    t, a = float(r["final_translation_error_m"]), float(r["final_rotation_error_deg"])
    return t <= 1e-3 + 1e-12 and a <= 0.1 + 1e-9


def _median_p95(x: list[float], fmt: str = "{:.3g}") -> str:
    if not x:
        return "-"
    return f"{fmt.format(np.median(x))} / {fmt.format(np.percentile(x, 95))}"


def operating_row(label: str, law: str, rows: list[dict], rate_hz: float) -> str:
    """``| set | law | runs | within 1 mm / 0.1 deg | within 5 mm / 0.5 deg | iterations |
    simulated s | final mm | statuses |`` (iterations, seconds and errors over the runs
    within 1 mm / 0.1 deg)."""
    n = len(rows)
    good = [r for r in rows if within(r)]
    its = [float(r["iterations"]) for r in good]

    def rate(k: int) -> str:
        lo, hi = wilson_interval(k, n)
        return f"{k}/{n}, {100 * k / n:.0f} % [{100 * lo:.0f}-{100 * hi:.0f}]"

    mm = [1e3 * float(r["final_translation_error_m"]) for r in good]
    return (f"| {label} | {law} | {n} | {rate(len(good))} | {rate(sum(ok(r) for r in rows))} | "
            f"{_median_p95(its, '{:.0f}')} | {_median_p95([i / rate_hz for i in its])} | "
            f"{_median_p95(mm)} | {_statuses(rows)} |")  # fmt: skip


def operating(args: argparse.Namespace, out: Path) -> list[str]:
    """The subsection "every set at its operating point" (module docstring)."""
    base = [*OP_STOP]
    tune_lines = ["| set | " + " | ".join(f"gain {g:g}" for g in TUNE_GAINS) + " | chosen |",
                  "|---|" + "---|" * (len(TUNE_GAINS) + 1)]  # fmt: skip
    chosen: dict[str, float] = {}
    tune_seed = args.seed + 1000
    for f in TUNE_SETS:
        scores = []
        cells = []
        for g in TUNE_GAINS:
            rows = run(scenario("sim_scene.yaml", "narrow", [*base, f"control.gain={g}"]),
                       out / f"op-tune-{f}-{g:g}", args.tune_runs, [f], tune_seed,
                       args.workers)  # fmt: skip
            good = [r for r in rows if within(r)]
            med = float(np.median([float(r["iterations"]) for r in good])) if good else np.inf
            scores.append((-len(good), med))
            cells.append(f"{len(good)}/{len(rows)}, {med:.0f} it" if good else f"0/{len(rows)}")
        chosen[f] = TUNE_GAINS[min(range(len(TUNE_GAINS)), key=lambda i: scores[i])]
        tune_lines.append(f"| {f} | " + " | ".join(cells) + f" | {chosen[f]:g} |")
    seeds = [args.seed + k for k in range(args.op_seeds)]
    tables: list[str] = []
    for box in args.op_boxes.split(","):
        tr, rr = BOXES[box]
        lines = ["| set | law | runs | within 1 mm / 0.1 deg | within 5 mm / 0.5 deg | "
                 "iterations to 1 mm / 0.1 deg (median / p95) | simulated s (median / p95) | "
                 "final mm (median / p95) | statuses |",
                 "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
        tag = "" if box == "narrow" else f"-{box}"
        for f in TUNE_SETS:
            rows = []
            sc = scenario("sim_scene.yaml", box, [*base, f"control.gain={chosen[f]}"])
            for sd in seeds:
                folder = out / f"op{tag}-{f}-gain{chosen[f]:g}-{sd}"
                rows += run(sc, folder, args.op_runs, [f], sd, args.workers)
            law = f"L^ mean, gain {chosen[f]:g} at 30 Hz (tuned)"
            lines.append(operating_row(f, law, rows, 30.0))
        name, extra = PHOTOMETRIC_AUTHORS
        rows = []
        sc = scenario("sim_scene.yaml", box, [*base, *extra])
        for sd in seeds:
            rows += run(sc, out / f"op{tag}-dvs-{sd}", args.op_runs, [name], sd, args.workers)
        lines.append(operating_row("photometric (every pixel, 7-tap, border 10)",
                                   "the reference's: LM, L^ desired, gain 30 at 25 Hz, mu 0.01 "
                                   "then 1e-4 from iteration 90", rows, 25.0))  # fmt: skip
        tables += [f"Box {box}: +-{tr} m, +-{rr} deg:", "", *lines, ""]
    n = args.op_runs * args.op_seeds
    md = [
        OP_START,
        "### Every set at its operating point (free-flying)",
        "",
        f"Generated by `python scripts/scene_report.py --skip ff,arm,noise,basin --operating "
        f"--op-runs {args.op_runs} --op-seeds {args.op_seeds} --tune-runs {args.tune_runs} "
        f"--op-boxes {args.op_boxes} --seed {args.seed}` on the shared 2-core CPU (its last "
        "invocation {op_elapsed} min, reading back the sweeps earlier ones had run). "
        "`photometric` runs as its authors run it (the reference library's "
        "example, docs/scenes.md); each moment set with `L^` mean at the gain tuned on seed "
        f"{tune_seed} ({args.tune_runs} starts a gain in the narrow box: the most runs within "
        "1 mm / 0.1 deg, then the fewest iterations; the largest gain tried is the fastest "
        "for every set). Every run stops within 1 mm / 0.1 deg of the goal (pose tolerance; "
        "no feature-floor stop) or after 1,500 iterations (moments, 50 s) / 600 "
        f"(photometric, 24 s). {n} starts a set: {args.op_seeds} seeds x {args.op_runs}; "
        "iterations, simulated seconds and final errors over the runs within 1 mm / 0.1 deg.",
        "",
        "Tuning (runs within 1 mm / 0.1 deg, median iterations):",
        "",
        *tune_lines,
        "",
        *tables,
        OP_END,
    ]
    print("\n".join([*tune_lines, "", *tables]))
    return md


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--arm-runs", type=int, default=20)
    ap.add_argument("--noise-runs", type=int, default=20)
    ap.add_argument("--lm-runs", type=int, help="the Levenberg-Marquardt row's (--noise-runs)")
    ap.add_argument("--grid", type=int, default=5)
    ap.add_argument("--seed", type=int, default=2015)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="10 runs, 4 arm runs, grid 3")
    ap.add_argument("--out", default=str(ROOT / "runs" / "scene-report"))
    ap.add_argument("--no-docs", action="store_true", help="do not touch reports/")
    ap.add_argument("--skip", default="", help="comma-separated parts to skip: ff,arm,noise,basin")
    ap.add_argument("--operating", action="store_true", help="every set at its operating point")
    ap.add_argument("--op-runs", type=int, default=10, help="operating-point starts per seed")
    ap.add_argument("--op-seeds", type=int, default=3)
    ap.add_argument("--tune-runs", type=int, default=6, help="tuning starts per gain")
    ap.add_argument("--op-boxes", default="narrow", help="boxes of the operating-point runs")
    args = ap.parse_args()
    if args.quick:
        args.runs, args.arm_runs, args.noise_runs, args.grid = 10, 4, 4, 3
    skip = set(filter(None, args.skip.split(",")))
    lm_runs = args.noise_runs if args.lm_runs is None else args.lm_runs
    out = Path(args.out)
    t0 = time.perf_counter()
    feats = list(SETS)
    md = [
        START,
        "## Textured scenes (a poster larger than the view)",
        "",
        f"Generated by `python scripts/scene_report.py --runs {args.runs} --arm-runs "
        f"{args.arm_runs} --noise-runs {args.noise_runs} --lm-runs {lm_runs} --grid {args.grid} "
        f"--seed {args.seed}` on a 2-core CPU (from nothing it took {{from_nothing}} min; the "
        "last invocation {elapsed} s, reading back the sweeps earlier ones had run); every "
        "number below was printed by that run. The poster `scenarios/images/poster.png` "
        "printed 1.2 x 0.9 m, the goal 0.5 m in front of its centre; starts uniform in a "
        "box about the goal; gain 0.5, `L^` mean (unless said), stop at `|s - s*| < 1e-6` "
        "(or the measured floor, `control.floor_factor`) or 1,000 iterations. Weighted "
        "moments: `target.weight` band 0.75, inset 2 px. *Reach the goal pose*: the run "
        "ends within 5 mm / 0.5 deg of it (the sweep's rule), with its 95 % Wilson "
        "interval; final errors over those runs. Method and derivations: docs/scenes.md, "
        "docs/derivations.md section 7. The tables below the operating-point subsection run "
        "every set with the same law (gain 0.5 at 30 Hz, 1,000 iterations): for `photometric` "
        "that is 1/72 of the step its authors take (gain 30 at 25 Hz), so its rates there "
        "measure the budget, not the method; compare sets by the operating-point subsection.",
        "",
    ]
    if "ff" not in skip:
        for box, (tr, rr) in BOXES.items():
            rows = run(scenario("sim_scene.yaml", box, []), out / f"ff-{box}", args.runs,
                       feats, args.seed, args.workers)  # fmt: skip
            lines = table()
            for f in feats:
                lines.append(row(f, [r for r in rows if r["features"] == f]))
            # the widest weight (a bump with no flat interior) for the two best sets
            wide_w = run(scenario("sim_scene.yaml", box, ["target.weight.band=1.0"]),
                         out / f"ff-{box}-band1", args.runs, ["legendre-redundant", "tchebichef"],
                         args.seed, args.workers)  # fmt: skip
            for f in ("legendre-redundant", "tchebichef"):
                rs = [r for r in wide_w if r["features"] == f]
                lines.append(row(f"{f}, weight band 1.0", rs))
            if box == "narrow":
                lm = run(scenario("sim_scene.yaml", box, LM), out / "ff-narrow-lm",
                         lm_runs, ["photometric"], args.seed, args.workers)  # fmt: skip
                lines.append(row("photometric, Levenberg-Marquardt (mu 0.01, L^ current)", lm))
            md += [f"### Free-flying camera (320x240), box {box}: +-{tr} m, +-{rr} deg", ""]
            md += [*lines, ""]
            print("\n".join(lines))
    if "arm" not in skip:
        tr, rr = BOXES["narrow"]
        rows = run(scenario("scene.yaml", "narrow", []), out / "arm-narrow", args.arm_runs,
                   feats, args.seed, args.workers)  # fmt: skip
        lines = table(arm=True)
        for f in feats:
            lines.append(row(f, [r for r in rows if r["features"] == f], arm=True))
        md += [f"### UR5 in MuJoCo (640x480), box narrow: +-{tr} m, +-{rr} deg", ""]
        md += [*_thin(args.arm_runs, "starts"), *lines, ""]
        print("\n".join(lines))
        # the same starts on the free-flying camera with the arm's camera (640x480)
        ff = run(scenario("sim_scene.yaml", "narrow", ["camera.resolution=[640, 480]"]),
                 out / "ff-narrow-640", args.arm_runs, feats, args.seed, args.workers)  # fmt: skip
        differences: list[str] = []
        agree = [
            "| set | starts | same outcome (reach the goal or not) | same status | "
            "largest final-pose gap where both reach the goal [mm] |",
            "|---|---|---|---|---|",
        ]
        for f in feats:
            a = {str(r["run"]): r for r in rows if r["features"] == f}
            b = {str(r["run"]): r for r in ff if r["features"] == f}
            keys = sorted(set(a) & set(b))
            same = sum(ok(a[k]) == ok(b[k]) for k in keys)
            status = sum(a[k]["status"] == b[k]["status"] for k in keys)
            both = [k for k in keys if ok(a[k]) and ok(b[k])]
            te = "final_translation_error_m"
            gap = max((float(a[k][te]) + float(b[k][te]) for k in both), default=0.0)
            agree.append(f"| {f} | {len(keys)} | {same} | {status} | {1e3 * gap:.3g} |")
            differ = [k for k in keys if ok(a[k]) != ok(b[k])]
            if differ:
                differences.append(_differences(f, [a[k] for k in differ], [b[k] for k in differ]))
        md += [
            "The same starts on the free-flying camera with the arm's 640x480 camera (one "
            "truth from both simulators; the gap bounds the distance between the two final "
            "poses by the sum of their distances to the goal):",
            "",
            *agree,
            "",
        ]
        if differences:
            md.append("Where the outcomes differ, how far from the goal each simulator ended "
                      "(medians over those starts):")  # fmt: skip
            md += ["", *differences, ""]
        print("\n".join(agree))
    if "noise" not in skip:
        lines = [
            "| set | condition | runs | reach the goal pose | final mm (median / p95) | "
            "final deg (median / p95) | statuses |",
            "|---|---|---|---|---|---|---|",
        ]
        noise_sets = [
            "legendre",
            "legendre-redundant",
            "tchebichef",
            "tchebichef:normalize=true",
            "photometric",
        ]
        for label, extra in (
            ("grey noise sigma 2", ["noise.frame_sigma=2.0"]),
            ("grey noise sigma 5", ["noise.frame_sigma=5.0"]),
            ("lighting gain 1.2, offset -10", ["noise.lighting=[1.2, -10.0]"]),
        ):
            name = label.split(",")[0].replace(" ", "-")
            rows = run(scenario("sim_scene.yaml", "narrow", extra), out / f"ff-{name}",
                       args.noise_runs, noise_sets, args.seed, args.workers)  # fmt: skip
            for f in noise_sets:
                r = row(f, [x for x in rows if x["features"] == f])
                lines.append(r.replace(f"| {f} |", f"| {f} | {label} |", 1))
        md += ["### Grey-level noise and a lighting change (free-flying, box narrow)", ""]
        md += [*_thin(args.noise_runs, "starts"), *lines, ""]
        print("\n".join(lines))
    if "basin" not in skip:
        sc = scenario("sim_scene.yaml", "narrow", [])
        plan = basin.BasinPlan(("tx:pitch", "tz:yaw"), args.grid, 0, 1, 2.0)
        bsets = ["legendre", "tchebichef", "photometric"]
        d = out / "basin"
        rows = basin.run_basin(sc, d, bsets, plan, args.workers)
        s = basin.summarize(rows, basin.cells(sc, plan), bsets, plan)
        md += [
            "### Basin maps (free-flying)",
            "",
            f"Slices tx:pitch and tz:yaw over +-2 x the narrow box, {args.grid} x {args.grid} "
            "cells (the four other offsets 0):",
            "",
            *_thin(args.grid**2, "cells per slice"),
            basin.summary_markdown(s),
            "",
        ]
        figs = sorted(d.glob("basin-*.png"))
        md.append("Figures: " + ", ".join(f"`figures/scene-{p.name}`" for p in figs) + ".")
        md.append("")
        print(basin.summary_markdown(s))
        if not args.no_docs:
            for p in figs:
                shutil.copy(p, ROOT / "reports" / "figures" / f"scene-{p.name}")
            dd = ROOT / "reports" / "results-data" / "scene-basin"
            dd.mkdir(parents=True, exist_ok=True)
            for name in ("summary.md", "summary.json"):
                if (d / name).exists():
                    shutil.copy(d / name, dd / name)
    op_md: list[str] = []
    if args.operating:
        t_op = time.perf_counter()
        op_md = operating(args, out)
        op_text = "\n".join(op_md).replace(
            "{op_elapsed}", f"{(time.perf_counter() - t_op) / 60:.0f}"
        )
        (out / "operating.md").parent.mkdir(parents=True, exist_ok=True)
        (out / "operating.md").write_text(op_text + "\n")
        if skip >= {"ff", "arm", "noise", "basin"}:  # this subsection alone
            if not args.no_docs:
                doc = ROOT / "reports" / "RESULTS.md"
                old = doc.read_text()
                if OP_START in old:
                    head, rest = old.split(OP_START, 1)
                    doc.write_text(head + op_text + rest.split(OP_END, 1)[1])
                else:  # after the section's opening paragraph
                    head, rest = old.split(START, 1)
                    title, intro, body = rest.split("\n\n", 2)
                    doc.write_text(f"{head}{START}{title}\n\n{intro}\n\n{op_text}\n\n{body}")
            return 0
        md[len(md) : len(md)] = [*op_text.split("\n"), ""]
    elapsed = time.perf_counter() - t0
    # what a rerun from nothing costs: every invocation into ``out`` so far (one that resumes
    # runs the sweeps an earlier one left; reading the CSV tables back adds seconds)
    meta = out / "meta.json"
    prev = json.loads(meta.read_text()) if meta.exists() else {}
    from_nothing = prev.get("from_nothing_s", 0.0) + elapsed
    text = "\n".join(md).replace("{elapsed}", f"{elapsed:.0f}")
    text = text.replace("{from_nothing}", f"{from_nothing / 60:.0f}") + "\n" + END
    print(f"elapsed {elapsed:.0f} s")
    (out / "section.md").parent.mkdir(parents=True, exist_ok=True)
    (out / "section.md").write_text(text + "\n")
    meta.write_text(
        json.dumps({"elapsed_s": elapsed, "from_nothing_s": from_nothing, "args": vars(args)})
    )
    if not args.no_docs:
        doc = ROOT / "reports" / "RESULTS.md"
        old = doc.read_text()
        if START in old:
            head, rest = old.split(START, 1)
            doc.write_text(head + text + rest.split(END, 1)[1])
        else:
            doc.write_text(old.rstrip("\n") + "\n\n" + text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
