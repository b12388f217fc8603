"""The paper study's table cells and its record of the paper's literal formulas."""

from __future__ import annotations

from studies import reproduce_paper as rp


def cell(features, sigma, rate, statuses):
    return {"features": features, "noise_px": sigma, "convergence_rate": rate, "runs": 100,
            "statuses": statuses}  # fmt: skip


def test_a_rate_cell_carries_its_wilson_interval():
    assert rp.converged(None) == "n/a"
    assert rp.converged(cell("legendre", 0.0, 0.98, {})) == "98 % [93-99]"


def test_the_literal_formulas_are_reported_from_the_noise_free_cells_only():
    noise = {
        "square": [cell("legendre-paper", 0.0, 0.13, {"diverged": 87}),
                   cell("legendre-paper", 1.0, 0.5, {})],
        "quadrilateral": [cell("legendre", 0.0, 1.0, {})],
    }  # fmt: skip
    text = rp.paper_literal(noise)
    assert text.startswith("13 % [8-21] converged on the square without noise")
    assert "{'diverged': 87}" in text and "quadrilateral" not in text
    assert rp.paper_literal({"square": []}) == "not run"
