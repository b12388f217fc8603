"""How legvs compiles its numeric kernels (the one place that says so).

The hot numeric code (moment sums, the moments' interaction matrices, the moment transforms
and every feature formula on jets) is plain Python written in the subset that numba
compiles: loops and small arrays, no Python objects. :func:`kernel` compiles it to machine
code on first use and caches the result next to the source (``__pycache__``), so a servo
iteration costs microseconds instead of hundreds of small numpy calls.

``NUMBA_DISABLE_JIT=1`` runs the same functions as ordinary Python, e.g. to step through a
feature formula with a debugger (slowly).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import numba

F = TypeVar("F", bound=Callable[..., object])


def kernel(fn: F) -> F:
    """Compile ``fn`` with numba (nopython mode, on-disk cache).

    ``error_model="numpy"``: a division by zero gives ``inf``/``nan`` as in numpy instead of
    raising, so degenerate moments surface as non-finite features, reported by the caller.
    """
    return numba.njit(cache=True, error_model="numpy")(fn)  # type: ignore[return-value]
