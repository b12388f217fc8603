"""The agreement table's rows, on hand-made sweep rows of the two simulators."""

from __future__ import annotations

from studies import sweep_agreement

START = {"tx_m": "0.01", "ty_m": "0", "tz_m": "-0.1", "roll_deg": "1", "pitch_deg": "2",
         "yaw_deg": "3"}  # fmt: skip


def run(n: int, status: str) -> dict:
    return {"run": str(n), "status": status, **START}


def test_a_row_pools_the_seeds_and_names_the_starts_that_differ():
    pairs = [
        (11, run(0, "converged"), run(0, "converged")),
        (11, run(1, "target_lost"), run(1, "converged")),
        (5, run(0, "converged"), run(0, "converged")),
        (5, run(1, "converged"), run(1, "converged")),
    ]
    line = sweep_agreement.agreement_row("er2", "legendre", pairs, [11, 5])
    assert line == (
        "| er2 | `legendre` | 3 / 4 | 75 % [30-95] | 100 % [51-100] | 50 %, 100 % "
        "| 100 %, 100 % | 11/1: target_lost, converged |"
    )
    assert sweep_agreement._start(run(3, "stalled")) == ("0.01", "0", "-0.1", "1", "2", "3")
