"""The seed table's rows, on hand-made sweep summaries."""

from __future__ import annotations

from studies import seed_rates


def test_a_row_pools_the_seeds_and_lists_the_misses():
    per_seed = [
        {"convergence_rate": 0.9, "runs": 10, "statuses": {"converged": 9, "stalled": 1}},
        {"convergence_rate": 1.0, "runs": 10, "statuses": {"converged": 10}},
    ]
    assert seed_rates.seed_row("er2", "legendre", per_seed) == (
        "| `er2.yaml` | `legendre` | 90 %, 100 % | 95 % [76-99] of 20 | stalled 1 |"
    )
    clean = [per_seed[1]]
    assert seed_rates.seed_row("er2", "legendre", clean).endswith("| none |")
