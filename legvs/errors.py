"""The exception hierarchy of legvs.

Every error that legvs raises on purpose derives from :class:`LegvsError`, so callers can
catch one type. User errors (bad input) carry a message that names what was expected and
what was received; the command line prints that message without a traceback.
"""

from __future__ import annotations

import math
import numbers
import reprlib
import sys
from typing import Any

#: Longest excerpt of a received value quoted in an error message [characters].
QUOTE_LIMIT = 80
#: Largest magnitude of an integer that a float holds (``float(n)`` overflows beyond it).
MAX_FLOAT_INT = int(sys.float_info.max)
#: Most digits of an integer literal read as a number (beyond, a :class:`LongInteger`):
#: Python's integer-string limit, so that reading one is never an error of its own.
MAX_INT_DIGITS = 4300


def _digits(n: int) -> int:
    """Decimal digits of ``|n|`` (exact, without converting it to a string)."""
    n = abs(n)
    d = max(1, int(n.bit_length() * 0.30102999566398120) + 1)
    return d - 1 if d > 1 and n < 10 ** (d - 1) else d


class _Short(reprlib.Repr):
    def repr_int(self, x: int, level: int) -> str:
        # a long integer by its size: never str() of one past Python's limit, and never a
        # cut "1000...000" that hides how large it is
        if x.bit_length() > 128:
            return f"<an integer of {_digits(x)} digits>"
        return super().repr_int(x, level)


_SHORT = _Short()
_SHORT.maxstring = _SHORT.maxother = QUOTE_LIMIT
_SHORT.maxlevel, _SHORT.maxlist, _SHORT.maxtuple, _SHORT.maxdict = 3, 8, 8, 8


def quote(value: object) -> str:
    """``repr(value)``, cut to :data:`QUOTE_LIMIT` characters (error messages stay one line).

    The work is bounded too: containers are shown 3 levels deep and 8 items wide, so
    quoting a huge (or alias-expanded) value costs no more than quoting a small one.
    """
    text = _SHORT.repr(value)
    return text if len(text) <= QUOTE_LIMIT else text[: QUOTE_LIMIT - 3] + "..."


class LegvsError(Exception):
    """Root of all legvs errors."""


class InputError(LegvsError, ValueError):
    """Invalid user input: a value, shape, option or key that cannot be used."""


class DegenerateError(LegvsError, ArithmeticError):
    """A feature is undefined at this configuration (zero area, isotropic tensor, ...)."""


class TargetLost(LegvsError):
    """The target is not (fully) seen: out of view, behind the camera, or wrongly segmented."""


class UnreachableError(InputError):
    """A requested pose is outside the robot's workspace or joint limits."""


def expect(condition: bool, what: str, expected: str, got: object) -> None:
    """Raise :class:`InputError` with a uniform message unless ``condition`` holds.

    Args:
        condition: The check that must hold.
        what: Name of the offending input (argument, key path or field).
        expected: Plain-words description of a valid value.
        got: The value received.
    """
    if not condition:
        raise InputError(f"{what}: expected {expected}, got {quote(got)}")


class LongInteger:
    """An integer literal of more than :data:`MAX_INT_DIGITS` digits, as a file or a request
    wrote it: the readers (YAML, JSON) return this token instead of failing, so that the
    check of the key that holds it refuses it (it is no number) in one line naming the key.

    Attributes:
        digits: How many digits the literal has.
    """

    __slots__ = ("digits",)

    def __init__(self, digits: int) -> None:
        self.digits = digits

    def __repr__(self) -> str:
        return f"<an integer of {self.digits} digits>"


def long_integer_or_int(text: str) -> int | LongInteger:
    """An integer literal (decimal digits, a sign, ``_`` separators) as an ``int``, or a
    :class:`LongInteger` when it has more than :data:`MAX_INT_DIGITS` digits."""
    digits = sum(c.isdigit() for c in text)
    return LongInteger(digits) if digits > MAX_INT_DIGITS else int(text.replace("_", ""))


def is_number(value: object) -> bool:
    """A real number (``int``, ``float``, NumPy scalars), not a boolean."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def finite_float(value: object, what: str, expected: str = "a finite number") -> float:
    """``value`` as a finite float: the one check of every number legvs reads.

    Integers beyond :data:`MAX_FLOAT_INT` (``10**400``), which ``float()`` cannot hold,
    infinities, NaN, booleans, strings and :class:`LongInteger` are refused.

    Raises:
        InputError: ``<what>: expected <expected>, got <value>``.
    """
    if is_number(value):
        try:
            x = float(value)  # type: ignore[arg-type]
        except (OverflowError, ValueError):
            x = math.nan
        if math.isfinite(x):
            return x
    raise InputError(f"{what}: expected {expected}, got {quote(value)}")


def float_array(value: object, what: str, expected: str = "finite numbers") -> Any:
    """``value`` (a number, a nested list or an array of numbers) as a float array with
    every entry finite.

    Raises:
        InputError: ``<what>: expected <expected>, got <value>`` for entries that are not
            numbers, ragged lists, integers no float holds, infinities or NaN.
    """
    import numpy as np

    representable(value, what, expected)
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{what}: expected {expected}, got {quote(value)}") from None
    if not np.all(np.isfinite(a)):
        raise InputError(f"{what}: expected {expected}, got {quote(value)}")
    return a


#: Most items :func:`representable` looks at (larger inputs are arrays, checked by NumPy).
_MAX_WALK = 1_000_000


def representable(value: object, what: str, expected: str = "numbers a float holds") -> None:
    """Refuse integers that no float holds (``|n| > 1.8e308``) and :class:`LongInteger`
    tokens anywhere in ``value`` (nested lists, tuples, object arrays); other values pass
    (their own checks follow). Used at the entry of the API (``Servo.step``) and by
    :func:`float_array`.

    Raises:
        InputError: ``<what>: expected <expected>, got <value>``.
    """
    stack, seen = [value], 0
    while stack and seen < _MAX_WALK:
        v = stack.pop()
        seen += 1
        if isinstance(v, LongInteger) or (
            isinstance(v, int) and not isinstance(v, bool) and abs(v) > MAX_FLOAT_INT
        ):
            raise InputError(f"{what}: expected {expected}, got {quote(value)}")
        if isinstance(v, list | tuple):
            stack.extend(v)
        elif getattr(v, "dtype", None) is not None and getattr(v.dtype, "kind", "") == "O":
            stack.extend(v.ravel().tolist())  # type: ignore[attr-defined]


def check_numbers(**values: object) -> None:
    """:func:`representable` on each keyword argument, named by its keyword: the guard at
    the entry of an API function (``check_numbers(plane=plane, t=t)``)."""
    for what, value in values.items():
        representable(value, what)
