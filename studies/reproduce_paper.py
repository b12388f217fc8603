"""Reproduce Tamtsia et al. (2012) and measure its three claims -> reports/RESULTS.md.

    python scripts/reproduce_paper.py [--quick] [--runs 100] [--workers 2] [--out docs]

1. Figs. 2-5: free-flying camera, square and quadrilateral, s_lambda vs s_m, 0.5 px noise.
2. Figs. 6-9: ER1 and ER2 on the MuJoCo UR5 (rendered images), both sets.
3. Eq. (30): L* of each set at the desired pose for both targets, next to the paper's.
4. Noise robustness: sigma in {0, 0.25, 0.5, 1, 2} px x N random starts per cell
   (``legvs sweep`` machinery), convergence rate, final pose errors, velocity noise.
5. A verdict for each claim, from fixed rules stated in the report.

Every number in reports/RESULTS.md is computed by this script in the same run. ``--quick``
uses 8 random starts per cell (same code path) and finishes in a few minutes.
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from legvs import (
    DEFAULT_INTRINSICS,
    TARGETS,
    LegvsError,
    PointsTarget,
    Trajectory,
    desired_state,
    load_scenario,
    make_feature_set,
    parse_feature_spec,
    plot_comparison,
    plot_run,
    prepare,
    rate_text,
    read_sweep_rows,
    run_sweep,
    scenario_from_mapping,
    simulate,
    summarize_sweep,
    sweep_summary_markdown,
    use_gl,
)
from studies.paper import exponential_deviation, file_stem, noise_scenario

ROOT = Path(__file__).resolve().parents[1]
#: s_lambda (the package's corrected Legendre set), the paper's s_m for non-symmetric
#: targets (Px, Py invariants) and the literature's choice for point sets (order-5
#: invariants, Tahri & Chaumette 2005, the package's default for points).
PXPY = "geometric:invariants=pxpy"
SETS = ("legendre", PXPY, "geometric")
#: The noise sweep also runs the paper's formulas taken literally, for the record.
SWEEP_SETS = (*SETS, "legendre-paper")
NOISES = (0.0, 0.25, 0.5, 1.0, 2.0)
#: The paper's eq. (30) (its numbers, as printed), for the comparison table.
PAPER_EQ30 = {
    "legendre": np.array([
        [-1, 0, 0, 0, -0.5, 0], [0, -1, 0, 0.5, 0, 0], [0, 0, -1, 0, 0, 0],
        [0, 0, 0, 0.10, -0.10, 0], [0, 0, 0, -0.02, 0.02, 0], [0, 0, 0, 0.23, 0.24, -2],
    ]),
    "geometric": np.array([
        [-1, 0, 0, 0, -0.5, 0], [0, -1, 0, 0.5, 0, 0], [0, 0, -1, 0, 0, 0],
        [0, 0, 0, 0.10, 0, 0], [0, 0, 0, 0, 0.10, 0], [0, 0, 0, 0, 0, -1],
    ]),
}  # fmt: skip


def matrix_block(L: np.ndarray) -> list[str]:
    return ["```", *("  ".join(f"{v:8.3f}" for v in row) for row in L), "```"]


def _shown(path: Path) -> str:
    """``path`` relative to the repository where it lies inside it (report text)."""
    try:
        return str(Path(path).resolve().relative_to(ROOT))
    except ValueError:
        return str(path)


#: The header of :func:`run_pair`'s rows (sections 1 and 2).
RUN_TABLE = [
    "| run | set | status | iterations | to the goal [it / s] | final translation [mm] "
    "| final rotation [deg] | cond(L^) | dev |",
    "|---|---|---|---|---|---|---|---|---|",
]


def run_pair(
    scenario: Path, sets: tuple[str, ...], figures: Path, stem: str, overrides: tuple[str, ...] = ()
) -> tuple[list[str], dict[str, float]]:
    """Run one scenario with each set: per-run and comparison figures, table rows, and each
    run's deviation from the ideal exponential decrease (keyed ``"<stem>/<set>"``)."""
    runs: dict[str, Trajectory] = {}
    rows = []
    devs = {}
    for name in sets:
        set_name, options = parse_feature_spec(name)
        sc = load_scenario(
            scenario,
            [*overrides, f"features.set={set_name}", f"features.options={json.dumps(options)}"],
        )
        try:
            exp = prepare(sc, _shown(scenario))
            tr, limits = simulate(exp), exp.plan.joint_limits
        except LegvsError as exc:
            # the whole message, with the scenario named as in the repository: a report
            # must read the same on every machine
            message = str(exc).replace("|", "\\|")
            rows.append(f"| {stem} | {name} | undefined | - | - | - | - | - | {message} |")
            continue
        runs[name] = tr
        devs[f"{stem}/{name}"] = exponential_deviation(tr, sc.control.gain)
        plot_run(tr, figures / f"{stem}-{file_stem(name)}", f"{stem}: {name}", limits, ("png",))
        s = tr.summary()
        to_goal = (
            "-"
            if s["goal_iteration"] is None
            else f"{s['goal_iteration']} / {s['goal_time_s']:.3g} s"
        )
        rows.append(
            f"| {stem} | {name} | {s['status']} | {s['iterations']} | {to_goal} | "
            f"{s['final_translation_error_m'] * 1e3:.3g} | {s['final_rotation_error_deg']:.3g} | "
            f"{s['min_condition_number']:.3g}..{s['max_condition_number']:.3g} | "
            f"{devs[f'{stem}/{name}']:.3f} |"
        )
        print(rows[-1], flush=True)
    if len(runs) > 1:
        plot_comparison(
            runs, figures / f"{stem}-comparison", f"{stem}: " + " vs ".join(runs), ("png",)
        )
    return rows, devs


def section_simulations(figures: Path) -> tuple[list[str], dict[str, float]]:
    out = [
        "## 1. Simulations (Figs. 2-5): free-flying camera, 0.5 px image noise",
        "",
        "`scenarios/sim_square.yaml` and `scenarios/sim_quad.yaml` (ER2-like start, the "
        "paper's law: gain 0.5, L^ mean; each scenario's pose stop, capped at the goal "
        "tolerance 1 mm / 0.1 deg). *To the goal*: the iteration (and simulated time) from "
        "which the pose stayed within the goal tolerance. `dev` is the largest deviation of "
        "the feature errors from the ideal decoupled exponential `e(0) exp(-0.5 t)`, relative "
        "to `|e(0)|` (0 = ideal).",
        "",
        *RUN_TABLE,
    ]
    devs: dict[str, float] = {}
    # The last one without noise, for claim 1 (the shape of the decrease).
    for stem, f, overrides in (
        ("sim-square", "sim_square.yaml", ()),
        ("sim-quad", "sim_quad.yaml", ()),
        ("sim-quad-noise-free", "sim_quad.yaml", ("noise.pixel_sigma=0",)),
    ):
        rows, d = run_pair(ROOT / "scenarios" / f, SETS, figures, stem, overrides)
        out += rows
        devs.update(d)
    out += [
        "",
        "Figures: `figures/sim-*-comparison.png` (overlays), `figures/sim-*-<set>.png` "
        "(velocities, feature errors, image trajectories).",
        "",
    ]
    return out, devs


def section_arm(figures: Path) -> tuple[list[str], dict[str, float]]:
    out = [
        "## 2. Experiments ER1, ER2 (Figs. 6-9): MuJoCo UR5, rendered 640x480 images",
        "",
        "`scenarios/er1.yaml`, `scenarios/er2.yaml`: quadrilateral of four 2 cm dots, gain 0.5, "
        "L^ mean, OpenCV centroids, Pinocchio joint velocities, simulated arm dynamics.",
        "",
        *RUN_TABLE,
    ]
    devs: dict[str, float] = {}
    for stem in ("er1", "er2"):
        rows, d = run_pair(ROOT / "scenarios" / f"{stem}.yaml", SETS, figures, stem)
        out += rows
        devs.update(d)
    # Not in the paper: the same arm with a filled non-symmetric polygon (dense moments).
    rows, _ = run_pair(ROOT / "scenarios" / "region.yaml", SETS, figures, "region")
    out += rows
    out += [
        "",
        "The `region` rows (not in the paper) use `scenarios/region.yaml`, a filled "
        "non-symmetric pentagon printed as a texture and measured by grey-level moments "
        "(reports/dense-targets.md). Every arm run stops where its error stops decreasing "
        "(the stagnation rule) or at `s*`, and is `converged` within the goal tolerance "
        "1 mm / 0.1 deg (docs/statuses.md). Figures: "
        "`figures/er1-comparison.png`, `figures/er2-comparison.png`, "
        "`figures/region-comparison.png` and the per-set figures (with image trajectories "
        "and joints against their limits).",
        "",
    ]
    return out, devs


def section_eq30() -> list[str]:
    out = [
        "## 3. Eq. (30): L* at the desired pose",
        "",
        "Parallel, Z* = 0.5 m, target centred, discrete moments; columns vx vy vz wx wy wz. "
        "The paper prints one matrix per set without saying which target.",
        "",
    ]
    for tname, pts in TARGETS.items():
        for name in SETS:
            set_name, options = parse_feature_spec(name)
            try:
                features = make_feature_set(set_name, options)
                goal = desired_state(features, PointsTarget(pts), DEFAULT_INTRINSICS)
            except LegvsError as exc:
                out += [f"### {name}, {tname}: undefined", "", f"{exc}", ""]
                continue
            sv = np.linalg.svd(goal.L_star, compute_uv=False)
            rank = int(np.sum(sv > 1e-8 * sv[0]))
            out += [
                f"### {name}, {tname}: features {list(goal.features.names())}, rank {rank}, "
                f"condition number {sv[0] / sv[-1]:.3g}",
                "",
                "computed:",
                *matrix_block(goal.L_star),
                "",
                "paper:",
                *matrix_block(PAPER_EQ30[set_name]),
                "",
            ]
    out += [
        "Differences, and why:",
        "- Rows xn, yn, an agree (-1 on the diagonal, +-Z* = 0.5 coupling to the rotations "
        "for a centred target) up to the coupling terms the paper rounds away.",
        "- `r1`, `r2` (legendre): zero in vx, vy, vz, wz as in the paper (translation, scale "
        "and rotation invariance); their wx, wy entries differ in value because the paper's "
        "normalization is not recoverable from its text (docs/paper-errata.md), and the "
        "package's own shifted, scale-normalized definition gives other magnitudes.",
        "- Orientation row: the paper's -2 in wz for beta matches neither alpha (-1) nor, for "
        "the square, theta4 (-1): the package takes an angle of the target, whose wz entry "
        "is -1 by construction.",
        "- geometric on the square: alpha is undefined (isotropic second-order tensor), so "
        "no L* exists; the paper's s_m with sx, sy gives a matrix only if its angle is taken "
        "from elsewhere.",
        "",
    ]
    return out


def timed_sweep(
    sc: Any, folder: Path, runs: int, sets: tuple[str, ...], noises: tuple[float, ...], workers: int
) -> tuple[list[dict[str, Any]], dict[str, Any], int]:
    """``sweep.run_sweep`` into ``folder`` (seed 2012): its rows, its ``timing.json`` record
    and how many rows this call computed. Rows already on disk are reused (resume); the
    cost of computing them stays on record in ``timing.json``."""
    before = len(read_sweep_rows(folder / "sweep.csv"))
    t0 = time.perf_counter()
    rows = run_sweep(sc, folder, runs, sets, noises, seed=2012, workers=workers)
    timing_path = folder / "timing.json"
    timing = json.loads(timing_path.read_text()) if timing_path.exists() else {}
    computed = len(read_sweep_rows(folder / "sweep.csv")) - before
    if computed:
        timing = {
            "rows": timing.get("rows", 0) + computed,
            "seconds": timing.get("seconds", 0.0) + time.perf_counter() - t0,
        }
        timing_path.write_text(json.dumps(timing) + "\n")
    return rows, timing, computed


def section_noise(
    runs: int, workers: int, data_dir: Path, figures: Path
) -> tuple[list[str], dict[str, list[dict[str, Any]]], float]:
    out = [
        "## 4. Noise robustness (free-flying camera)",
        "",
        f"{runs} random starts per cell (start: 0.1 m back from the goal, plus uniform offsets "
        "within +-(0.1, 0.1, 0.2) m and +-(15, 10, 30) deg; the same starts for every set and "
        "noise level), 600 iterations (20 s at 30 Hz, the paper's law: gain 0.5, L^ mean) "
        "with no early stop (`feature_tol` 1e-12, no stagnation rule): 10 time constants, so "
        "the slowest run has settled. Converged: final error < 5 mm and < 0.5 deg (this "
        "study's goal tolerance, `sweep.success_*`). "
        "Iterations to the goal: from the start to where the pose entered that tolerance for "
        "good, over the converged runs. Velocity noise: norm of the standard deviation of "
        "the commanded v and w over the last 20% of the run. Table rows: `sweep.csv` in the "
        "data folder, one per run.",
        "",
    ]
    summaries = {}
    reused = 0.0  # compute time of rows taken from disk, not spent in this invocation
    for target in ("square", "quadrilateral"):
        sc = scenario_from_mapping(noise_scenario(target, 600), f"noise-{target}")
        folder = data_dir / f"noise-{target}"
        rows, timing, computed = timed_sweep(sc, folder, runs, SWEEP_SETS, NOISES, workers)
        if not computed:
            reused += timing.get("seconds", 0.0)
        summaries[target] = summarize_sweep(rows)
        out += [
            f"### {target}",
            "",
            f"{len(rows)} runs; computing the {timing.get('rows', 0)} rows of "
            f"`results-data/noise-{target}/sweep.csv` took {timing.get('seconds', 0):.0f} s "
            f"with {workers} workers ({computed} of them in this invocation).",
            "",
            sweep_summary_markdown(summaries[target]),
        ]
        print(f"noise sweep {target}: {len(rows)} rows", flush=True)
    fig, axs = plt.subplots(1, 4, figsize=(11, 2.8))
    for k, (target, summ) in enumerate(summaries.items()):
        for j, name in enumerate(SWEEP_SETS):
            cells = [s for s in summ if s["features"] == name]
            if not cells or all(s["median_translation_error_m"] is None for s in cells):
                continue
            x = [s["noise_px"] for s in cells]
            style = dict(
                color=f"C{j}", ls="-" if k else "--", marker="o", ms=3, label=f"{name}, {target}"
            )
            axs[0].plot(x, [100 * s["convergence_rate"] for s in cells], **style)
            axs[1].plot(
                x, [1e3 * (s["median_translation_error_m"] or np.nan) for s in cells], **style
            )
            axs[2].plot(
                x, [1e3 * (s["median_velocity_noise_linear_m_s"] or np.nan) for s in cells], **style
            )
            axs[3].plot(
                x,
                [1e3 * (s["median_velocity_noise_angular_rad_s"] or np.nan) for s in cells],
                **style,
            )
    for ax, lab in zip(
        axs,
        (
            "converged [%]",
            "median final translation [mm]",
            "velocity noise |sd v| [mm/s]",
            "velocity noise |sd w| [mrad/s]",
        ),
        strict=True,
    ):
        ax.set(xlabel="pixel noise sigma [px]", ylabel=lab)
    for ax in axs[1:]:
        ax.set_yscale("log")
    axs[0].legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(figures / "noise-robustness.png", dpi=150)
    plt.close(fig)
    out += ["![noise robustness](figures/noise-robustness.png)", ""]
    return out, summaries, reused


def fmt(v: float | None) -> str:
    return "n/a" if v is None else f"{v:.3g}"


def converged(c: dict[str, Any] | None) -> str:
    """A summary cell's convergence rate with its 95 % Wilson interval: ``"98 % [93-99]"``."""
    if c is None:
        return "n/a"
    # convergence_rate is the unrounded converged / runs of sweep.summarize
    return rate_text(round(c["convergence_rate"] * c["runs"]), c["runs"])


def paper_literal(noise: dict[str, list[dict[str, Any]]]) -> str:
    parts = []
    for target, summ in noise.items():
        c = next(
            (s for s in summ if s["features"] == "legendre-paper" and s["noise_px"] == 0), None
        )
        if c is not None:
            parts.append(
                f"{converged(c)} converged on the {target} without noise (statuses {c['statuses']})"
            )
    return "; ".join(parts) or "not run"


#: The medians compared by the noise-robustness rule (claim 3).
NOISE_METRICS = (
    "median_translation_error_m",
    "median_rotation_error_deg",
    "median_velocity_noise_linear_m_s",
    "median_velocity_noise_angular_rad_s",
)


def noise_claim(
    summ: list[dict[str, Any]], sigmas: tuple[float, ...], label: str
) -> tuple[str, list[str], list[str]]:
    """Claim 3's rule on one target: at every noise level in ``sigmas``, legendre has lower
    median final translation and rotation errors and velocity noise than a geometric set,
    and a convergence rate at least as high; checked against ``PXPY`` and ``geometric``.

    Returns the verdict, the ratio sentences and one detail line per (set, level).
    """

    def cell(name: str, sigma: float) -> dict[str, Any] | None:
        return next((c for c in summ if c["features"] == name and c["noise_px"] == sigma), None)

    beaten, detail, ratios = {}, [], []
    for geo in (PXPY, "geometric"):
        wins_all = True
        r_t, r_v = [], []
        for sigma in sigmas:
            lq, gq = cell("legendre", sigma), cell(geo, sigma)
            if lq is None or gq is None:
                continue
            wins = [
                lq[m] is not None and gq[m] is not None and lq[m] < gq[m] for m in NOISE_METRICS
            ]
            wins.append(lq["convergence_rate"] >= gq["convergence_rate"])
            wins_all &= all(wins)
            detail.append(
                f"vs {geo} at {label} {sigma:g}: "
                + ", ".join(
                    f"{m.replace('median_', '')} {fmt(lq[m])} vs {fmt(gq[m])}"
                    for m in NOISE_METRICS
                )
                + f", converged {converged(lq)} vs {converged(gq)} "
                f"({'better' if all(wins) else 'not better'})"
            )
            if gq["median_translation_error_m"] and lq["median_translation_error_m"]:
                r_t.append(lq["median_translation_error_m"] / gq["median_translation_error_m"])
                r_v.append(
                    lq["median_velocity_noise_linear_m_s"] / gq["median_velocity_noise_linear_m_s"]
                )
        beaten[geo] = wins_all
        if r_t:
            ratios.append(
                f"against `{geo}`, legendre's median final translation error is "
                f"{min(r_t):.2f}-{max(r_t):.2f} times, and its linear velocity noise "
                f"{min(r_v):.2f}-{max(r_v):.2f} times, the geometric set's"
            )
    verdict = (
        "supported"
        if all(beaten.values())
        else "not supported"
        if not any(beaten.values())
        else "supported only against "
        + ", ".join(g for g, b in beaten.items() if b)
        + " (not against "
        + ", ".join(g for g, b in beaten.items() if not b)
        + ")"
    )
    return verdict, ratios, detail


def verdicts(
    devs: dict[str, float],
    noise: dict[str, list[dict[str, Any]]],
    dense: dict[str, list[dict[str, Any]]] | None = None,
) -> list[str]:
    def cell(target: str, name: str, sigma: float) -> dict[str, Any] | None:
        return next(
            (s for s in noise[target] if s["features"] == name and s["noise_px"] == sigma), None
        )

    out = [
        "## Verdicts",
        "",
        "`s_lambda` below is the package's `legendre` set: the paper's features with its "
        "formulas corrected (docs/paper-errata.md, docs/features.md). The paper's formulas "
        "taken literally (`legendre-paper`) are in the noise tables: " + paper_literal(noise) + ".",
        "",
    ]
    # Claim 1: same exponential, decoupled decrease.
    keys = [k for k in devs if "noise-free" in k or k.startswith("er")]
    lines = ", ".join(f"{k} {devs[k]:.3f}" for k in sorted(keys))
    leg = [devs[k] for k in keys if k.endswith("/legendre")]
    geo = [devs[k] for k in keys if "/geometric" in k]
    both = all(d < 0.1 for d in leg + geo)
    c1 = (
        "supported"
        if both and leg
        else "supported only for legendre"
        if leg and all(d < 0.1 for d in leg)
        else "not supported"
    )
    out += [
        f"**Claim 1 — s_lambda gives the same exponential, decoupled decrease as s_m: "
        f"{c1}.** Rule: every noise-free run (sections 1-2) of both sets deviates from "
        f"`e(0) exp(-lambda t)` by less than 10% of |e(0)|. Measured dev: {lines}.",
        "",
    ]
    # Claim 2: works for symmetric targets where geometric invariants fail.
    leg0, geo0 = cell("square", "legendre", 0.0), cell("square", "geometric", 0.0)
    lr = leg0["convergence_rate"] if leg0 else 0.0
    gr = geo0["convergence_rate"] if geo0 else 0.0
    gstat = geo0["statuses"] if geo0 else {}
    c2 = "supported" if lr >= 0.95 and gr < lr else "not supported"
    out += [
        f"**Claim 2 — s_lambda works for the symmetric square where the geometric set "
        f"fails: {c2}.** Rule: legendre converges from >= 95% of the noise-free random "
        f"starts on the square and geometric from fewer. Measured (section 4, square, "
        f"sigma 0): legendre {converged(leg0)}, geometric {converged(geo0)} (statuses "
        f"{gstat}). The package's legendre set needs an order-4 angle (theta4) for this; "
        f"the paper's own beta cannot orient the square (docs/features.md).",
        "",
    ]
    # Claim 3: more robust to image noise (quadrilateral, where every set is defined).
    c3, ratios, detail = noise_claim(noise["quadrilateral"], NOISES[1:], "sigma")
    out += [
        f"**Claim 3 — s_lambda is more robust to image noise than s_m: {c3}.** Rule: on "
        "the quadrilateral (the target where every set is defined), at every sigma > 0, "
        "legendre has lower median final translation and rotation errors and lower median "
        "velocity noise (linear and angular) than the geometric set, and a convergence "
        f"rate at least as high; checked against the paper's s_m (`{PXPY}`) and against "
        "the order-5 invariants (`geometric`). Over sigma > 0, " + "; ".join(ratios) + ". "
        "Measured (legendre vs geometric):",
        "",
        *(f"- {d}" for d in detail),
        "",
    ]
    for target, summ in (dense or {}).items():
        c3d, ratios, detail = noise_claim(summ, FRAME_NOISES[1:], "frame sigma")
        out += [
            f"**Claim 3 on a dense target, {DENSE_TARGETS[target][0]}, with grey-level frame "
            f"noise: {c3d}.** Same rule, at every frame sigma > 0 (section 6). Over frame "
            "sigma > 0, " + ("; ".join(ratios) or "no comparable cell") + ". Measured:",
            "",
            *(f"- {d}" for d in detail),
            "",
        ]
    return out


#: Dense targets of the frame-noise study: (description, ``target`` mapping); the shapes
#: of scenarios/region.yaml and scenarios/texture.yaml.
DENSE_TARGETS = {
    "region": (
        "the pentagon of `region.yaml` (binary ink)",
        {"shape": "custom", "kind": "region",
         "points": [[-0.12, 0.08], [0.1, 0.05], [0.15, -0.1], [0.0, -0.02], [-0.1, -0.12]]},
    ),
    "texture": (
        "the grey-level image of `texture.yaml`",
        {"shape": "image", "kind": "texture",
         "image": str(ROOT / "scenarios" / "images" / "blobs.png"), "width": 0.3},
    ),
}  # fmt: skip
#: Frame noise levels [grey levels of a 240 white]: a good camera to a poor one.
FRAME_NOISES = (0.0, 2.0, 4.0, 8.0)


def section_dense_noise(
    runs: int, workers: int, data_dir: Path, figures: Path
) -> tuple[list[str], dict[str, list[dict[str, Any]]], float]:
    out = [
        "## 6. Dense targets: noise robustness with grey-level frame noise (free-flying camera)",
        "",
        f"{runs} random starts per cell, the starts, iterations and success box of section 4. "
        "The camera sees a printed dense target; each frame gets i.i.d. Gaussian noise of "
        "`frame sigma` grey levels (plate white 240), measured by grey-level moments over the "
        "target's window. The free-flying camera applies this noise to the exact moments in "
        "moment space, with the distribution the measurement of a noisy frame has (window, "
        "white level from the window's border and all; `legvs/sim/frame_noise.py`, checked "
        "against the grey-level moments of noisy frames in `tests/sim/test_frame_noise.py`): "
        "`legvs sweep FILE --set noise.frame_sigma=S` on the kinematic backend. Each level "
        "is its own sweep folder (same seed, hence the same starts).",
        "",
    ]
    summaries: dict[str, list[dict[str, Any]]] = {}
    reused = 0.0
    for target, (label, spec) in DENSE_TARGETS.items():
        cells: list[dict[str, Any]] = []
        seconds = computed = 0.0
        for sigma in FRAME_NOISES:
            data = noise_scenario("quadrilateral", 600)
            data.update(name=f"dense-noise-{target}", target=spec)
            data["noise"] = {"frame_sigma": sigma}
            sc = scenario_from_mapping(data, f"dense-noise-{target}")
            folder = data_dir / f"dense-noise-{target}" / f"frame-sigma-{sigma:g}"
            rows, timing, done = timed_sweep(sc, folder, runs, SETS, (0.0,), workers)
            if not done:
                reused += timing.get("seconds", 0.0)
            seconds += timing.get("seconds", 0.0)
            computed += done
            cells += [{**c, "noise_px": sigma} for c in summarize_sweep(rows)]
            print(f"dense noise {target} sigma {sigma:g}: {len(rows)} rows", flush=True)
        cells.sort(key=lambda c: (c["features"], c["noise_px"]))
        summaries[target] = cells
        out += [
            f"### {label}",
            "",
            f"{sum(c['runs'] for c in cells)} runs; computing them took {seconds:.0f} s with "
            f"{workers} workers ({computed:.0f} of them in this invocation); rows in "
            f"`results-data/dense-noise-{target}/frame-sigma-*/sweep.csv`.",
            "",
            sweep_summary_markdown(cells, "frame noise [grey levels]"),
        ]
    fig, axs = plt.subplots(1, 3, figsize=(10, 2.8))
    for k, (target, cells) in enumerate(summaries.items()):
        for j, name in enumerate(SETS):
            cs = [c for c in cells if c["features"] == name]
            x = [c["noise_px"] for c in cs]
            style = dict(color=f"C{j}", ls="-" if k else "--", marker="o", ms=3,
                         label=f"{name}, {target}")  # fmt: skip
            axs[0].plot(x, [100 * c["convergence_rate"] for c in cs], **style)
            axs[1].plot(x, [1e3 * (c["median_translation_error_m"] or np.nan) for c in cs], **style)
            axs[2].plot(
                x, [1e3 * (c["median_velocity_noise_linear_m_s"] or np.nan) for c in cs], **style
            )
    for ax, lab in zip(
        axs,
        ("converged [%]", "median final translation [mm]", "velocity noise |sd v| [mm/s]"),
        strict=True,
    ):
        ax.set(xlabel="frame noise sigma [grey levels]", ylabel=lab)
    axs[2].legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(figures / "dense-noise-robustness.png", dpi=150)
    plt.close(fig)
    out += ["![dense noise robustness](figures/dense-noise-robustness.png)", ""]
    return out, summaries, reused


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="8 random starts per cell")
    ap.add_argument("--runs", type=int, default=100, help="random starts per noise cell")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=str(ROOT / "reports"), help="folder of RESULTS.md")
    args = ap.parse_args(argv)
    use_gl()  # headless MuJoCo for the arm runs
    runs = 8 if args.quick else args.runs
    out_dir = Path(args.out)
    figures = out_dir / "figures"
    data_dir = out_dir / "results-data"
    figures.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    warnings.simplefilter("ignore")
    sims, devs1 = section_simulations(figures)
    arm, devs2 = section_arm(figures)
    eq30 = section_eq30()
    noise, summaries, reused = section_noise(runs, args.workers, data_dir, figures)
    dense, dense_summaries, reused_dense = section_dense_noise(
        runs, args.workers, data_dir, figures
    )
    reused += reused_dense
    text = [
        "# Reproducing Tamtsia et al. (2012): results",
        "",
        f"Generated by `python scripts/reproduce_paper.py{' --quick' if args.quick else ''}"
        f"{'' if args.quick or args.runs == 100 else f' --runs {args.runs}'}` in "
        f"{{elapsed}} on a 2-core CPU{{reused}}; every number below was printed by that run. "
        "The paper's claims are hypotheses; the verdicts follow fixed rules stated with them.",
        "",
        *verdicts({**devs1, **devs2}, summaries, dense_summaries),
        *sims,
        *arm,
        *eq30,
        *noise,
        *dense,
    ]
    seconds = time.perf_counter() - t0
    elapsed = f"{seconds:.0f} s"
    note = (
        f" (the noise-sweep rows already in `results-data/` were reused; with their recorded "
        f"compute time a run from scratch takes about {seconds + reused:.0f} s)"
        if reused
        else ""
    )
    body = "\n".join(text).replace("{elapsed}", elapsed).replace("{reused}", note)
    path = out_dir / "RESULTS.md"
    previous = path.read_text() if path.exists() else ""
    # keep the sections other scripts write: basin_report.py's and scene_report.py's
    for name in ("basin", "scenes"):
        start, end = f"<!-- {name}:start -->", f"<!-- {name}:end -->"
        if start in previous and end in previous:
            body += "\n\n" + previous[previous.index(start) : previous.index(end) + len(end)]
    path.write_text(body + "\n")
    print(f"wrote {out_dir / 'RESULTS.md'} in {elapsed}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
