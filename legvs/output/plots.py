"""Figures in the paper's layout (matplotlib, PNG and PDF, readable at column width).

:func:`plot_run`: camera velocities (linear [m/s], angular [rad/s]), feature errors, image
trajectories from start (o) to goal (x), pose errors and the condition number of ``L^``, and
for arm runs the joint positions against their limits.
:func:`plot_comparison`: the same quantities for several feature sets, overlaid on shared axes.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from legvs.loop.trajectory import Trajectory
from legvs.records.files import atomic_binary

AXES = ("x", "y", "z")

#: Sizes readable at column width, applied per figure (matplotlib's global state is left
#: as it was: no backend switch, no rcParams change).
STYLE = {"font.size": 8, "axes.titlesize": 9, "legend.fontsize": 7}

FORMATS: tuple[str, ...] = ("png", "pdf")


#: Line styles and markers that tell overlaid runs apart without colour.
LINESTYLES = ("-", "--", ":", "-.")
MARKERS = ("o", "s", "^", "D", "v", "P")


#: Most features drawn one line each (a photometric set has thousands).
MAX_FEATURE_LINES = 24


def _figure(cols: int = 3) -> tuple[Figure, np.ndarray]:
    """A 2 x ``cols`` figure that renders without pyplot or a GUI backend."""
    fig = Figure(figsize=(3.4 * cols, 5.6))
    return fig, fig.subplots(2, cols)


def save_figure(fig: Figure, path: Path, dpi: int = 150) -> None:
    """Write ``fig`` to ``path`` (format from its suffix) atomically and never through a
    link (:func:`legvs.records.files.atomic_binary`): a torn or redirected figure cannot be."""
    with atomic_binary(path) as fh:
        fig.savefig(fh, format=path.suffix.lstrip("."), dpi=dpi)


def _save(fig: Figure, stem: Path, formats: tuple[str, ...], bottom: float = 0.0) -> None:
    fig.tight_layout(rect=(0.0, bottom, 1.0, 1.0))  # ``bottom``: room for a figure legend
    for ext in formats:
        save_figure(fig, stem.with_name(f"{stem.name}.{ext}"))


def _image_trajectory(
    ax: Axes, tr: Trajectory, color: str | None = None, label: str = "", style: int = 0
) -> None:
    xy = tr.xy
    ls, marker = LINESTYLES[style % len(LINESTYLES)], MARKERS[style % len(MARKERS)]
    every = max(1, len(xy) // 8)  # a few markers along each path, staggered between runs:
    marks = ((style * every) // 3 % every, every)  # paths that coincide stay told apart
    for i in range(xy.shape[1]):
        ax.plot(
            xy[:, i, 0], xy[:, i, 1], color=color or f"C{i}", lw=1, ls=ls, marker=marker,
            markevery=marks, ms=3, mfc="none", label=label if i == 0 else None,
        )  # fmt: skip
        ax.plot(xy[0, i, 0], xy[0, i, 1], "o", color=color or f"C{i}", ms=4, mfc="none")
    if len(tr.xy_star):
        ax.plot(
            tr.xy_star[:, 0], tr.xy_star[:, 1], "kx", ms=5, label="goal" if label == "" else None
        )
    ax.set_xlabel("x (normalized)")
    ax.set_ylabel("y (normalized)")
    ax.invert_yaxis()  # image convention: y down
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("image trajectories (o start, x goal)")


def plot_run(
    tr: Trajectory,
    stem: Path,
    title: str = "",
    joint_limits: tuple[np.ndarray, np.ndarray] | None = None,
    formats: tuple[str, ...] = FORMATS,
) -> None:
    """Write ``<stem>.png`` and ``<stem>.pdf`` (or the given ``formats``)."""
    with matplotlib.rc_context(STYLE):
        _plot_run(tr, stem, title, joint_limits, formats)


def _plot_run(
    tr: Trajectory,
    stem: Path,
    title: str,
    joint_limits: tuple[np.ndarray, np.ndarray] | None,
    formats: tuple[str, ...],
) -> None:
    arm = joint_limits is not None and "q" in tr.extra
    fig, axs = _figure(4)
    t = tr.t
    ax = axs[0, 0]
    for i in range(3):
        ax.plot(t, tr.v_c[:, i], LINESTYLES[i], label=f"v{AXES[i]}")
    ax.set(xlabel="t [s]", ylabel="[m/s]", title="linear velocity")
    ax.legend(loc="best")
    ax = axs[0, 1]
    for i in range(3):
        ax.plot(t, tr.v_c[:, 3 + i], LINESTYLES[i], label=f"ω{AXES[i]}")
    ax.set(xlabel="t [s]", ylabel="[rad/s]", title="angular velocity")
    ax.legend(loc="best")
    ax = axs[0, 2]
    if len(tr.names) <= MAX_FEATURE_LINES:
        for i, name in enumerate(tr.names):
            ax.plot(t, tr.error[:, i], LINESTYLES[i % len(LINESTYLES)], label=name)
        ax.set(xlabel="t [s]", ylabel="s - s*", title="feature errors")
        ax.legend(ncol=2, loc="best")
    else:  # thousands of pixels: their spread, not a line each
        e = tr.error
        ax.plot(t, np.sqrt(np.mean(e**2, axis=1)), "-", label="rms")
        ax.plot(t, np.max(np.abs(e), axis=1), "--", label="max |e_i|")
        ax.set(xlabel="t [s]", ylabel="s - s*", title=f"feature errors ({len(tr.names)})")
        ax.legend(loc="best")
    _image_trajectory(axs[0, 3], tr)
    axs[1, 0].semilogy(t, np.maximum(tr.translation_error, 1e-9) * 1e3)
    axs[1, 0].set(xlabel="t [s]", ylabel="[mm]", title="translation error")
    axs[1, 1].semilogy(t, np.maximum(tr.rotation_error, 1e-9))
    axs[1, 1].set(xlabel="t [s]", ylabel="[deg]", title="rotation error")
    axs[1, 2].semilogy(t, tr.condition)
    axs[1, 2].set(xlabel="t [s]", ylabel="cond(L^)", title="conditioning of L^")
    ax = axs[1, 3]
    if arm:
        lo, hi = joint_limits  # type: ignore[misc]
        q = tr.extra["q"]
        frac = (q - lo) / (hi - lo)
        for j in range(q.shape[1]):
            ax.plot(t, frac[:, j], LINESTYLES[j % len(LINESTYLES)], label=f"q{j + 1}")
        ax.axhline(0, color="k", lw=0.8)
        ax.axhline(1, color="k", lw=0.8)
        ax.set(
            xlabel="t [s]",
            ylabel="(q - q_min) / (q_max - q_min)",
            ylim=(-0.05, 1.05),
            title="joints within their limits",
        )
        ax.legend(ncol=3, loc="best")
    else:
        ax.semilogy(t, np.maximum(np.linalg.norm(tr.error, axis=1), 1e-12))
        ax.set(xlabel="t [s]", ylabel="|s - s*|", title="feature error norm")
    if title:
        fig.suptitle(f"{title} — {tr.status}, {tr.iterations} iterations", fontsize=9)
    _save(fig, stem, formats)


def plot_comparison(
    runs: Mapping[str, Trajectory], stem: Path, title: str = "", formats: tuple[str, ...] = FORMATS
) -> None:
    """Overlay several runs of one scenario (one per feature set) on shared axes."""
    with matplotlib.rc_context(STYLE):
        _plot_comparison(runs, stem, title, formats)


def _plot_comparison(
    runs: Mapping[str, Trajectory], stem: Path, title: str, formats: tuple[str, ...]
) -> None:
    fig, axs = _figure()
    for k, (key, tr) in enumerate(runs.items()):
        c, t, ls = f"C{k}", tr.t, LINESTYLES[k % len(LINESTYLES)]
        name = f"{key} ({tr.status})"  # e.g. false_equilibrium shows in every legend
        axs[0, 0].semilogy(t, np.maximum(np.linalg.norm(tr.error, axis=1), 1e-12), c, ls=ls,
                           label=name)  # fmt: skip
        axs[0, 1].semilogy(t, np.maximum(tr.translation_error * 1e3, 1e-6), c, ls=ls)
        axs[0, 2].semilogy(t, np.maximum(tr.rotation_error, 1e-6), c, ls=ls)
        axs[1, 0].plot(t, np.linalg.norm(tr.v_c[:, :3], axis=1), c, ls=ls)
        axs[1, 1].plot(t, np.linalg.norm(tr.v_c[:, 3:], axis=1), c, ls=ls)
        _image_trajectory(axs[1, 2], tr, color=c, style=k)
    axs[0, 0].set(xlabel="t [s]", ylabel="|s - s*|", title="feature error")
    axs[0, 1].set(xlabel="t [s]", ylabel="[mm]", title="translation error")
    axs[0, 2].set(xlabel="t [s]", ylabel="[deg]", title="rotation error")
    axs[1, 0].set(xlabel="t [s]", ylabel="|v| [m/s]", title="linear speed")
    axs[1, 1].set(xlabel="t [s]", ylabel="|ω| [rad/s]", title="angular speed")
    # one legend for the figure, below the panels: never over the data
    handles, labels = axs[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 4), frameon=False)
    if title:
        fig.suptitle(title, fontsize=9)
    _save(fig, stem, formats, bottom=0.07)
