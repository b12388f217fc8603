"""The record of a run: its summary is JSON-ready, with None (never NaN) for unknowns."""

from __future__ import annotations

import json

import numpy as np

from legvs.loop.trajectory import STATUSES, Trajectory


def record(n: int, pose_known: bool = True) -> Trajectory:
    e = np.linspace(1.0, 0.1, max(n, 1))[:n, None] * np.ones((n, 2))
    err = np.linspace(0.1, 0.01, n) if pose_known else np.full(n, np.nan)
    return Trajectory(
        names=("a", "b"),
        s_star=np.zeros(2),
        L_star=np.zeros((2, 6)),
        t=np.arange(n) * 0.1,
        s=e,
        error=e,
        v_c=np.zeros((n, 6)),
        T_wc=np.tile(np.eye(4), (n, 1, 1)),
        xy=np.zeros((n, 1, 2)),
        condition=np.full(n, 2.0),
        translation_error=err,
        rotation_error=err,
        status="converged",
    )


def test_summary_reports_the_last_row():
    s = record(10).summary()
    assert s["iterations"] == 10 and s["converged"] and s["status"] in STATUSES
    assert s["final_feature_error"] == np.linalg.norm([0.1, 0.1])
    assert s["final_translation_error_m"] == 0.01 and s["sim_time_s"] == 0.9


def test_unknown_values_are_none_and_the_summary_is_strict_json():
    for tr in (record(0), record(5, pose_known=False)):
        s = tr.summary()
        assert s["final_translation_error_m"] is None and s["final_rotation_error_deg"] is None
        json.dumps(s, allow_nan=False)  # raises on NaN or infinity


def test_save_npz_round_trip(tmp_path):
    tr = record(4)
    tr.save_npz(str(tmp_path / "t.npz"))
    back = np.load(tmp_path / "t.npz")
    assert np.array_equal(back["error"], tr.error) and str(back["status"]) == "converged"
