"""Forward-mode derivatives along the six twist directions.

A :class:`Jet` is a value ``v`` (scalar or array) together with ``d = dv/dt`` per unit
camera twist: ``d[..., j]`` is the derivative along twist component ``j``, i.e. the row of
the interaction matrix. Seeding the raw moments with ``d = L_m`` and evaluating a feature's
formula on jets applies the chain rule ``L_s = (ds/dm) L_m`` exactly (no finite
differences): each elementary rule below is written once, and a feature needs only its
value formula. This realizes DESIGN.md's "write L_m once, each feature's gradient once".
"""

from __future__ import annotations

import numpy as np

Number = float | int | np.ndarray


class Jet:
    """Value with its derivative along the 6 twist components (``d.shape == v.shape + (6,)``)."""

    __slots__ = ("d", "v")

    def __init__(self, v: Number, d: np.ndarray) -> None:
        self.v = v
        self.d = d

    # -- helpers -------------------------------------------------------------------------
    @staticmethod
    def _col(x: Number) -> Number:
        return x[..., None] if isinstance(x, np.ndarray) else x

    def __getitem__(self, idx: object) -> Jet:
        return Jet(self.v[idx], self.d[idx])  # type: ignore[index]

    @property
    def shape(self) -> tuple[int, ...]:
        return np.shape(self.v)

    # -- arithmetic ----------------------------------------------------------------------
    def __add__(self, o: Jet | Number) -> Jet:
        if isinstance(o, Jet):
            return Jet(self.v + o.v, self.d + o.d)
        v = self.v + o
        return Jet(v, np.broadcast_to(self.d, (*np.shape(v), 6)))

    __radd__ = __add__

    def __neg__(self) -> Jet:
        return Jet(-self.v, -self.d)

    def __sub__(self, o: Jet | Number) -> Jet:
        return self + (-o)

    def __rsub__(self, o: Number) -> Jet:
        return (-self) + o

    def __mul__(self, o: Jet | Number) -> Jet:
        if isinstance(o, Jet):
            return Jet(self.v * o.v, self._col(self.v) * o.d + self._col(o.v) * self.d)
        return Jet(self.v * o, self.d * self._col(o))

    __rmul__ = __mul__

    def __truediv__(self, o: Jet | Number) -> Jet:
        if isinstance(o, Jet):
            q = self.v / o.v
            return Jet(q, (self.d - self._col(q) * o.d) / self._col(o.v))
        return Jet(self.v / o, self.d / self._col(o))

    def __rtruediv__(self, o: Number) -> Jet:
        q = o / self.v
        return Jet(q, -self._col(q / self.v) * self.d)

    def __pow__(self, k: Number) -> Jet:
        vk = self.v**k
        return Jet(vk, self._col(k * self.v ** (np.asarray(k) - 1)) * self.d)


def sqrt(x: Jet) -> Jet:
    """``sqrt(x)`` with ``d sqrt(x) = dx / (2 sqrt(x))``."""
    r = np.sqrt(x.v)
    return Jet(r, x.d / Jet._col(2.0 * r))


def atan2(y: Jet, x: Jet) -> Jet:
    """``atan2(y, x)`` with ``d = (x dy - y dx) / (x^2 + y^2)``."""
    r2 = x.v * x.v + y.v * y.v
    return Jet(np.arctan2(y.v, x.v), (Jet._col(x.v) * y.d - Jet._col(y.v) * x.d) / Jet._col(r2))


def constant(v: float) -> Jet:
    """A jet with zero derivative."""
    return Jet(v, np.zeros(6))
