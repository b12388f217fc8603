"""The exception hierarchy of legvs.

Every error that legvs raises on purpose derives from :class:`LegvsError`, so callers can
catch one type. User errors (bad input) carry a message that names what was expected and
what was received; the command line prints that message without a traceback.
"""

from __future__ import annotations

import reprlib

#: Longest excerpt of a received value quoted in an error message [characters].
QUOTE_LIMIT = 80

_SHORT = reprlib.Repr()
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
