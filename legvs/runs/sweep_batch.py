"""Sweep cells run by the batched free-flying loop (:mod:`legvs.loop.batched`).

:func:`group_jobs` gathers the cells of a sweep that the compiled loop covers
(:func:`legvs.loop.batched.batchable`, the one rule) into :class:`BatchJob` s of
one feature set each; :func:`run_unit` runs a job or a batch on a worker and returns its
table rows, built by the same :func:`legvs.runs.jobs.result_row` as
:func:`legvs.runs.jobs.run_job`'s for the same cells (the same statuses, messages and final
errors, to rounding). Cells it does not cover, and a batch
whose goal cannot be bound, run one by one through :func:`legvs.runs.jobs.run_job`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

from legvs.errors import LegvsError
from legvs.loop.batched import CHUNK, batchable, simulate_batch, supported
from legvs.runs.jobs import Job, job_scenario, result_row, run_job
from legvs.targets import offset_pose


@dataclass(frozen=True)
class BatchJob:
    """Cells of one sweep with the same feature set and no noise, run in one compiled call."""

    jobs: tuple[Job, ...]


def eligible(job: Job) -> bool:
    """True when the batched loop runs this cell."""
    c = job.scenario.control
    kind = job.scenario.target.kind
    visibility = c.visibility_margin is not None
    return batchable(job.scenario.backend, kind, c.pseudo_inverse, job.noise_px, visibility)


def group_jobs(jobs: Sequence[Job], workers: int = 2) -> list[Job | BatchJob]:
    """Batches of eligible cells (one feature set each, in order), the others unchanged.

    Batches hold up to :data:`~legvs.loop.batched.CHUNK` cells, fewer when that gives each of
    the ``workers`` at least two batches.
    """
    by_set: dict[str, list[Job]] = {}
    out: list[Job | BatchJob] = []
    for job in jobs:
        if eligible(job):
            by_set.setdefault(job.features, []).append(job)
        else:
            out.append(job)
    n = sum(len(v) for v in by_set.values())
    size = max(8, min(CHUNK, math.ceil(n / max(2 * workers, 1))))
    for cells in by_set.values():
        for lo in range(0, len(cells), size):
            out.append(BatchJob(tuple(cells[lo : lo + size])))
    return out


def run_unit(unit: Job | BatchJob) -> list[dict[str, Any]]:
    """Rows of one cell or one batch (never raises for a failing run)."""
    if isinstance(unit, Job):
        return [run_job(unit)]
    return run_batch_job(unit)


def run_batch_job(batch: BatchJob) -> list[dict[str, Any]]:
    """Rows of a batch, equal to :func:`legvs.runs.jobs.run_job` of each of its cells."""
    from legvs.runs.build import prepare

    jobs = batch.jobs
    at_goal = replace(jobs[0], translation=(0.0, 0.0, 0.0), rpy_deg=(0.0, 0.0, 0.0))
    try:  # what the cells share, from the scenario with its start at the goal (in view)
        prep = prepare(job_scenario(at_goal))
        sc = prep.scenario
        if not supported(prep.target, prep.law, sc.noise.pixel_sigma):
            return [run_job(j) for j in jobs]
        world = prep.plan.world
        starts = {}
        for k, j in enumerate(jobs):
            T = offset_pose(prep.target, prep.T_oc_star, j.translation, j.rpy_deg)
            if prep.target.in_view(world.camera.intrinsics, T):
                starts[k] = T
        runs = simulate_batch(
            prep.features,
            prep.target,
            list(starts.values()),
            prep.law,
            prep.config,
            world.camera.intrinsics,
            sc.desired.depth,
            prep.T_oc_star,
        )
        done = dict(zip(starts, runs, strict=True))
    except LegvsError:  # e.g. a feature undefined at the goal: each cell reports it
        return [run_job(j) for j in jobs]
    # a start out of view is refused by prepare, as in run_job: its "undefined" row
    return [
        result_row(j, done[k].summary(), done[k].v_c) if k in done else run_job(j)
        for k, j in enumerate(jobs)
    ]
