"""The batched free-flying loop equals the single-run loop, run by run."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from legvs.control.law import AdaptiveGain, ServoLaw
from legvs.core.geometry import exp6, integrate
from legvs.core.kernel import set_jit
from legvs.features import make_feature_set
from legvs.loop.batched import pack, simulate_batch
from legvs.loop.runner import RunConfig, simulate_kinematic
from legvs.runs import jobs, sweep
from legvs.runs.sweep_batch import BatchJob, group_jobs, run_unit
from legvs.scenario.spec import from_mapping
from legvs.targets import QUADRILATERAL, SQUARE, PointsTarget, desired_pose, offset_pose

# with the other tests that compile the batched loop: in one test worker, so it compiles once
pytestmark = pytest.mark.xdist_group("batched")


def test_exp6_matches_pinocchio():
    rng = np.random.default_rng(0)
    for scale in (0.0, 1e-9, 1e-5, 3e-3, 0.1, 1.0, 3.0):
        nu = rng.normal(size=6) * scale
        assert np.abs(exp6(nu) - pin.exp6(nu).homogeneous).max() < 1e-15 * max(1.0, scale)
    T = pin.SE3(pin.rpy.rpyToMatrix(0.1, -0.2, 0.3), np.array([0.1, 0.2, -0.5]))
    v = np.array([0.1, -0.05, 0.2, 0.3, -0.1, 0.2])
    assert np.allclose(integrate(T, v, 0.7).homogeneous, (T * pin.exp6(0.7 * v)).homogeneous)


def starts(tg, n, tr, rr, seed):
    rng = np.random.default_rng(seed)
    Ts = desired_pose(tg)
    t0 = np.array([0.0, 0.0, -0.1])
    return [
        offset_pose(tg, Ts, t0 + rng.uniform(-1, 1, 3) * tr, rng.uniform(-1, 1, 3) * rr)
        for _ in range(n)
    ]


CASES = {
    # wide starts: converged, false equilibria, target lost, budget exhausted
    "legendre-wide": (
        "legendre", QUADRILATERAL, 150, (0.2, 0.2, 0.3), (30, 30, 90),
        ServoLaw(gain=1.0), RunConfig(dt=0.1, max_iterations=150),
    ),
    # adaptive gain, saturation, pose stopping rule
    "geometric-adaptive": (
        "geometric", QUADRILATERAL, 60, (0.12, 0.12, 0.2), (20, 20, 40),
        ServoLaw(gain=AdaptiveGain(2.0, 0.5, 5.0), max_linear=0.1, max_angular=0.3),
        RunConfig(dt=0.1, max_iterations=200, translation_tol=1e-3, rotation_tol=0.1),
    ),
    # overshooting gain (lambda dt = 1.5) and a tight divergence bound, current L^
    "legendre-diverged": (
        "legendre", QUADRILATERAL, 40, (0.12, 0.12, 0.2), (20, 20, 40),
        ServoLaw(gain=15.0, interaction="current"),
        RunConfig(dt=0.1, max_iterations=150, divergence=1.05),
    ),
    # the symmetric square (theta4, pose errors modulo the 4-fold symmetry), desired L^
    "square": (
        "legendre", SQUARE, 40, (0.1, 0.1, 0.2), (15, 15, 60),
        ServoLaw(gain=1.0, interaction="desired"), RunConfig(dt=0.1, max_iterations=150),
    ),
    # redundant features (8 features, least squares)
    "redundant": (
        "legendre-redundant", QUADRILATERAL, 20, (0.2, 0.2, 0.3), (30, 30, 90),
        ServoLaw(gain=1.0), RunConfig(dt=0.1, max_iterations=150),
    ),
    # Zernike moments, through the same registry dispatch
    "zernike": (
        "zernike", QUADRILATERAL, 20, (0.12, 0.12, 0.2), (20, 20, 40),
        ServoLaw(gain=1.0), RunConfig(dt=0.1, max_iterations=150),
    ),
}  # fmt: skip


def test_every_registered_moment_set_batches_and_frame_sets_say_they_do_not():
    from legvs.features import FEATURE_SETS
    from legvs.features.base import FrameFeatureSet

    for name in FEATURE_SETS:
        fs = make_feature_set(name)
        packed = pack(fs)
        if isinstance(fs, FrameFeatureSet):
            assert not fs.batched and packed is None, name
            continue
        ref, params, _ = packed
        assert ref.resolve() is type(fs).kernel and params == fs.compiled()[1], name


@pytest.fixture(scope="module", autouse=True)
def compiled_kernels():
    """Every kernel compiled, also those the single runs and their summaries call from
    Python: the comparison is of two compiled loops, to the last bit (a kernel run as Python
    differs in the last bits: the machine code fuses multiply-adds)."""
    previous = set_jit("eager")
    yield
    set_jit(*previous)


@pytest.fixture(scope="module")
def compared():
    statuses = set()
    pairs = []
    # every batched loop first, then the single runs: on a cold cache the other test worker
    # starts with single runs of its own (legendre first), whose kernels this one then loads
    # instead of compiling them a second time at the same moment
    order = sorted(CASES, key=lambda name: CASES[name][0] == "legendre")
    runs = {}
    for name in order:
        fs, pts, n, tr, rr, law, cfg = CASES[name]
        tg = PointsTarget(pts)
        Ts = starts(tg, n, tr, rr, seed=len(name))
        runs[name] = tg, Ts, list(simulate_batch(make_feature_set(fs), tg, Ts, law, cfg, chunk=64))
    for name, (fs, _, _, _, _, law, cfg) in CASES.items():
        tg, Ts, batch = runs[name]
        single = [simulate_kinematic(make_feature_set(fs), tg, T, law, cfg) for T in Ts]
        # the adaptive gain and the saturation take |e|, |v|, |w| with numpy's norm (BLAS) in
        # legvs.control.law and with a plain sum in the kernel: a last-bit difference (first seen
        # at 1e-17 in a saturated twist) grows to about 1e-7 over 50 saturated iterations
        exact = not isinstance(law.gain, AdaptiveGain) and law.max_linear is None
        pairs += [(b, t, exact) for b, t in zip(batch, single, strict=True)]
        statuses |= {r.status for r in batch}
    return pairs, statuses


def test_batched_runs_equal_single_runs(compared):
    pairs, statuses = compared
    assert len(pairs) == 330
    assert statuses >= {
        "converged",
        "false_equilibrium",
        "target_lost",
        "max_iterations",
        "diverged",
        "stalled",
    }, statuses
    for b, tr, exact in pairs:
        s = tr.summary()
        assert (b.status, b.message, b.iterations) == (s["status"], s["message"], s["iterations"])
        if not b.iterations:
            continue
        if exact:  # the same kernels in the same order: the same poses to the last bit
            assert b.final_feature_error == pytest.approx(s["final_feature_error"], rel=1e-12)
            assert b.final_translation_error_m == s["final_translation_error_m"]
            assert b.final_rotation_error_deg == s["final_rotation_error_deg"]
            assert np.array_equal(b.T_wc, tr.T_wc[-1]) and np.array_equal(b.v_c, tr.v_c)
        else:
            assert b.final_feature_error == pytest.approx(s["final_feature_error"], rel=1e-3)
            assert b.final_translation_error_m == pytest.approx(
                s["final_translation_error_m"], rel=1e-3, abs=1e-7
            )
            assert np.abs(b.T_wc - tr.T_wc[-1]).max() < 1e-6
            assert np.abs(b.v_c - tr.v_c).max() < 1e-6


def test_a_sweep_runs_batched_and_gives_run_job_rows(tmp_path):
    data = {
        "backend": "kinematic",
        "target": {"shape": "quadrilateral"},
        "control": {"max_iterations": 80},
        "sweep": {"translation_range": [0.05, 0.05, 0.1], "rotation_range_deg": [10, 10, 20]},
    }
    sc = from_mapping(data, "tiny")
    cells = jobs.plan(sc, 5, ("legendre", "geometric:invariants=pxpy"), (0.0, 0.5), seed=3)
    units = group_jobs(cells, workers=1)
    assert sum(isinstance(u, BatchJob) for u in units) == 2  # one per set, noise 0 only
    settled = from_mapping({**data, "control": {"max_iterations": 80, "settle_time": 1.0}})
    assert all(  # the batched loop holds the feature tolerance as the single runs do
        isinstance(u, BatchJob) for u in group_jobs(jobs.plan(settled, 2, ("legendre",), (0.0,), 3))
    )
    assert sum(len(u.jobs) if isinstance(u, BatchJob) else 1 for u in units) == len(cells)
    rows = {sweep._key(r): r for u in units for r in run_unit(u)}
    for job in cells:
        ref, row = jobs.run_job(job), rows[job.key]
        for c in jobs.COLUMNS:
            if isinstance(ref[c], float) and c == "final_feature_error":
                assert row[c] == pytest.approx(ref[c], rel=1e-12)
            elif isinstance(ref[c], float) and np.isnan(ref[c]):
                assert np.isnan(row[c])
            else:
                assert row[c] == ref[c], c
    out = sweep.run_sweep(
        sc, tmp_path, 5, ("legendre", "geometric:invariants=pxpy"), (0.0, 0.5), 3, 1
    )
    assert [sweep._key(r) for r in out] == sorted(rows)
