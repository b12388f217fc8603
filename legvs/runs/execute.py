"""Running a prepared :class:`~legvs.runs.build.Experiment`.

:func:`simulate` runs it and returns its trajectory; :func:`execute` runs it and always
writes its record (:func:`legvs.runs.record.write_outputs`), even when the run is
interrupted or fails midway. A :class:`FrameSink` receives every iteration (video recorder,
viewer).
"""

from __future__ import annotations

import contextlib
import dataclasses
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from legvs.errors import InputError, TargetLost
from legvs.loop.runner import servo_run, teach
from legvs.loop.trajectory import Trajectory
from legvs.runs.build import Experiment
from legvs.runs.record import empty_trajectory, write_outputs
from legvs.sim.base import Backend
from legvs.sim.observation import Observation


class FrameSink(Protocol):
    """Receives each iteration of a run (video recorder, interactive viewer)."""

    def add(self, k: int, obs: Observation) -> None: ...

    def close(self) -> None: ...


@dataclass(frozen=True)
class RunResult:
    """A finished run and where it was written."""

    trajectory: Trajectory
    directory: Path
    summary: dict[str, object]
    joint_limits: tuple[np.ndarray, np.ndarray] | None


def default_directory(exp: Experiment) -> Path:
    """``runs/<scenario>-<features>-<timestamp>/`` (or the scenario's output.directory)."""
    if exp.outputs.directory is not None:
        return exp.outputs.directory
    from legvs.records.files import folder_name

    stamp = time.strftime("%Y%m%d-%H%M%S")
    return Path("runs") / folder_name(f"{exp.name}-{exp.feature_spec}-{stamp}")


def simulate(
    exp: Experiment,
    on_iteration: Callable[[int, Observation], None] | None = None,
    sinks: Sequence[Callable[[Backend], FrameSink]] = (),
) -> Trajectory:
    """Run a prepared experiment; returns its trajectory.

    ``sinks`` make the frame sinks of the run (video recorder, viewer) once its backend
    exists; each receives every iteration and is closed, in reverse order, however the run
    ends, and the backend is closed after them (with interrupts held: an interrupt during
    the closing is the end of a finished run, and does not lose its record).
    """
    from legvs.records import signals
    from legvs.records.signals import deferred

    backend = exp.plan.build(exp.features.moment_order())
    opened: list[FrameSink] = []

    def step(k: int, obs: Observation) -> None:
        if on_iteration is not None:
            on_iteration(k, obs)
        for sink in opened:
            sink.add(k, obs)

    try:
        for make in sinks:
            opened.append(make(backend))
        try:
            goal = teach(backend, exp.features, exp.plan.goal)
        except TargetLost as exc:  # not even the goal image could be measured
            raise InputError(
                f"desired: expected the target measured at the desired pose, got: {exc}"
            ) from None
        before = signals.received()
        tr = servo_run(backend, goal, exp.law, exp.config, exp.plan.goal, exp.plan.start, step)
        if tr.status == "failed" and signals.received() > before:
            # an interrupt that landed in compiled code, which raised "SystemError: ...
            # returned a result with an exception set" instead of KeyboardInterrupt
            tr = dataclasses.replace(tr, status="interrupted", message="interrupted by the user")
    finally:
        with contextlib.suppress(KeyboardInterrupt), deferred():  # closing is not cut short
            try:
                for sink in reversed(opened):
                    sink.close()
            finally:
                backend.close()
    return tr


def execute(
    exp: Experiment,
    directory: str | Path,
    progress: Callable[[int, int, float], None] | None = None,
    video: bool = False,
    sinks: Sequence[Callable[[Backend], FrameSink]] = (),
) -> RunResult:
    """Run a prepared experiment and write its outputs into ``directory``.

    ``video`` (or the experiment's ``outputs.video``) adds the MP4 recorder to ``sinks``
    when the backend renders (see :func:`simulate`). The folder is held by this process
    alone while the run lasts (:class:`~legvs.records.files.FolderLock`), and an interrupt
    (Ctrl-C, SIGTERM) before the first iteration still leaves a record: ``summary.json``
    with status ``interrupted`` and no iteration.

    Raises:
        InputError: the folder cannot be written, or another process is writing it.
        legvs.records.signals.Interrupted: an interrupt cut the plots short (the record is written
            and ``summary.json`` lists ``"incomplete": ["plots"]``).
    """
    from legvs.records import signals
    from legvs.records.files import FolderLock

    directory = Path(directory)

    def on_iteration(k: int, obs: Observation) -> None:
        if progress is not None:
            progress(k, exp.config.max_iterations, 0.0)

    with FolderLock(directory, "run folder"):  # and of no other kind of record
        factories = list(sinks)
        if (video or exp.outputs.video) and exp.plan.renders:
            from legvs.output.video import Recorder

            def recorder(backend: Backend) -> FrameSink:
                return Recorder(backend, directory, exp.outputs.fps)

            factories.append(recorder)
        before = signals.received()
        try:
            tr = simulate(exp, on_iteration, factories)
        except KeyboardInterrupt:  # while the backend starts or the goal is taught
            tr = empty_trajectory("interrupted", "interrupted during start-up (nothing ran)")
        except Exception:
            if signals.received() == before:
                raise
            # the interrupt landed in compiled code, which raised something else instead
            tr = empty_trajectory("interrupted", "interrupted during start-up (nothing ran)")
        limits = exp.plan.joint_limits
        summary = write_outputs(exp, tr, directory)
    return RunResult(tr, directory, summary, limits)
