"""What the paper's claims are measured by: the decoupled exponential decrease of the
feature error (claim 1) and the noise sweeps' scenario (claim 3)."""

from __future__ import annotations

from typing import Any

import numpy as np

from legvs import Trajectory, parse_feature_spec


def exponential_deviation(tr: Trajectory, gain: Any) -> float:
    """How far a run's feature error is from the ideal decoupled decrease:
    ``max_t |e(t) - e(0) exp(-lambda t)|_inf / |e(0)|_inf`` (0: ideal).

    Args:
        tr: The run (``tr.t`` ``(n,)`` [s], ``tr.error`` ``(n, k)``).
        gain: The law's gain ``lambda`` [1/s]; an adaptive gain (not a float) has no single
            exponential: NaN.
    """
    if not isinstance(gain, float) or not len(tr.t):
        return float("nan")
    ideal = tr.error[0] * np.exp(-gain * tr.t)[:, None]
    return float(np.abs(tr.error - ideal).max() / np.abs(tr.error[0]).max())


def noise_scenario(target: str, max_iterations: int) -> dict[str, Any]:
    """The scenario mapping of the noise sweeps (:func:`legvs.scenario_from_mapping`): the
    free-flying camera 0.1 m behind the goal of ``target`` (``"square"`` or
    ``"quadrilateral"``), gain 0.5, no early stop (a feature tolerance no run reaches, no
    stagnation rule), starts within +-(0.1, 0.1, 0.2) m and +-(15, 10, 30) deg, success
    within 5 mm / 0.5 deg."""
    return {
        "name": f"noise-{target}", "backend": "kinematic", "target": {"shape": target},
        "start": {"translation": [0.0, 0.0, -0.1]},
        "control": {"gain": 0.5, "max_iterations": max_iterations, "feature_tol": 1e-12,
                    "stall_window": None},
        "sweep": {"translation_range": [0.1, 0.1, 0.2], "rotation_range_deg": [15, 10, 30],
                  "success_translation_m": 0.005, "success_rotation_deg": 0.5},
    }  # fmt: skip


def file_stem(spec: str) -> str:
    """A feature spec as a portable file name: ``geometric:invariants=pxpy`` ->
    ``geometric-pxpy``."""
    name, options = parse_feature_spec(spec)
    return "-".join([name, *(str(v) for v in options.values())])
