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


def test_goal_iteration_is_where_the_pose_entered_the_tolerance_for_good():
    import dataclasses

    tr = record(8)
    te = np.array([5e-3, 8e-4, 2e-3, 9e-4, 5e-4, 3e-4, 2e-4, 1e-4])  # in, out, in for good
    tr = dataclasses.replace(
        tr, translation_error=te, rotation_error=np.full(8, 0.01), goal_tolerance=(1e-3, 0.1)
    )
    s = tr.summary()
    assert s["goal_iteration"] == 3 and s["goal_time_s"] == tr.t[3]
    # a rotation outside the tolerance at the end: not at the goal, whatever the translation
    rot = np.full(8, 0.01)
    rot[-1] = 0.2
    assert dataclasses.replace(tr, rotation_error=rot).goal_iteration() is None
    # inside from the first record; unknown tolerance or pose
    assert dataclasses.replace(tr, translation_error=np.full(8, 1e-4)).goal_iteration() == 0
    assert dataclasses.replace(tr, goal_tolerance=None).summary()["goal_iteration"] is None
    assert record(5, pose_known=False).summary()["goal_time_s"] is None
