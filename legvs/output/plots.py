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
from legvs.records.files import replacing

AXES = ("x", "y", "z")

#: Sizes readable at column width, applied per figure (matplotlib's global state is left
#: as it was: no backend switch, no rcParams change).
STYLE = {"font.size": 8, "axes.titlesize": 9, "legend.fontsize": 7}

FORMATS: tuple[str, ...] = ("png", "pdf")


def _figure() -> tuple[Figure, np.ndarray]:
    """A 2 x 3 figure that renders without pyplot or a GUI backend."""
    fig = Figure(figsize=(10, 5.6))
    return fig, fig.subplots(2, 3)


def _save(fig: Figure, stem: Path, formats: tuple[str, ...]) -> None:
    fig.tight_layout()
    for ext in formats:
        with replacing(stem.with_name(f"{stem.name}.{ext}")) as tmp:  # atomic: never a torn file
            fig.savefig(tmp, dpi=150)


def _image_trajectory(ax: Axes, tr: Trajectory, color: str | None = None, label: str = "") -> None:
    xy = tr.xy
    for i in range(xy.shape[1]):
        ax.plot(
            xy[:, i, 0], xy[:, i, 1], color=color or f"C{i}", lw=1, label=label if i == 0 else None
        )
        ax.plot(xy[0, i, 0], xy[0, i, 1], "o", color=color or f"C{i}", ms=3, mfc="none")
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
    fig, axs = _figure()
    t = tr.t
    ax = axs[0, 0]
    for i in range(3):
        ax.plot(t, tr.v_c[:, i], label=f"v{AXES[i]}")
    ax.set(xlabel="t [s]", ylabel="[m/s]", title="linear velocity")
    ax.legend()
    ax = axs[0, 1]
    for i in range(3):
        ax.plot(t, tr.v_c[:, 3 + i], label=f"ω{AXES[i]}")
    ax.set(xlabel="t [s]", ylabel="[rad/s]", title="angular velocity")
    ax.legend()
    ax = axs[0, 2]
    for i, name in enumerate(tr.names):
        ax.plot(t, tr.error[:, i], label=name)
    ax.set(xlabel="t [s]", ylabel="s - s*", title="feature errors")
    ax.legend(ncol=2)
    _image_trajectory(axs[1, 0], tr)
    ax = axs[1, 1]
    ax.semilogy(t, np.maximum(tr.translation_error, 1e-9) * 1e3, label="translation [mm]")
    ax.semilogy(t, np.maximum(tr.rotation_error, 1e-9), label="rotation [deg]")
    ax.semilogy(t, tr.condition, "--", label="cond(L^)")
    ax.set(xlabel="t [s]", title="pose error and conditioning")
    ax.legend()
    ax = axs[1, 2]
    if arm:
        lo, hi = joint_limits  # type: ignore[misc]
        q = tr.extra["q"]
        frac = (q - lo) / (hi - lo)
        for j in range(q.shape[1]):
            ax.plot(t, frac[:, j], label=f"q{j + 1}")
        ax.axhline(0, color="k", lw=0.8)
        ax.axhline(1, color="k", lw=0.8)
        ax.set(
            xlabel="t [s]",
            ylabel="(q - q_min) / (q_max - q_min)",
            ylim=(-0.05, 1.05),
            title="joints within their limits",
        )
        ax.legend(ncol=3)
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
        c, t = f"C{k}", tr.t
        name = f"{key} ({tr.status})"  # e.g. false_equilibrium shows in every legend
        axs[0, 0].semilogy(t, np.maximum(np.linalg.norm(tr.error, axis=1), 1e-12), c, label=name)
        axs[0, 1].semilogy(t, np.maximum(tr.translation_error * 1e3, 1e-6), c, label=name)
        axs[0, 2].semilogy(t, np.maximum(tr.rotation_error, 1e-6), c, label=name)
        axs[1, 0].plot(t, np.linalg.norm(tr.v_c[:, :3], axis=1), c, label=name)
        axs[1, 1].plot(t, np.linalg.norm(tr.v_c[:, 3:], axis=1), c, label=name)
        _image_trajectory(axs[1, 2], tr, color=c, label=name)
    axs[0, 0].set(xlabel="t [s]", ylabel="|s - s*|", title="feature error")
    axs[0, 1].set(xlabel="t [s]", ylabel="[mm]", title="translation error")
    axs[0, 2].set(xlabel="t [s]", ylabel="[deg]", title="rotation error")
    axs[1, 0].set(xlabel="t [s]", ylabel="|v| [m/s]", title="linear speed")
    axs[1, 1].set(xlabel="t [s]", ylabel="|ω| [rad/s]", title="angular speed")
    for ax in axs.flat:
        ax.legend()
    if title:
        fig.suptitle(title, fontsize=9)
    _save(fig, stem, formats)
