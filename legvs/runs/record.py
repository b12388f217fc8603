"""A run's record on disk: ``trajectory.npz``, ``trajectory.csv``, ``scenario.yaml``, plots
and ``summary.json``, each written atomically, the summary last."""

from __future__ import annotations

import csv
import dataclasses
from pathlib import Path
from typing import IO, TYPE_CHECKING

import numpy as np

from legvs.errors import InputError
from legvs.loop.trajectory import Trajectory
from legvs.scenario.spec import Scenario, to_mapping

if TYPE_CHECKING:
    from legvs.runs.build import Experiment


def empty_trajectory(status: str, message: str) -> Trajectory:
    """The record of a run that stopped before its first iteration."""
    z = np.zeros
    return Trajectory(
        (), z(0), z((0, 6)), z(0), z((0, 0)), z((0, 0)), z((0, 6)), z((0, 4, 4)), z((0, 0, 2)),
        z(0), z(0), z(0), status, message,
    )  # fmt: skip


def write_outputs(exp: Experiment, tr: Trajectory, directory: Path) -> dict[str, object]:
    """The record of an experiment's run (:func:`write_record`), by
    :func:`~legvs.runs.execute.execute`, which holds the folder's lock already."""
    return _write_held(
        directory,
        tr,
        exp.scenario,
        exp.feature_spec,
        exp.backend,
        exp.plan.joint_limits,
        exp.outputs.plots,
    )


def write_record(
    directory: Path,
    tr: Trajectory,
    sc: Scenario,
    feature_spec: str,
    backend: str,
    joint_limits: tuple[np.ndarray, np.ndarray] | None = None,
    plots: bool = True,
) -> dict[str, object]:
    """``trajectory.npz``, ``trajectory.csv``, ``scenario.yaml``, plots, then ``summary.json``.

    Args:
        directory: Output folder (created).
        tr: The record.
        sc: The scenario, written resolved as ``scenario.yaml``.
        feature_spec, backend: Named in the summary.
        joint_limits: An arm's ``(lower, upper)`` [rad] (plots, npz), or None.
        plots: Write ``run.png`` and ``run.pdf``.

    The folder is held (:class:`~legvs.records.files.FolderLock`: one writer, and no other
    kind of record there) while it is written, so ``Servo.save`` is refused as ``legvs run``
    is. Every file is written atomically (:mod:`legvs.records.files`), the record (all but the
    plots) with interrupts held (:func:`legvs.records.signals.deferred`); an earlier
    ``summary.json`` is removed first and the new one written last: a folder without it is
    a run that was cut short while writing (killed, or a full disk: then ``InputError``).
    An interrupt during the plots skips the remaining ones; ``summary.json`` then says
    ``"incomplete": ["plots"]`` and :class:`~legvs.records.signals.Interrupted` is raised.
    """
    from legvs.records import files as records

    with records.FolderLock(directory, "run folder"):
        return _write_held(directory, tr, sc, feature_spec, backend, joint_limits, plots)


def _write_held(
    directory: Path,
    tr: Trajectory,
    sc: Scenario,
    feature_spec: str,
    backend: str,
    joint_limits: tuple[np.ndarray, np.ndarray] | None,
    plots: bool,
) -> dict[str, object]:
    """:func:`write_record` in a folder whose lock the caller holds."""
    try:
        return _write_record(directory, tr, sc, feature_spec, backend, joint_limits, plots)
    except OSError as exc:  # a full disk, a folder made read-only meanwhile
        raise InputError(
            f"{directory}: expected a writable run folder, got {exc.strerror or exc}; the "
            "record is incomplete (no summary.json)"
        ) from None


def _write_record(
    directory: Path,
    tr: Trajectory,
    sc: Scenario,
    feature_spec: str,
    backend: str,
    joint_limits: tuple[np.ndarray, np.ndarray] | None,
    plots: bool,
) -> dict[str, object]:
    import yaml

    from legvs.records import files as records
    from legvs.records.signals import Interrupted, deferred

    # The old summary goes first: a rewrite cut short (a full disk, a kill) must not leave
    # an old summary.json beside new files, a folder that would look complete.
    records.remove(directory / "summary.json")
    summary: dict[str, object] = {
        "scenario": sc.name,
        "features": feature_spec,
        "backend": backend,
        **tr.summary(),
    }
    with deferred():
        records.write_text(
            directory / "scenario.yaml", yaml.safe_dump(to_mapping(sc), sort_keys=False)
        )
        extra = dict(tr.extra)
        if joint_limits is not None:
            extra["q_lower"], extra["q_upper"] = joint_limits
        with records.replacing(directory / "trajectory.npz") as tmp:
            dataclasses.replace(tr, extra=extra).save_npz(str(tmp))
        with records.atomic_open(directory / "trajectory.csv", newline="") as fh:
            _write_trajectory_csv(fh, tr)
    cut = False
    if plots and tr.iterations:
        from legvs.output.plots import plot_run

        try:
            plot_run(
                tr,
                directory / "run",
                f"{sc.name}: {feature_spec} ({backend})",
                joint_limits,
            )
        except KeyboardInterrupt:
            cut = True
            summary["incomplete"] = ["plots"]
    with deferred():
        records.write_json(directory / "summary.json", summary)
    if cut:
        raise Interrupted(f"while plotting; {directory}/ holds the record without its plots")
    return summary


def _write_trajectory_csv(fh: IO[str], tr: Trajectory) -> None:
    """One row per iteration; a column per feature error unless the set has more than
    :data:`~legvs.loop.runner.RECORD_L_MAX` features (pixels: ``trajectory.npz`` has them)."""
    from legvs.loop.runner import RECORD_L_MAX

    each = len(tr.names) <= RECORD_L_MAX
    w = csv.writer(fh)
    w.writerow(
        [
            "t_s",
            "error_norm",
            *[f"e_{n}" for n in (tr.names if each else ())],
            "vx_m_s",
            "vy_m_s",
            "vz_m_s",
            "wx_rad_s",
            "wy_rad_s",
            "wz_rad_s",
            "translation_error_m",
            "rotation_error_deg",
            "condition",
        ]
    )
    for k in range(tr.iterations):
        w.writerow(
            [
                f"{tr.t[k]:.6g}",
                f"{np.linalg.norm(tr.error[k]):.6g}",
                *(f"{x:.6g}" for x in (tr.error[k] if each else ())),
                *(f"{x:.6g}" for x in tr.v_c[k]),
                f"{tr.translation_error[k]:.6g}",
                f"{tr.rotation_error[k]:.6g}",
                f"{tr.condition[k]:.6g}",
            ]
        )
