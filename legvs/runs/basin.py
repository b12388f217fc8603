"""``legvs basin``: where each feature set converges (basins of attraction).

The start space is 6-D: the offsets ``(tx, ty, tz)`` [m] and ``(roll, pitch, yaw)`` [deg]
added to the scenario's ``start.translation`` / ``start.rpy_deg`` (the offsets of
:func:`legvs.targets.offset_pose`: an orbit about the target centroid, then a translation
along the camera axes). Two kinds of cells:

- **slices**: a ``grid x grid`` lattice over two axes, e.g. ``tx:pitch`` (translation x vs
  rotation about y), ``tz:yaw`` (depth vs rotation about the optical axis), ``roll:pitch``;
  each axis spans ``+- scale x`` the scenario's sweep range (``sweep.translation_range``,
  ``sweep.rotation_range_deg``), the four other offsets are 0;
- **rings**: ``ring_runs`` random starts at each normalized radius
  ``r = k / rings`` (``k = 1..rings``): ``offset = scale x r x u x range`` with ``u`` uniform
  on the unit sphere of R^6 (``r = 1`` touches the faces of the sweep box), seeded by
  ``SeedSequence([seed, cell])``.

Every cell runs with every feature set, noise-free, and is classified by its status
(docs/statuses.md): ``converged`` means the goal *pose* was reached; starts from which the
target is not in view are ``undefined`` (not run). Rows go to ``basin.csv`` in the format of
``sweep.csv`` (the same machinery: one row per cell as soon as it ends, resumable, batched
on the kinematic backend, processes or Dask), with ``basin.json`` holding the scenario and
the plan (to refuse mixing two different maps). Outputs: ``basin-<slice>.png`` (status heat
maps, one panel per set), ``rings.png`` (convergence rate against the radius), and
``summary.md`` / ``summary.json``.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from legvs.core.stats import wilson_interval
from legvs.errors import InputError, is_number, quote
from legvs.features.registry import parse_feature_spec
from legvs.runs import jobs

if TYPE_CHECKING:
    from legvs.scenario.spec import Scenario

#: Where runs execute (as ``legvs sweep``).
EXECUTORS: tuple[str, ...] = ("processes", "dask")

AXES: tuple[str, ...] = ("tx", "ty", "tz", "roll", "pitch", "yaw")
UNITS = {"tx": "mm", "ty": "mm", "tz": "mm", "roll": "deg", "pitch": "deg", "yaw": "deg"}
DEFAULT_SLICES: tuple[str, ...] = ("tx:pitch", "tz:yaw", "roll:pitch")

#: Heat-map colour of each status (and the order of the legend).
STATUS_COLORS: dict[str, str] = {
    "converged": "#2ca02c",
    "near_goal": "#98df8a",
    "false_equilibrium": "#d62728",
    "stalled": "#8c564b",
    "max_iterations": "#ff7f0e",
    "target_lost": "#7f7f7f",
    "diverged": "#9467bd",
    "undefined": "#f0f0f0",
    "other": "#000000",
}


#: Bounds of a plan: cells per slice axis, radii, starts per radius, and the half-width in
#: sweep ranges (the scenario's ranges are bounded too, so that every axis of a figure spans
#: at most +-100 x 100 m or +-100 x 180 deg: finite numbers that a figure can draw).
MAX_GRID, MAX_RINGS, MAX_RING_RUNS, MAX_SCALE = 201, 100, 10_000, 100.0


@dataclass(frozen=True)
class BasinPlan:
    """What a basin map covers.

    Attributes:
        slices: Axis pairs ``"a:b"`` with ``a, b`` in :data:`AXES`.
        grid: Cells per axis of a slice (odd puts a cell on the start).
        rings: Number of radii; ring_runs: random starts per radius.
        scale: Half-width of each axis in units of the scenario's sweep ranges.
        seed: Seed of the ring starts.
    """

    slices: tuple[str, ...] = DEFAULT_SLICES
    grid: int = 21
    rings: int = 10
    ring_runs: int = 50
    scale: float = 1.0
    seed: int = 0

    def __post_init__(self) -> None:
        for s in self.slices:
            a, sep, b = s.partition(":")
            if not sep or a not in AXES or b not in AXES or a == b:
                raise InputError(
                    f"--slices: expected pairs AXIS:AXIS of two different axes in "
                    f"{list(AXES)}, got {s!r}"
                )
        for key, v, lo, hi in (
            ("--grid", self.grid, 2, MAX_GRID),
            ("--rings", self.rings, 0, MAX_RINGS),
            ("--ring-runs", self.ring_runs, 1, MAX_RING_RUNS),
        ):
            if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
                raise InputError(f"{key}: expected an integer in [{lo}, {hi}], got {quote(v)}")
        if not (is_number(self.scale) and 0 < self.scale <= MAX_SCALE):
            raise InputError(
                f"--scale: expected a number in (0, {MAX_SCALE:g}], got {quote(self.scale)}"
            )


@dataclass(frozen=True)
class Cell:
    """One start of a basin map: its run index, where it belongs, and its 6-D offset."""

    run: int
    kind: str  # "slice" or "ring"
    name: str  # the slice "a:b", or "ring"
    i: int  # grid column (slice) or ring index 1..rings
    j: int  # grid row (slice) or draw index in the ring
    offset: tuple[float, ...]  # (tx, ty, tz [m], roll, pitch, yaw [deg])


def half_widths(sc: Scenario, scale: float) -> np.ndarray:
    """``(6,)`` half-width of each axis: ``scale x`` the sweep ranges [m, deg]."""

    return scale * np.r_[sc.sweep.translation_range, sc.sweep.rotation_range_deg]


def cells(sc: Scenario, plan: BasinPlan) -> list[Cell]:
    """Every cell of the map, numbered in a fixed order (slices, then rings)."""

    hw = half_widths(sc, plan.scale)
    out: list[Cell] = []
    axis = np.linspace(-1.0, 1.0, plan.grid)
    for name in plan.slices:
        a, b = (AXES.index(x) for x in name.split(":"))
        for j, yb in enumerate(axis):
            for i, xa in enumerate(axis):
                off = np.zeros(6)
                off[a], off[b] = xa * hw[a], yb * hw[b]
                out.append(Cell(len(out), "slice", name, i, j, tuple(map(float, off))))
    for k in range(1, plan.rings + 1):
        r = k / plan.rings
        for j in range(plan.ring_runs):
            rng = np.random.default_rng(jobs.run_seed(plan.seed, len(out)))
            u = rng.normal(size=6)
            off = r * hw * u / np.linalg.norm(u)
            out.append(Cell(len(out), "ring", "ring", k, j, tuple(map(float, off))))
    return out


def _job(sc: Scenario, cell: Cell, features: str) -> jobs.Job:
    t = tuple(float(x) for x in np.add(sc.start.translation, cell.offset[:3]))
    r = tuple(float(x) for x in np.add(sc.start.rpy_deg, cell.offset[3:]))
    return jobs.Job(sc, cell.run, 0, features, 0.0, t, r, redraw=False)  # a cell is its start


def run_basin(
    sc: Scenario,
    out: Path,
    features: Sequence[str] = ("legendre", "geometric"),
    plan: BasinPlan | None = None,
    workers: int = 2,
    executor: str = "processes",
    scheduler: str | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[dict[str, Any]]:
    """Run (or resume) a basin map into ``out``; returns its rows (sorted), writes figures.

    Raises:
        InputError: a bad feature set, executor or plan, or an ``out`` folder holding
            another map.
    """
    from legvs.runs import sweep
    from legvs.scenario.spec import from_mapping, recorded_mapping, to_mapping

    plan = plan or BasinPlan()
    if executor not in EXECUTORS:
        raise InputError(f"--executor: expected one of {list(EXECUTORS)}, got {executor!r}")
    hw = half_widths(sc, plan.scale)
    for axis in dict.fromkeys(x for sl in plan.slices for x in sl.split(":")):
        if not hw[AXES.index(axis)] > 0:  # a slice of no width: one start, no figure
            key = "translation_range" if UNITS[axis] == "mm" else "rotation_range_deg"
            raise InputError(
                f"sweep.{key}: expected a range > 0 along {axis} (a slice of --slices), got 0"
            )
    for spec in features:
        parse_feature_spec(spec)
    if sc.backend != "kinematic":
        raise InputError(
            f"backend: expected kinematic for a basin map (thousands of runs), got {sc.backend!r}"
        )
    data = to_mapping(sc)
    data["noise"]["pixel_sigma"] = 0.0
    sc = from_mapping(data, sc.name)
    from legvs.records import files as records
    from legvs.records.files import FolderLock

    with FolderLock(out, "basin folder"):  # one writer
        meta = {"scenario": data, "plan": asdict(plan)}
        meta_path, table = out / "basin.json", out / "basin.csv"
        if meta_path.exists():
            old = json.loads(meta_path.read_text())
            try:
                same = from_mapping(recorded_mapping(old.get("scenario")), str(meta_path)) == sc
            except InputError:
                same = False
            if not same or old.get("plan") != json.loads(json.dumps(asdict(plan))):
                raise InputError(
                    f"{out}: expected the same scenario and plan to resume a basin map, got "
                    "different ones; use another --out"
                )
        records.write_json(meta_path, meta)
        all_cells = cells(sc, plan)
        jobs = [_job(sc, c, f) for c in all_cells for f in features]
        rows = sweep.run_table(table, jobs, executor, workers, scheduler, progress)
        wanted = {(c.run, f, 0.0) for c in all_cells for f in features}
        rows = [r for r in rows if sweep._key(r) in wanted]
        summary = summarize(rows, all_cells, features, plan)
        records.write_json(out / "summary.json", summary)
        records.write_text(out / "summary.md", summary_markdown(summary))
        draw(rows, all_cells, features, plan, half_widths(sc, plan.scale), out, sc.name)
    return rows


def _status_of(row: dict[str, Any]) -> str:
    s = str(row["status"])
    return s if s in STATUS_COLORS else "other"


def _goal_iterations(its: list[int]) -> dict[str, float | None]:
    """Median and p95 of the iterations to the goal (None without a run that reached it)."""
    if not its:
        return {"median_goal_iteration": None, "p95_goal_iteration": None}
    return {
        "median_goal_iteration": float(np.median(its)),
        "p95_goal_iteration": float(np.percentile(its, 95)),
    }


def summarize(
    rows: list[dict[str, Any]], all_cells: list[Cell], features: Sequence[str], plan: BasinPlan
) -> dict[str, Any]:
    """Per set: status counts per slice (in-view cells) with the iterations to the goal
    (median / p95 over the cells that reached it), convergence rate per ring."""
    by = {(r["run"], r["features"]): r for r in rows}
    out: dict[str, Any] = {"plan": asdict(plan), "sets": {}}
    for f in features:
        slices: dict[str, dict[str, int]] = {}
        reached: dict[str, list[int]] = {}  # per slice: the iterations to the goal for good
        rings: list[dict[str, Any]] = []
        for c in all_cells:
            row = by.get((c.run, f))
            if row is None:
                continue
            st = _status_of(row)
            if c.kind == "slice":
                counts = slices.setdefault(c.name, {})
                counts[st] = counts.get(st, 0) + 1
                if row.get("goal_iteration") is not None:
                    reached.setdefault(c.name, []).append(int(row["goal_iteration"]))
            else:
                while len(rings) < c.i:
                    rings.append({"radius": (len(rings) + 1) / plan.rings, "statuses": {}})
                counts = rings[c.i - 1]["statuses"]
                counts[st] = counts.get(st, 0) + 1

        def rate(counts: dict[str, int]) -> dict[str, Any]:
            n = sum(v for k, v in counts.items() if k != "undefined")
            ok = counts.get("converged", 0)
            if not n:
                return {"convergence_rate": None, "convergence_rate_95ci": None, "in_view": 0}
            ci = list(wilson_interval(ok, n))
            return {"convergence_rate": ok / n, "convergence_rate_95ci": ci, "in_view": n}

        out["sets"][f] = {
            "slices": {
                k: {"statuses": v, **rate(v), **_goal_iterations(reached.get(k, []))}
                for k, v in slices.items()
            },
            "rings": [{**g, **rate(g["statuses"])} for g in rings],
        }
    return out


def summary_markdown(summary: dict[str, Any]) -> str:
    """Two Markdown tables: slices (rate over in-view cells, statuses) and rings."""

    def pct(g: dict[str, Any]) -> str:
        if g["convergence_rate"] is None:
            return "n/a"
        lo, hi = g["convergence_rate_95ci"]
        return f"{100 * g['convergence_rate']:.1f} % [{100 * lo:.0f}-{100 * hi:.0f}]"

    lines = [
        "| features | slice | converged (in view) [95 % interval] | "
        "iterations to the goal (median / p95) | statuses |",
        "|---|---|---|---|---|",
    ]
    for f, s in summary["sets"].items():
        for name, g in s["slices"].items():
            st = ", ".join(f"{k} {v}" for k, v in sorted(g["statuses"].items()))
            med, p95 = g.get("median_goal_iteration"), g.get("p95_goal_iteration")
            its = "-" if med is None or p95 is None else f"{med:.0f} / {p95:.0f}"
            lines.append(f"| {f} | {name} | {pct(g)} | {its} | {st} |")
    sets = list(summary["sets"])
    if any(summary["sets"][f]["rings"] for f in sets):
        lines += ["", "| radius | " + " | ".join(sets) + " |", "|---|" + "---|" * len(sets)]
        n = max(len(summary["sets"][f]["rings"]) for f in sets)
        for k in range(n):
            cellv = []
            for f in sets:
                rg = summary["sets"][f]["rings"]
                cellv.append(pct(rg[k]) if k < len(rg) else "n/a")
            r = summary["plan"]["scale"] * (k + 1) / summary["plan"]["rings"]
            lines.append(f"| {r:.2f} | " + " | ".join(cellv) + " |")
    return "\n".join(lines) + "\n"


def draw(
    rows: list[dict[str, Any]],
    all_cells: list[Cell],
    features: Sequence[str],
    plan: BasinPlan,
    hw: np.ndarray,
    out: Path,
    title: str = "",
) -> list[Path]:
    """``basin-<a>-<b>.png`` per slice and ``rings.png`` (matplotlib ``Figure``, no pyplot)."""
    from matplotlib.colors import ListedColormap
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    from legvs.output.plots import save_figure

    names = list(STATUS_COLORS)
    cmap = ListedColormap([STATUS_COLORS[n] for n in names])
    by = {(r["run"], r["features"]): r for r in rows}
    written = []
    for sl in plan.slices:
        a, b = sl.split(":")
        ia, ib = AXES.index(a), AXES.index(b)
        fig = Figure(figsize=(3.2 * len(features) + 1.6, 3.4))
        axs = fig.subplots(1, len(features), squeeze=False)[0]
        for ax, f in zip(axs, features, strict=True):
            img = np.full((plan.grid, plan.grid), np.nan)
            for c in all_cells:
                if c.kind == "slice" and c.name == sl and (c.run, f) in by:
                    img[c.j, c.i] = names.index(_status_of(by[(c.run, f)]))
            sa = 1e3 if UNITS[a] == "mm" else 1.0
            sb = 1e3 if UNITS[b] == "mm" else 1.0
            d = 1.0 / (plan.grid - 1)
            ext = (
                -(1 + d) * hw[ia] * sa, (1 + d) * hw[ia] * sa,
                -(1 + d) * hw[ib] * sb, (1 + d) * hw[ib] * sb,
            )  # fmt: skip
            ax.imshow(
                img, origin="lower", extent=ext, aspect="auto", cmap=cmap, vmin=-0.5,
                vmax=len(names) - 0.5, interpolation="nearest",
            )  # fmt: skip
            n_in = np.isfinite(img) & (img != names.index("undefined"))
            conv = np.sum(img == 0) / max(int(n_in.sum()), 1)
            ax.set_title(f"{f}: {100 * conv:.0f} % converged", fontsize=8)
            ax.set_xlabel(f"{a} [{UNITS[a]}]", fontsize=8)
            ax.set_ylabel(f"{b} [{UNITS[b]}]", fontsize=8)
            ax.tick_params(labelsize=7)
        fig.legend(
            handles=[Patch(color=STATUS_COLORS[n], label=n) for n in names[:-1]],
            loc="center right",
            fontsize=7,
        )
        fig.suptitle(f"{title}: basin, slice {sl} (others 0)", fontsize=9)
        fig.subplots_adjust(left=0.07, right=0.82, bottom=0.17, top=0.82, wspace=0.35)
        path = out / f"basin-{a}-{b}.png"
        save_figure(fig, path, dpi=130)
        written.append(path)
    if plan.rings:
        summary = summarize(rows, all_cells, features, plan)
        fig = Figure(figsize=(5.0, 3.4))
        ax = fig.subplots()
        for k, f in enumerate(features):
            rg = summary["sets"][f]["rings"]
            r = [plan.scale * g["radius"] for g in rg]
            ax.plot(
                r, [100 * (g["convergence_rate"] or 0) for g in rg], "o-", color=f"C{k}", label=f
            )
            fe = [
                100
                * g["statuses"].get("false_equilibrium", 0)
                / max(sum(g["statuses"].values()), 1)
                for g in rg
            ]
            ax.plot(r, fe, "x--", color=f"C{k}", lw=0.8)
        ax.set_xlabel("start radius (1 = faces of the sweep box)", fontsize=8)
        ax.set_ylabel("% of runs", fontsize=8)
        ax.set_ylim(-2, 102)
        ax.set_title(f"{title}: converged (solid), false equilibrium (dashed)", fontsize=8)
        ax.legend(fontsize=7)
        ax.tick_params(labelsize=7)
        fig.tight_layout()
        path = out / "rings.png"
        save_figure(fig, path, dpi=130)
        written.append(path)
    return written
