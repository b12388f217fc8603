"""Rates as the reports print them: shares of runs with their 95 % Wilson interval.

The interval itself is :func:`legvs.wilson_interval` (and ``"90 % [70-97]"`` is
:func:`legvs.rate_text`); these are the other forms the report tables use.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from legvs import wilson_interval


def percent(k: int, n: int) -> str:
    """``"98.0 %"``: ``k`` of ``n`` runs, one decimal (``"n/a"`` for no run)."""
    return "n/a" if n < 1 else f"{100 * k / n:.1f} %"


def rate_with_interval(k: int, n: int) -> str:
    """``"98.0 % [95-99]"``: ``k`` of ``n`` runs with its 95 % Wilson interval in percent
    (``"n/a"`` for no run)."""
    if n < 1:
        return "n/a"
    lo, hi = wilson_interval(k, n)
    return f"{100 * k / n:.1f} % [{100 * lo:.0f}-{100 * hi:.0f}]"


def count_with_interval(k: int, n: int) -> str:
    """``"18/20 [70-97 %]"``: ``k`` of ``n`` runs with its 95 % Wilson interval (``"k/n"``
    alone for no run)."""
    if n < 1:
        return f"{k}/{n}"
    lo, hi = wilson_interval(k, n)
    return f"{k}/{n} [{100 * lo:.0f}-{100 * hi:.0f} %]"


def status_counts(rows: Iterable[Mapping[str, Any]]) -> dict[str, int]:
    """How many rows end with each ``status``, in the order first met."""
    out: dict[str, int] = {}
    for r in rows:
        out[str(r["status"])] = out.get(str(r["status"]), 0) + 1
    return out


def statuses_text(counts: Mapping[str, int]) -> str:
    """``"converged 18, target_lost 2"``: counts sorted by status name."""
    return ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))


def converged_percent(rows: Sequence[Mapping[str, Any]]) -> str:
    """``"85 %"``: the share of rows with status ``converged``, no decimal."""
    n = sum(r["status"] == "converged" for r in rows)
    return f"{100 * n / len(rows):.0f} %" if rows else "n/a"


def median_p95(x: Sequence[float], fmt: str = "{:.3g}") -> str:
    """``"median / p95"`` of ``x`` (``"-"`` when empty)."""
    if not len(x):
        return "-"
    return f"{fmt.format(np.median(x))} / {fmt.format(np.percentile(x, 95))}"
