"""The code behind published numbers, on hand-made inputs.

``sweep.summarize`` and ``jobs.velocity_noise`` (the noise tables), the sweep's success
thresholds, the verdict rules of ``studies/reproduce_paper.py``, the ``diverged`` status and
pose-tolerance convergence, and a run of the shipped ``region.yaml``.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from helpers import TINY

from legvs.cli import main as cli
from legvs.runs import build, execute, jobs, sweep
from legvs.scenario.spec import from_mapping

ROOT = Path(__file__).resolve().parents[2]


def row(features, sigma, et, er, converged, status="converged", vl=1e-3, va=2e-3):
    return {"features": features, "noise_px": sigma, "final_translation_error_m": et,
            "final_rotation_error_deg": er, "converged": converged, "status": status,
            "velocity_noise_linear_m_s": vl, "velocity_noise_angular_rad_s": va}  # fmt: skip


def test_summarize_on_hand_made_rows():
    nan = float("nan")
    rows = [
        row("legendre", 0.0, 1e-3, 0.1, True),
        row("legendre", 0.0, 3e-3, 0.3, True),
        row("legendre", 0.0, nan, nan, False, "target_lost", nan, nan),
        row("legendre", 0.0, 2e-3, 0.2, False, "max_iterations"),
        row("geometric", 1.0, 5e-3, 0.5, True, vl=4e-3, va=8e-3),
    ]
    geo, leg = sweep.summarize(rows)  # sorted by (features, noise)
    assert leg["runs"] == 4 and leg["convergence_rate"] == 0.5
    assert leg["median_translation_error_m"] == pytest.approx(2e-3)  # NaN ignored
    assert leg["p95_translation_error_m"] == pytest.approx(np.percentile([1e-3, 2e-3, 3e-3], 95))
    assert leg["median_rotation_error_deg"] == pytest.approx(0.2)
    assert leg["median_velocity_noise_linear_m_s"] == pytest.approx(1e-3)
    assert leg["statuses"] == {"converged": 2, "target_lost": 1, "max_iterations": 1}
    assert geo["runs"] == 1 and geo["noise_px"] == 1.0 and geo["convergence_rate"] == 1.0
    assert geo["median_velocity_noise_angular_rad_s"] == pytest.approx(8e-3)
    (only_lost,) = sweep.summarize([row("legendre", 0.0, nan, nan, False, "target_lost")])
    assert only_lost["median_translation_error_m"] is None


def test_velocity_noise_is_the_tail_standard_deviation():
    v = np.zeros((100, 6))
    v[80:, 0] = np.where(np.arange(20) % 2, 0.3, -0.3)  # sd 0.3 in vx over the last 20 %
    v[80:, 4] = np.where(np.arange(20) % 2, 0.4, -0.4)
    v[:80] = 7.0  # the first 80 % are ignored
    lin, ang = jobs.velocity_noise(v)
    assert lin == pytest.approx(0.3) and ang == pytest.approx(0.4)
    v[80:, 1] = v[80:, 0]
    assert jobs.velocity_noise(v)[0] == pytest.approx(0.3 * np.sqrt(2))
    assert all(np.isnan(jobs.velocity_noise(np.zeros((4, 6)))))


def test_success_thresholds_decide_converged():
    base = from_mapping({**TINY, "control": {"gain": 2.0, "max_iterations": 60}}, "tiny")
    job = jobs.Job(base, 0, 1, "legendre", 0.0, (0.02, 0.0, 0.05), (0.0, 0.0, 10.0))
    free = jobs.run_job(job)
    et, er = free["final_translation_error_m"], free["final_rotation_error_deg"]
    assert free["status"] == "max_iterations" and et > 1e-5

    def with_thresholds(t, r):
        sc = dataclasses.replace(
            base, sweep=dataclasses.replace(base.sweep, success_translation_m=t,
                                            success_rotation_deg=r))  # fmt: skip
        return jobs.run_job(dataclasses.replace(job, scenario=sc))["converged"]

    assert with_thresholds(1.01 * et, 1.01 * er) is True  # not converged, but within both
    assert with_thresholds(0.99 * et, 1.01 * er) is False
    assert with_thresholds(1.01 * et, 0.99 * er) is False


def test_diverged_and_pose_tolerance_statuses():
    sc = from_mapping({**TINY, "start": {"translation": [0.001, 0, 0]},
                       "control": {"gain": 70.0, "interaction": "desired",
                                   "max_iterations": 100}})  # fmt: skip
    tr = execute.simulate(build.prepare(sc))  # lambda dt > 2: e grows each step
    assert tr.status == "diverged" and tr.iterations < 100
    e = np.linalg.norm(tr.error, axis=1)
    assert e[-1] > 100 * e[0] and "grew" in tr.message
    control = {"gain": 2.0, "max_iterations": 100, "feature_tol": 1e-12}
    pose = {**control, "translation_tol": 1e-3, "rotation_tol": 0.1}
    tr = execute.simulate(build.prepare(from_mapping({**TINY, "control": pose})))
    assert tr.status == "converged"
    assert tr.translation_error[-1] < 1e-3 and tr.rotation_error[-1] < 0.1
    assert tr.translation_error[-2] >= 1e-3 or tr.rotation_error[-2] >= 0.1  # the first such
    assert np.linalg.norm(tr.error[-1]) > 1e-12  # not by the feature tolerance
    only = execute.simulate(build.prepare(from_mapping({**TINY, "control": control})))
    # the feature tolerance alone does not stop it: the budget ends, within the goal tolerance
    assert only.iterations == 100 and "100 iterations without converging" in only.message
    assert only.status == "converged" and "within the goal tolerance" in only.message


def reproduce_paper():
    from studies import reproduce_paper

    return reproduce_paper


def cell(features, sigma, rate, et=1e-3, er=0.1, vl=1e-3, va=1e-3):
    return {"features": features, "noise_px": sigma, "convergence_rate": rate, "runs": 100,
            "median_translation_error_m": et, "median_rotation_error_deg": er,
            "median_velocity_noise_linear_m_s": vl, "median_velocity_noise_angular_rad_s": va,
            "statuses": {}}  # fmt: skip


def test_verdict_rules_on_hand_made_figures():
    rp = reproduce_paper()
    quad = [cell(f, s, 1.0, et=(1e-3 if f == "legendre" else 2e-3),
                 er=(0.1 if f == "legendre" else 0.2), vl=(1 if f == "legendre" else 2) * 1e-3,
                 va=(1 if f == "legendre" else 2) * 1e-3)
            for f in ("legendre", rp.PXPY, "geometric") for s in rp.NOISES]  # fmt: skip
    square = [cell("legendre", 0.0, 1.0), cell("geometric", 0.0, 0.0)]
    noise = {"quadrilateral": quad, "square": square}
    devs = {"er1/legendre": 0.03, "er1/geometric": 0.05}

    def verdict(claim, d=devs, n=noise):
        text = "\n".join(rp.verdicts(d, n))
        return text.split(f"**Claim {claim} — ")[1].split(".**")[0].rsplit(": ", 1)[1]

    assert verdict(1) == "supported"
    assert verdict(1, {**devs, "er1/geometric": 0.12}) == "supported only for legendre"
    assert verdict(1, {**devs, "er1/legendre": 0.12}) == "not supported"
    assert verdict(2) == "supported"
    square_lost = {**noise, "square": [cell("legendre", 0.0, 0.94), cell("geometric", 0.0, 0.0)]}
    assert verdict(2, n=square_lost) == "not supported"  # below the 95 % rule
    assert verdict(3) == "supported"
    worse = [dict(c, median_translation_error_m=3e-3) if c["features"] == "legendre" and
             c["noise_px"] == rp.NOISES[-1] else c for c in quad]  # fmt: skip
    assert verdict(3, n={**noise, "quadrilateral": worse}) == "not supported"
    geo_better = [dict(c, median_rotation_error_deg=0.01) if c["features"] == "geometric"
                  else c for c in quad]  # fmt: skip
    assert verdict(3, n={**noise, "quadrilateral": geo_better}).startswith("supported only")


def test_region_scenario_runs(tmp_path):
    out = tmp_path / "region"
    args = ["run", str(ROOT / "scenarios" / "region.yaml"), "--out", str(out), "--set",
            "control.max_iterations=15", "--set", "camera.resolution=[320, 240]", "--set",
            "output.plots=false"]  # fmt: skip
    assert cli.main(args) == 1  # 15 iterations: running, not converged yet
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "max_iterations" and summary["iterations"] == 15
    with np.load(out / "trajectory.npz") as npz:
        e = np.linalg.norm(npz["error"], axis=1)
    assert e[-1] < e[0]  # the region is measured and the error decreases
