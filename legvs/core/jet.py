"""Forward-mode derivatives along the camera twist, carried as arrays ("jets").

A jet is a float array whose last axis holds a value and its derivatives: ``J[..., 0]`` is
the value and ``J[..., 1 + j]`` its derivative along twist component ``j`` (so ``J[..., 1:]``
is a row of the interaction matrix). Seeding the raw moments with ``(m, L_m)``
(:func:`legvs.features.moment_jet.moment_jet`) and evaluating a feature's value formula on
jets applies the chain rule ``L_s = (ds/dm) L_m`` exactly, with no finite differences: each
elementary rule below is written once, and a feature needs only its value formula: ``L_m``
is written once, and each feature's gradient once.

Jets are closed under numpy's linear operations: ``a + b``, ``a - b``, ``-a`` and ``c * a``,
``a / c`` for a plain number ``c`` are jets (:func:`lincomb` fuses ``ca a + cb b`` into one
array, and the in-place ``a *= c`` allocates none: each new array costs about 60 ns in a
compiled kernel, more than the arithmetic on it). Everything else goes through a function here:
adding a constant (:func:`offset`: ``a + c`` would also shift the derivatives), products,
quotients, powers, ``sqrt`` and ``atan2``. A jet may carry any number of directions,
including none (``J.shape[-1] == 1``: plain values through the same code).

All functions are compiled kernels (:mod:`legvs.core.kernel`) taking 1-D jets; the moment
transforms on tables of jets are in :mod:`legvs.moments.transforms`. The non-linear rules
take an optional ``out`` jet to write into instead of a new array; it may be one of the
arguments (``sqrt(t, t)``: each rule reads the values it needs before writing), so a chain
of rules on a temporary allocates once.

A loop that evaluates a feature kernel many times (:mod:`legvs.loop.batched`) passes it a
:func:`workspace`: preallocated jets, tables and rows that the kernel's temporaries are
taken from (:func:`new_jet`, :func:`new_table`, :func:`new_pair`, :func:`new_rows`) instead
of the heap, so an evaluation allocates nothing. Without one (``ws=None``, the default)
each temporary is a new array. The legendre kernel takes one from single evaluations too
(:class:`legvs.features.legendre.LegendreFeatures`), so that both callers share one
compiled overload.
"""

from __future__ import annotations

import math

import numpy as np

from legvs.core.kernel import inline_kernel, kernel

#: Slots of a :func:`workspace`: ``(jets, tables, pairs, rows, used)``.
Workspace = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]


@kernel
def workspace(jets: int, tables: int, pairs: int, n1: int, rows: int, k: int = 7) -> Workspace:
    """Room for the temporaries of one kernel evaluation, reused by the next.

    ``jets`` jets ``(k,)``, ``tables`` tables of jets ``(n1, n1, k)``, ``pairs`` pairs of
    ``(n1, n1)`` coefficient tables (the binomial tables of the transforms), ``rows``
    feature rows ``(rows, k)`` and the counters of what is in use. The caller calls
    :func:`reset` before each evaluation; whatever an evaluation returns lives in the
    workspace until then. A request beyond the room (or of another shape) raises
    ``IndexError``: no silent fallback (a new array on one branch and a workspace view on the
    other would make every jet's reference count unprunable).
    """
    return (
        np.empty((jets, k)),
        np.empty((tables, n1, n1, k)),
        np.empty((pairs, 2, n1, n1)),
        np.empty((rows, k)),
        np.zeros(3, dtype=np.int64),
    )


@inline_kernel
def reset(ws: Workspace | None) -> None:
    """Free everything taken from ``ws`` (no-op without a workspace)."""
    if ws is not None:
        ws[4][:] = 0


@inline_kernel
def new_jet(ws: Workspace | None, like: np.ndarray) -> np.ndarray:
    """An uninitialized jet as long as ``like``: the next free jet of ``ws`` (new without)."""
    if ws is None:
        return np.empty_like(like)
    jets, used = ws[0], ws[4]
    i = used[0]
    if i >= jets.shape[0] or jets.shape[1] != like.shape[-1]:
        raise IndexError("workspace: no room for another jet of this length")
    used[0] = i + 1
    return jets[i]


@inline_kernel
def table(ws: Workspace | None, n1: int, k: int) -> np.ndarray:
    """A zero ``(n1, n1, k)`` table of jets: the next free table of ``ws`` (new without)."""
    if ws is None:
        return np.zeros((n1, n1, k))
    tables, used = ws[1], ws[4]
    i = used[1]
    if i >= tables.shape[0] or tables.shape[1] != n1 or tables.shape[3] != k:
        raise IndexError("workspace: no room for another table of this shape")
    used[1] = i + 1
    out = tables[i]
    out[:, :, :] = 0.0
    return out


@inline_kernel
def new_table(ws: Workspace | None, like: np.ndarray) -> np.ndarray:
    """A zero table of jets shaped like ``like`` (``np.zeros_like`` without ``ws``)."""
    if ws is None:
        return np.zeros_like(like)
    return table(ws, like.shape[0], like.shape[2])


@inline_kernel
def new_pair(ws: Workspace | None, n1: int) -> np.ndarray:
    """An uninitialized ``(2, n1, n1)`` pair of coefficient tables, from ``ws`` or new."""
    if ws is None:
        return np.empty((2, n1, n1))
    pairs, used = ws[2], ws[4]
    i = used[2]
    if i >= pairs.shape[0] or pairs.shape[2] != n1:
        raise IndexError("workspace: no room for another pair of this size")
    used[2] = i + 1
    return pairs[i]


@inline_kernel
def new_rows(ws: Workspace | None, n: int, like: np.ndarray) -> np.ndarray:
    """Uninitialized ``(n, k)`` feature rows for jets like ``like``, from ``ws`` or new."""
    if ws is None:
        return np.empty((n, like.shape[-1]))
    rows = ws[3]
    if rows.shape[0] != n or rows.shape[1] != like.shape[-1]:
        raise IndexError("workspace: its rows have another shape")
    return rows


@inline_kernel
def constant(v: float, like: np.ndarray) -> np.ndarray:
    """The number ``v`` as a jet with zero derivative, as long as ``like``."""
    out = np.zeros(like.shape[-1])
    out[0] = v
    return out


@inline_kernel
def offset(a: np.ndarray, c: float) -> np.ndarray:
    """``a + c`` for a plain number ``c`` (the derivative is unchanged)."""
    out = a.copy()
    out[0] += c
    return out


@inline_kernel
def lincomb(
    ca: float, a: np.ndarray, cb: float, b: np.ndarray, out: np.ndarray | None = None
) -> np.ndarray:
    """``ca a + cb b`` for plain numbers ``ca, cb``: linear, in one array instead of three.

    ``lincomb(1.0, a, 1.0, b)`` is ``a + b`` and ``lincomb(1.0, a, -1.0, b)`` is ``a - b``
    to the last bit (products by ``+-1`` are exact).
    """
    if out is None:
        out = np.empty_like(a)
    for j in range(a.shape[0]):
        out[j] = ca * a[j] + cb * b[j]
    return out


@inline_kernel
def scale(c: float, a: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``c a`` for a plain number ``c`` (linear; ``c * a`` without a new array)."""
    if out is None:
        out = np.empty_like(a)
    for j in range(a.shape[0]):
        out[j] = c * a[j]
    return out


@inline_kernel
def mul(a: np.ndarray, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``a b``, with ``d(ab) = a db + b da``."""
    if out is None:
        out = np.empty_like(a)
    a0, b0 = a[0], b[0]
    out[0] = a0 * b0
    for j in range(1, a.shape[0]):
        out[j] = a0 * b[j] + b0 * a[j]
    return out


@inline_kernel
def div(a: np.ndarray, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``a / b``, with ``d(a/b) = (da - (a/b) db) / b``."""
    if out is None:
        out = np.empty_like(a)
    b0 = b[0]
    q = a[0] / b0
    out[0] = q
    for j in range(1, a.shape[0]):
        out[j] = (a[j] - q * b[j]) / b0
    return out


@inline_kernel
def power(a: np.ndarray, k: float, out: np.ndarray | None = None) -> np.ndarray:
    """``a^k`` for a real ``k``, with ``d(a^k) = k a^(k-1) da``."""
    if out is None:
        out = np.empty_like(a)
    a0 = a[0]
    g = k * a0 ** (k - 1.0)
    out[0] = a0**k
    for j in range(1, a.shape[0]):
        out[j] = g * a[j]
    return out


@inline_kernel
def rdiv(c: float, a: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``c / a`` for a plain number ``c``, with ``d(c/a) = -(c/a) da / a``."""
    if out is None:
        out = np.empty_like(a)
    a0 = a[0]
    q = c / a0
    out[0] = q
    for j in range(1, a.shape[0]):
        out[j] = -q * a[j] / a0
    return out


@inline_kernel
def sqrt(a: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``sqrt(a)``, with ``d sqrt(a) = da / (2 sqrt(a))``."""
    if out is None:
        out = np.empty_like(a)
    r = math.sqrt(a[0]) if a[0] >= 0.0 else math.nan
    out[0] = r
    for j in range(1, a.shape[0]):
        out[j] = a[j] / (2.0 * r)
    return out


@inline_kernel
def atan2(y: np.ndarray, x: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``atan2(y, x)``, with ``d = (x dy - y dx) / (x^2 + y^2)``."""
    if out is None:
        out = np.empty_like(y)
    y0, x0 = y[0], x[0]
    out[0] = math.atan2(y0, x0)
    r2 = x0 * x0 + y0 * y0
    for j in range(1, y.shape[0]):
        out[j] = (x0 * y[j] - y0 * x[j]) / r2
    return out
