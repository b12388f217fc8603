"""The "Textured scenes" section of reports/RESULTS.md: every set at its operating point.

    python scripts/scene_report.py [--runs 34] [--seeds 3] [--tune-runs 10] [--arm-runs 20]
                                   [--noise-runs 10] [--grid 10] [--seed 2015] [--workers 2]
                                   [--skip tune,ff,arm,noise,basin] [--quick] [--no-docs]

On the poster of ``scenarios/sim_scene.yaml`` / ``scene.yaml`` (1.2 x 0.9 m seen from 0.5 m),
for the weighted-moment sets (``legendre``, ``geometric``, ``legendre-redundant``), the
discrete orthogonal moments (``tchebichef``, and its zero-mean unit-norm variant
``tchebichef:normalize=true``, invariant to a gain and offset of the intensities) and direct
photometric servoing (``photometric``), each set runs at its *operating point*:

* ``photometric`` as its authors run it (the reference library's example, docs/scenes.md:
  every pixel, 7-tap gradient, 10-pixel border, Levenberg-Marquardt with ``L^`` desired,
  gain 30 at 25 Hz, ``mu`` 0.01 then 1e-4 from the 90th iteration, 600 iterations);
* each moment set with the classic law (``L^`` mean, 30 Hz) at the gain of
  :data:`TUNE_GAINS` that brings the most of ``--tune-runs`` starts in each box of a
  separate seed (``--seed`` + 1000) within 1 mm / 0.1 deg of the goal, then in the fewest
  iterations (median); 1,500 iterations.

Every run stops by legvs's own rules (features at ``s*``, the stagnation rule) or once within
1 mm / 0.1 deg of the goal pose (``control.translation_tol`` / ``rotation_tol``: the
study measures the iterations to get there, not the stopping rule), and its status names
where it ended (docs/statuses.md): ``converged`` is within the goal tolerance 1 mm /
0.1 deg. Parts:

1. ``tune``: the gain tables;
2. ``ff``: ``--seeds`` x ``--runs`` uniform random starts in each of the two boxes,
   +-(0.05, 0.05, 0.1) m x +-(10, 10, 20) deg and +-(0.12, 0.12, 0.2) m x +-(20, 20, 40)
   deg, on the free-flying camera (320x240, the poster warped through the plane's
   homography);
3. ``arm``: ``--seeds`` x ``--arm-runs`` starts of the first box on the UR5 in MuJoCo
   (640x480) at the same operating points, and the same starts on the free-flying camera
   with the arm's camera;
4. ``noise``: ``--seeds`` x ``--noise-runs`` starts of the first box with grey-level noise
   (sigma 2 and 5 grey levels) and with a lighting change between the goal and the run
   (gain 1.2, offset -10);
5. ``basin``: ``legvs basin`` maps (slices tx:pitch and tz:yaw, ``--grid`` cells a side,
   +-2 x the first box) of ``legendre`` and ``tchebichef`` against ``photometric``.

Rates carry their 95 % Wilson interval; iterations (and simulated seconds) to the goal are
:meth:`legvs.loop.trajectory.Trajectory.goal_iteration`, over the runs that reached it, as
are the final errors. Every number of the section is printed by this script in the same
run; rerunning it resumes the sweeps (their CSV tables).
"""

from __future__ import annotations

import argparse
import json
import shutil
import time
from pathlib import Path

import numpy as np

from legvs import (
    BasinPlan,
    basin_cells,
    basin_summary_markdown,
    load_scenario,
    rate_text,
    run_basin,
    run_sweep,
    summarize_basin,
    wilson_interval,
)
from studies.stats import median_p95, status_counts, statuses_text

ROOT = Path(__file__).resolve().parents[1]
BOXES = {
    "narrow": ((0.05, 0.05, 0.1), (10.0, 10.0, 20.0)),
    "wide": ((0.12, 0.12, 0.2), (20.0, 20.0, 40.0)),
}
#: The moment sets, each tuned, then ``photometric`` as its authors run it.
MOMENT_SETS = (
    "legendre",
    "geometric",
    "legendre-redundant",
    "tchebichef",
    "tchebichef:normalize=true",
)
#: The gains [1/s] tried (30 Hz, ``L^`` mean): lambda dt from 0.07 to 1.07.
TUNE_GAINS = (2.0, 4.0, 8.0, 16.0, 24.0, 32.0)
START, END = "<!-- scenes:start -->", "<!-- scenes:end -->"
#: ``photometric`` as the reference library's example runs it (docs/scenes.md).
PHOTOMETRIC = "photometric:gradient=7tap:border=10:stride=1"
PHOTOMETRIC_LAW = [
    "control.pseudo_inverse=levenberg-marquardt", "control.interaction=desired",
    "control.gain=30.0", "camera.rate_hz=25", "control.damping=0.01",
    "control.damping_schedule=[[90, 1.0e-4]]", "control.max_iterations=600",
]  # fmt: skip
PHOTOMETRIC_LABEL = (
    "the reference's: LM, L^ desired, gain 30 at 25 Hz, mu 0.01 then 1e-4 from iteration 90"
)
#: Every run also stops at the goal pose (the study counts the iterations to get there).
POSE_STOP = ["control.translation_tol=0.001", "control.rotation_tol=0.1"]
#: The moment sets' iteration budget (50 s at 30 Hz).
MAX_ITERATIONS = 1500


def scenario(name: str, box: str, extra: list[str]) -> object:
    tr, rr = BOXES[box]
    return load_scenario(
        ROOT / "scenarios" / name,
        [
            "start.translation=[0.0, 0.0, 0.0]",
            "start.rpy_deg=[0.0, 0.0, 0.0]",
            f"sweep.translation_range={list(tr)}",
            f"sweep.rotation_range_deg={list(rr)}",
            "output.plots=false",
            f"control.max_iterations={MAX_ITERATIONS}",
            *POSE_STOP,
            *extra,
        ],
    )


def law(f: str, gains: dict[str, float]) -> tuple[str, list[str], str, float]:
    """``(feature spec, overrides, label, rate [Hz])`` of set ``f`` at its operating point."""
    if f == "photometric":
        return PHOTOMETRIC, PHOTOMETRIC_LAW, PHOTOMETRIC_LABEL, 25.0
    g = gains[f]
    return f, [f"control.gain={g}"], f"L^ mean, gain {g:g} at 30 Hz (tuned)", 30.0


def ok(r: dict) -> bool:
    """The run ended ``converged``: within the goal tolerance 1 mm / 0.1 deg."""
    return r["converged"] in (True, "True", "true", 1)


def near(r: dict) -> bool:
    """The run ended within 5 mm / 0.5 deg of the goal (whatever its status)."""
    t, a = float(r["final_translation_error_m"]), float(r["final_rotation_error_deg"])
    return t < 5e-3 and a < 0.5


def run(sc: object, out: Path, runs: int, feats: list[str], seed: int, workers: int) -> list:
    rows = run_sweep(sc, out, runs, feats, (0.0,), seed, workers)
    print(f"{out.name}: {len(rows)} rows", flush=True)
    return rows


def seeded(sc: object, out: Path, runs: int, f: str, seeds: list[int], workers: int) -> list:
    """``runs`` starts of each seed (one sweep folder per seed), rows together."""
    rows: list = []
    for sd in seeds:
        rows += run(sc, out.with_name(f"{out.name}-{sd}"), runs, [f], sd, workers)
    return rows


def _differences(f: str, arm: list[dict], free: list[dict]) -> str:
    """One line: the starts of set ``f`` whose outcome differs, where each simulator ended."""

    def where(rows: list[dict]) -> str:
        t = np.median([float(r["final_translation_error_m"]) for r in rows]) * 1e3
        a = np.median([float(r["final_rotation_error_deg"]) for r in rows])
        e = np.median([float(r["final_feature_error"]) for r in rows])
        return f"{t:.3g} mm / {a:.3g} deg, |s - s*| {e:.3g} ({statuses_text(status_counts(rows))})"

    return f"- `{f}`, {len(arm)} starts: arm {where(arm)}; free-flying {where(free)}."


def _thin(n: int, what: str) -> list[str]:
    """A warning above a table whose rates rest on fewer than 100 starts of one seed."""
    if n >= 100:
        return []
    return [f"*{n} {what}, one seed: fewer than the 100 starts (or three seeds) a rate is "
            "held to in these reports; read the intervals, not the percentages.*", ""]  # fmt: skip


def _rate(k: int, n: int) -> str:
    """``"18/20, 90 % [70-97]"`` (``"-"`` for no run)."""
    return f"{k}/{n}, {rate_text(k, n)}" if n else "-"


HEAD = (
    "| set | law | runs | converged (1 mm / 0.1 deg) | within 5 mm / 0.5 deg | "
    "iterations to the goal (median / p95) | simulated s (median / p95) | "
    "final mm (median / p95) | final deg (median / p95) | statuses |"
)
RULE = "|---|---|---|---|---|---|---|---|---|---|"


def row(label: str, law_label: str, rows: list[dict], rate_hz: float) -> str:
    """One set's line of :data:`HEAD` (iterations, seconds and errors over the converged)."""
    n = len(rows)
    good = [r for r in rows if ok(r) and r.get("goal_iteration") is not None]
    its = [float(r["goal_iteration"]) for r in good]
    mm = [1e3 * float(r["final_translation_error_m"]) for r in good]
    deg = [float(r["final_rotation_error_deg"]) for r in good]
    return (f"| {label} | {law_label} | {n} | {_rate(sum(ok(r) for r in rows), n)} | "
            f"{_rate(sum(near(r) for r in rows), n)} | {median_p95(its, '{:.0f}')} | "
            f"{median_p95([i / rate_hz for i in its])} | {median_p95(mm)} | "
            f"{median_p95(deg)} | {statuses_text(status_counts(rows))} |")  # fmt: skip


def verdict(by_set: dict[str, list]) -> str:
    """The moment set that converged most often against ``photometric``, by the rule: more
    starts when the two 95 % Wilson intervals do not overlap, else no difference shown."""
    moments = [f for f in by_set if f != "photometric"]
    best = max(moments, key=lambda f: sum(ok(r) for r in by_set[f]))
    k, n = sum(ok(r) for r in by_set[best]), len(by_set[best])
    kp, n_p = sum(ok(r) for r in by_set["photometric"]), len(by_set["photometric"])
    lo, hi = wilson_interval(k, n)
    lo_p, hi_p = wilson_interval(kp, n_p)
    if lo > hi_p:
        said = "more starts than"
    elif lo_p > hi:
        said = "fewer starts than"
    else:
        said = "no difference the intervals show from"
    return (f"Verdict (the set that converged most often against direct servoing; a "
            f"difference when the 95 % intervals do not overlap): `{best}` {_rate(k, n)}, "
            f"`photometric` {_rate(kp, n_p)}: {said} `photometric`.")  # fmt: skip


def tune(args: argparse.Namespace, out: Path) -> tuple[dict[str, float], list[str]]:
    """The gain of each moment set (module docstring) and the tuning table."""
    lines = ["| set | " + " | ".join(f"gain {g:g}" for g in TUNE_GAINS) + " | chosen |",
             "|---|" + "---|" * (len(TUNE_GAINS) + 1)]  # fmt: skip
    chosen: dict[str, float] = {}
    seed = args.seed + 1000
    for f in MOMENT_SETS:
        scores, cells = [], []
        for g in TUNE_GAINS:
            rows = []
            for box in BOXES:
                sc = scenario("sim_scene.yaml", box, [f"control.gain={g}"])
                rows += run(sc, out / f"tune-{box}-{f}-gain{g:g}", args.tune_runs, [f], seed,
                            args.workers)  # fmt: skip
            good = [r for r in rows if ok(r) and r.get("goal_iteration") is not None]
            med = float(np.median([r["goal_iteration"] for r in good])) if good else np.inf
            scores.append((-len(good), med))
            cells.append(f"{len(good)}/{len(rows)}, {med:.0f} it" if good else f"0/{len(rows)}")
        best = min(range(len(TUNE_GAINS)), key=lambda i: scores[i])
        chosen[f] = TUNE_GAINS[best]
        lines.append(f"| {f} | " + " | ".join(cells) + f" | {chosen[f]:g} |")
    print("\n".join(lines), flush=True)
    return chosen, lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--runs", type=int, default=34, help="free-flying starts per seed and box")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--tune-runs", type=int, default=10, help="tuning starts per gain and box")
    ap.add_argument("--arm-runs", type=int, default=20, help="arm starts per seed")
    ap.add_argument("--noise-runs", type=int, default=10, help="starts per seed and condition")
    ap.add_argument("--grid", type=int, default=10)
    ap.add_argument("--seed", type=int, default=2015)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="a few starts, one seed, grid 3")
    ap.add_argument("--out", default=str(ROOT / "runs" / "scene-report"))
    ap.add_argument("--no-docs", action="store_true", help="do not touch reports/")
    ap.add_argument("--skip", default="", help="comma-separated parts to skip: ff,arm,noise,basin")
    args = ap.parse_args(argv)
    if args.quick:
        args.runs, args.seeds, args.tune_runs, args.arm_runs = 4, 1, 3, 2
        args.noise_runs, args.grid = 2, 3
    skip = set(filter(None, args.skip.split(",")))
    out = Path(args.out)
    t0 = time.perf_counter()
    seeds = [args.seed + k for k in range(args.seeds)]
    gains, tune_lines = tune(args, out)
    sets = [*MOMENT_SETS, "photometric"]
    n_ff = args.runs * args.seeds
    md = [
        START,
        "## Textured scenes (a poster larger than the view)",
        "",
        f"Generated by `python scripts/scene_report.py --runs {args.runs} --seeds {args.seeds} "
        f"--tune-runs {args.tune_runs} --arm-runs {args.arm_runs} --noise-runs "
        f"{args.noise_runs} --grid {args.grid} --seed {args.seed}` on a 2-core CPU (from "
        "nothing it took {from_nothing} min; the last invocation {elapsed} s, reading back "
        "the sweeps earlier ones had run); every number below was printed by that run. The "
        "poster `scenarios/images/poster.png` printed 1.2 x 0.9 m, the goal 0.5 m in front "
        "of its centre; starts uniform in a box about the goal. Weighted moments: "
        "`target.weight` band 0.75, inset 2 px. Every set runs at its operating point: "
        "`photometric` as its authors run it (the reference library's example, "
        "docs/scenes.md), each moment set with `L^` mean at the gain tuned below. Every run "
        "stops by legvs's rules (features at `s*`, the stagnation rule, docs/statuses.md) "
        f"or at the goal pose (1 mm / 0.1 deg), or after {MAX_ITERATIONS} iterations "
        "(moments, 50 s) / 600 (photometric, 24 s). *Converged*: the run ended within the "
        "goal tolerance 1 mm / 0.1 deg, with its 95 % Wilson interval; iterations "
        "(simulated seconds) to the goal, from the start to where the pose entered the "
        "tolerance for good, and final errors over the converged runs. Method and "
        "derivations: docs/scenes.md, docs/derivations.md section 7.",
        "",
        "### Tuning (free-flying)",
        "",
        f"Seed {args.seed + 1000} (not a seed of the tables below), {args.tune_runs} starts "
        "in each box a gain: runs converged and their median iterations to the goal. The "
        "chosen gain converges the most runs, then in the fewest iterations.",
        "",
        *tune_lines,
        "",
    ]
    if "ff" not in skip:
        for box, (tr, rr) in BOXES.items():
            lines = [HEAD, RULE]
            by_set: dict[str, list] = {}
            for f in sets:
                spec, extra, label, hz = law(f, gains)
                rows = seeded(scenario("sim_scene.yaml", box, extra), out / f"ff-{box}-{f}",
                              args.runs, spec, seeds, args.workers)  # fmt: skip
                lines.append(row(f, label, rows, hz))
                by_set[f] = rows
            md += [f"### Free-flying camera (320x240), box {box}: +-{tr} m, +-{rr} deg", ""]
            md += [f"{n_ff} starts a set: {args.seeds} seeds x {args.runs}.", "", *lines, ""]
            md += [verdict(by_set), ""]
            print("\n".join(lines), flush=True)
    if "arm" not in skip:
        tr, rr = BOXES["narrow"]
        lines = [HEAD, RULE]
        agree = [
            "| set | starts | same outcome (converged or not) | same status | "
            "largest final-pose gap where both converged [mm] |",
            "|---|---|---|---|---|",
        ]
        differences: list[str] = []
        by_arm: dict[str, list] = {}
        for f in sets:
            spec, extra, label, hz = law(f, gains)
            arm = seeded(scenario("scene.yaml", "narrow", extra), out / f"arm-narrow-{f}",
                         args.arm_runs, spec, seeds, args.workers)  # fmt: skip
            lines.append(row(f, label, arm, hz))
            by_arm[f] = arm
            # the same starts on the free-flying camera with the arm's camera (640x480)
            ff = seeded(scenario("sim_scene.yaml", "narrow", ["camera.resolution=[640, 480]",
                                                              *extra]),
                        out / f"ff-narrow-640-{f}", args.arm_runs, spec, seeds,
                        args.workers)  # fmt: skip
            a = {(r["seed"], str(r["run"])): r for r in arm}
            b = {(r["seed"], str(r["run"])): r for r in ff}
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
        n_arm = args.arm_runs * args.seeds
        md += [f"### UR5 in MuJoCo (640x480), box narrow: +-{tr} m, +-{rr} deg", ""]
        md += [f"{n_arm} starts a set: {args.seeds} seeds x {args.arm_runs}; the gains tuned "
               "on the free-flying camera.", "", *_thin(n_arm, "starts"), *lines, "",
               verdict(by_arm), ""]  # fmt: skip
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
        print("\n".join([*lines, "", *agree]), flush=True)
    if "noise" not in skip:
        lines = [HEAD.replace("| law |", "| law | condition |"), RULE + "---|"]
        noise_sets = [f for f in sets if f != "geometric"]
        for label, cond in (
            ("grey noise sigma 2", ["noise.frame_sigma=2.0"]),
            ("grey noise sigma 5", ["noise.frame_sigma=5.0"]),
            ("lighting gain 1.2, offset -10", ["noise.lighting=[1.2, -10.0]"]),
        ):
            name = label.split(",")[0].replace(" ", "-")
            for f in noise_sets:
                spec, extra, law_label, hz = law(f, gains)
                rows = seeded(scenario("sim_scene.yaml", "narrow", [*extra, *cond]),
                              out / f"ff-{name}-{f}", args.noise_runs, spec, seeds,
                              args.workers)  # fmt: skip
                r = row(f, law_label, rows, hz)
                lines.append(r.replace(f"| {law_label} |", f"| {law_label} | {label} |", 1))
        n_noise = args.noise_runs * args.seeds
        md += ["### Grey-level noise and a lighting change (free-flying, box narrow)", ""]
        md += [f"{n_noise} starts a cell: {args.seeds} seeds x {args.noise_runs}.", "",
               *_thin(n_noise, "starts"), *lines, ""]  # fmt: skip
        print("\n".join(lines), flush=True)
    if "basin" not in skip:
        plan = BasinPlan(("tx:pitch", "tz:yaw"), args.grid, 0, 1, 2.0)
        bsets = ["legendre", "tchebichef", "photometric"]
        rows_all: list = []
        figs: list[Path] = []
        sc = None
        for f in bsets:
            spec, extra, _, _ = law(f, gains)
            sc = scenario("sim_scene.yaml", "narrow", extra)
            d = out / f"basin-{f}"
            rows = run_basin(sc, d, [spec], plan, args.workers)
            rows_all += [{**r, "features": f} for r in rows]
            for p in sorted(d.glob("basin-*.png")):
                figs.append(p)
        s = summarize_basin(rows_all, basin_cells(sc, plan), bsets, plan)
        md += [
            "### Basin maps (free-flying)",
            "",
            f"Slices tx:pitch and tz:yaw over +-2 x the narrow box, {args.grid} x {args.grid} "
            "cells (the four other offsets 0), each set at its operating point:",
            "",
            *_thin(args.grid**2, "cells per slice"),
            basin_summary_markdown(s),
            "",
        ]
        shown = [f"scene-{p.parent.name.removeprefix('basin-')}-{p.name}" for p in figs]
        md.append("Figures: " + ", ".join(f"`figures/{n}`" for n in shown) + ".")
        md.append("")
        print(basin_summary_markdown(s), flush=True)
        if not args.no_docs:
            for old in (ROOT / "reports" / "figures").glob("scene-basin-*.png"):
                old.unlink()
            for p, n in zip(figs, shown, strict=True):
                shutil.copy(p, ROOT / "reports" / "figures" / n)
            dd = ROOT / "reports" / "results-data" / "scene-basin"
            dd.mkdir(parents=True, exist_ok=True)
            (dd / "summary.json").write_text(json.dumps(s, indent=1) + "\n")
            (dd / "summary.md").write_text(basin_summary_markdown(s))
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
