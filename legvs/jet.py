"""Forward-mode derivatives along the camera twist, carried as arrays ("jets").

A jet is a float array whose last axis holds a value and its derivatives: ``J[..., 0]`` is
the value and ``J[..., 1 + j]`` its derivative along twist component ``j`` (so ``J[..., 1:]``
is a row of the interaction matrix). Seeding the raw moments with ``(m, L_m)``
(:func:`legvs.features.moment_jet.moment_jet`) and evaluating a feature's value formula on
jets applies the chain rule ``L_s = (ds/dm) L_m`` exactly, with no finite differences: each
elementary rule below is written once, and a feature needs only its value formula. This
realizes DESIGN.md's "write ``L_m`` once, each feature's gradient once".

Jets are closed under numpy's linear operations: ``a + b``, ``a - b``, ``-a`` and ``c * a``,
``a / c`` for a plain number ``c`` are jets (:func:`lincomb` fuses ``ca a + cb b`` into one
array, and the in-place ``a *= c`` allocates none: each new array costs about 60 ns in a
compiled kernel, more than the arithmetic on it). Everything else goes through a function here:
adding a constant (:func:`offset`: ``a + c`` would also shift the derivatives), products,
quotients, powers, ``sqrt`` and ``atan2``. A jet may carry any number of directions,
including none (``J.shape[-1] == 1``: plain values through the same code).

All functions are compiled kernels (:mod:`legvs.kernel`) taking 1-D jets; the moment
transforms on tables of jets are in :mod:`legvs.moments.transforms`. The non-linear rules
take an optional ``out`` jet to write into instead of a new array; it may be one of the
arguments (``sqrt(t, t)``: each rule reads the values it needs before writing), so a chain
of rules on a temporary allocates once.
"""

from __future__ import annotations

import math

import numpy as np

from legvs.kernel import kernel


@kernel
def constant(v: float, like: np.ndarray) -> np.ndarray:
    """The number ``v`` as a jet with zero derivative, as long as ``like``."""
    out = np.zeros(like.shape[-1])
    out[0] = v
    return out


@kernel
def offset(a: np.ndarray, c: float) -> np.ndarray:
    """``a + c`` for a plain number ``c`` (the derivative is unchanged)."""
    out = a.copy()
    out[0] += c
    return out


@kernel
def lincomb(ca: float, a: np.ndarray, cb: float, b: np.ndarray) -> np.ndarray:
    """``ca a + cb b`` for plain numbers ``ca, cb``: linear, in one array instead of three."""
    out = np.empty_like(a)
    for j in range(a.shape[0]):
        out[j] = ca * a[j] + cb * b[j]
    return out


@kernel
def mul(a: np.ndarray, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``a b``, with ``d(ab) = a db + b da``."""
    if out is None:
        out = np.empty_like(a)
    a0, b0 = a[0], b[0]
    out[0] = a0 * b0
    for j in range(1, a.shape[0]):
        out[j] = a0 * b[j] + b0 * a[j]
    return out


@kernel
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


@kernel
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


@kernel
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


@kernel
def sqrt(a: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``sqrt(a)``, with ``d sqrt(a) = da / (2 sqrt(a))``."""
    if out is None:
        out = np.empty_like(a)
    r = math.sqrt(a[0]) if a[0] >= 0.0 else math.nan
    out[0] = r
    for j in range(1, a.shape[0]):
        out[j] = a[j] / (2.0 * r)
    return out


@kernel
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
