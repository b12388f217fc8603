"""Numeric command-line options, read with their bounds (``type=`` of ``argparse``).

Every numeric option of ``legvs`` is read by :func:`integer`, :func:`number` or
:func:`numbers`: its text must be a plain decimal literal (at most :data:`MAX_LITERAL`
characters, so no integer past Python's integer-string limit is ever converted), its value
finite (no ``inf``, ``nan`` or ``1e400``) and within the option's documented bounds. A
refused value is one line naming the option (:class:`Parser` turns every ``argparse`` error
into a :class:`~legvs.errors.LegvsError`: exit 2, no usage block, no traceback).
"""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Callable
from typing import NoReturn

from legvs.errors import LegvsError, quote

#: Longest numeric literal read from a command line [characters].
MAX_LITERAL = 40
#: Most runs of ``legvs sweep --runs``, workers of ``--workers``, and the seeds ``--seed``.
MAX_RUNS, MAX_WORKERS, SEED_RANGE = 1_000_000, 1024, (0, 2**63 - 1)
#: Largest pixel noise of ``legvs sweep --noise`` [pixel].
MAX_NOISE_PX = 1000.0

_INTEGER = re.compile(r"[-+]?[0-9]+")
_NUMBER = re.compile(r"[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?")


class OptionError(LegvsError):
    """A command-line option or argument that cannot be used."""


class Parser(argparse.ArgumentParser):
    """``argparse`` whose errors are one line and exit 2 (a :class:`OptionError`), like
    every other invalid input of legvs."""

    def error(self, message: str) -> NoReturn:
        raise OptionError(f"{message} (see {self.prog} --help)")


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Shows the defaults that are values (not None, False or an empty list, which the help
    text words itself), keeps the descriptions' line breaks."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        if action.default in (None, False, []) or "default" in (action.help or ""):
            return action.help
        return super()._get_help_string(action)


def _bounds(lo: float, hi: float, lo_open: bool) -> str:
    return f"{'(' if lo_open else '['}{lo:g}, {hi:g}]"


def integer(lo: int, hi: int, expected: str = "") -> Callable[[str], int]:
    """The ``type=`` of an integer option in ``[lo, hi]`` (``expected``: how an error words
    it, default ``an integer in [lo, hi]``)."""
    expected = expected or f"an integer in [{lo}, {hi}]"

    def parse(text: str) -> int:
        t = text.strip()
        if len(t) <= MAX_LITERAL and _INTEGER.fullmatch(t) and lo <= int(t) <= hi:
            return int(t)
        raise argparse.ArgumentTypeError(f"expected {expected}, got {quote(text)}")

    parse.__name__ = "integer"
    return parse


def _number(text: str, lo: float, hi: float, lo_open: bool) -> float | None:
    t = text.strip()
    if len(t) > MAX_LITERAL or not _NUMBER.fullmatch(t):
        return None
    x = float(t)
    if not math.isfinite(x) or x > hi or x < lo or (lo_open and x == lo):
        return None
    return x


def number(lo: float, hi: float, lo_open: bool = False) -> Callable[[str], float]:
    """The ``type=`` of a finite number option in ``[lo, hi]`` (``(lo, hi]`` if ``lo_open``)."""

    def parse(text: str) -> float:
        x = _number(text, lo, hi, lo_open)
        if x is None:
            raise argparse.ArgumentTypeError(
                f"expected a number in {_bounds(lo, hi, lo_open)}, got {quote(text)}"
            )
        return x

    parse.__name__ = "number"
    return parse


def numbers(lo: float, hi: float, most: int = 1000) -> Callable[[str], list[float]]:
    """The ``type=`` of a comma-separated list of 1 to ``most`` numbers in ``[lo, hi]``."""

    def parse(text: str) -> list[float]:
        parts = text.split(",")
        values = [_number(p, lo, hi, False) for p in parts[: most + 1]]
        if len(parts) > most or not parts or any(v is None for v in values):
            raise argparse.ArgumentTypeError(
                f"expected 1 to {most} comma-separated numbers in {_bounds(lo, hi, False)}, "
                f"got {quote(text)}"
            )
        return values  # type: ignore[return-value]

    parse.__name__ = "numbers"
    return parse


def add_set_option(parser: argparse.ArgumentParser) -> None:
    """``--set KEY.PATH=VALUE`` (repeatable): one scenario override, as every command reads it."""
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY.PATH=VALUE",
        help="override a scenario value (YAML syntax), e.g. control.gain=0.3; repeatable",
    )
