"""The exception hierarchy of legvs.

Every error that legvs raises on purpose derives from :class:`LegvsError`, so callers can
catch one type. User errors (bad input) carry a message that names what was expected and
what was received; the command line prints that message without a traceback.
"""

from __future__ import annotations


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
        from legvs.schema import quote  # one quoting rule: at most 80 characters

        raise InputError(f"{what}: expected {expected}, got {quote(got)}")
