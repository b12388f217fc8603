"""Confidence intervals of measured rates (how sure a convergence rate is)."""

from __future__ import annotations

import math

#: The normal quantile of a two-sided 95 % interval.
Z95 = 1.959963984540054


def wilson_interval(successes: int, trials: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a binomial rate ``successes / trials``.

    ``(p + z^2 / 2n -+ z sqrt(p (1 - p) / n + z^2 / 4n^2)) / (1 + z^2 / n)``: unlike the
    normal approximation it stays inside ``[0, 1]`` and keeps its coverage at rates near 0
    or 1 and for small ``n`` (Wilson 1927; Brown, Cai & DasGupta 2001).

    Args:
        successes: Runs that succeeded (``0 <= successes <= trials``).
        trials: Runs (``>= 1``).
        z: Normal quantile (default: 95 %, two-sided).

    Returns:
        ``(low, high)`` in ``[0, 1]``.

    Example:
        >>> [round(x, 3) for x in wilson_interval(18, 20)]
        [0.699, 0.972]
    """
    if trials < 1 or not 0 <= successes <= trials:
        raise ValueError(
            f"expected 0 <= successes <= trials, trials >= 1, got {successes}/{trials}"
        )
    n, p = float(trials), successes / trials
    centre = p + z * z / (2 * n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    d = 1 + z * z / n
    return max(0.0, (centre - half) / d), min(1.0, (centre + half) / d)


def rate_text(successes: int, trials: int) -> str:
    """``"90 % [70-97]"``: a rate and its 95 % Wilson interval, in percent."""
    if trials < 1:
        return "n/a"
    lo, hi = wilson_interval(successes, trials)
    return f"{100 * successes / trials:.0f} % [{100 * lo:.0f}-{100 * hi:.0f}]"
