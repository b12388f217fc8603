"""What the command line shows: a progress bar, run summaries, and exit statuses."""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TextIO

#: Exit status of a run by its status: 0 converged, 1 ran and did not converge,
#: 3 internal failure (an exception in the loop), 130 interrupted (as a shell reports
#: SIGINT). Invalid input exits 2 before anything runs.
EXIT_CONVERGED, EXIT_NOT_CONVERGED, EXIT_INVALID, EXIT_FAILED, EXIT_INTERRUPTED = 0, 1, 2, 3, 130
#: stdout closed by its reader (`legvs features --json | head`): 128 + SIGPIPE, as a shell
EXIT_BROKEN_PIPE = 141


#: Longest error line the command line prints [characters] (a safety net: messages quote
#: at most 80 characters of a received value, see legvs.errors.quote).
MESSAGE_LIMIT = 500


def write_stdout(text: str) -> None:
    """Write ``text`` to stdout and flush it.

    Raises:
        InputError: stdout is closed or cannot take the text (``/dev/full``, a full disk);
            stdout is then pointed at ``/dev/null``, so that Python's own flush at exit
            does not fail again.
    """
    import os

    from legvs.errors import InputError

    out = sys.stdout
    if out is None:
        raise InputError("stdout: expected an open output, got it closed")
    try:
        # in pieces: one huge write to a pipe whose reader has gone can report success
        for i in range(0, len(text), 1 << 16):
            out.write(text[i : i + (1 << 16)])
        out.flush()
    except BrokenPipeError:
        raise  # the reader has enough: the command line's exit status 141
    except (OSError, ValueError) as exc:  # ValueError: a closed file object
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), out.fileno())
        except (OSError, ValueError):
            pass
        reason = getattr(exc, "strerror", None) or "a closed file"
        raise InputError(f"stdout: expected a writable output, got {reason}") from None


def one_line(message: str) -> str:
    """An error message as one line of at most :data:`MESSAGE_LIMIT` characters."""
    text = " ".join(message.split())
    return text if len(text) <= MESSAGE_LIMIT else text[: MESSAGE_LIMIT - 3] + "..."


def exit_code(status: str) -> int:
    """The exit status of a run that ended with ``status``."""
    return {
        "converged": EXIT_CONVERGED,
        "failed": EXIT_FAILED,
        "interrupted": EXIT_INTERRUPTED,
    }.get(status, EXIT_NOT_CONVERGED)


def exit_code_of_many(statuses: list[str]) -> int:
    """One exit status for several runs: the most severe of theirs."""
    codes = [exit_code(s) for s in statuses] or [EXIT_CONVERGED]
    for code in (EXIT_INTERRUPTED, EXIT_FAILED, EXIT_NOT_CONVERGED):
        if code in codes:
            return code
    return EXIT_CONVERGED


#: Seconds between two plain progress lines when stderr is not a terminal (a batch log).
PLAIN_PERIOD_S = 5.0
#: Seconds between two redraws of the live line on a terminal.
LIVE_PERIOD_S = 0.1


class Progress:
    """Progress of a long command on stderr, for a person and for a batch log.

    On a terminal a live line (``\\r``, redrawn at most every :data:`LIVE_PERIOD_S`): a bar,
    ``done/total``, the rate and the time left; when stderr is not a terminal, a plain line
    every :data:`PLAIN_PERIOD_S` seconds with the same numbers, and a last one at
    :meth:`done` (a command shorter than a period writes none); nothing when ``quiet``.
    The time left assumes the rate holds to ``total`` (for a run: its iteration budget, so
    it is an upper bound when the run converges early).

    Args:
        label: What is running (``er2/legendre``, ``compare 2/3 geometric``).
        quiet: Write nothing.
        unit: What is counted (``it``, ``runs``, ``frames``).
        stream: Where to write (default ``sys.stderr`` at each write).
        clock: Seconds, monotonic (for tests).
    """

    def __init__(
        self,
        label: str,
        quiet: bool = False,
        unit: str = "it",
        stream: TextIO | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.label, self.unit, self.quiet = label, unit, quiet
        self._stream, self._clock = stream, clock
        out = self._out()
        self.live = bool(getattr(out, "isatty", lambda: False)()) if out is not None else False
        self.enabled = not quiet and out is not None
        self._t0 = clock()
        self._last = -math.inf if self.live else self._t0  # a batch log: after a period
        self._wrote = False
        self._done, self._total, self._note = 0, None, ""
        self._width = 0

    def _out(self) -> TextIO | None:
        return self._stream if self._stream is not None else sys.stderr

    def __call__(self, k: int, total: int | None, note: object = "") -> None:
        """Item ``k`` (from 0) of ``total`` (None: unknown) is done; ``note``: a short
        status shown after the numbers (a number is ignored)."""
        self._done, self._total = k + 1, total
        self._note = note if isinstance(note, str) else ""
        if not self.enabled:
            return
        now = self._clock()
        if now - self._last < (LIVE_PERIOD_S if self.live else PLAIN_PERIOD_S):
            return
        self._last = now
        self._write(self.line(now))
        self._wrote = True

    def line(self, now: float | None = None) -> str:
        """The progress line (no line end): ``label: [bar] done/total unit, rate, time left``."""
        elapsed = max((self._clock() if now is None else now) - self._t0, 1e-9)
        k, n = self._done, self._total
        rate = k / elapsed
        parts = [f"{k}/{n} {self.unit}" if n else f"{k} {self.unit}"]
        parts.append(f"{rate:.3g} {self.unit}/s")
        if n and rate > 0 and k < n:
            parts.append(f"{_duration((n - k) / rate)} left at most")
        parts.append(f"{_duration(elapsed)} so far")
        text = ", ".join(parts) + (f"  {self._note[:60]}" if self._note else "")
        if self.live and n:
            filled = min(30, int(30 * k / n))
            text = f"[{'#' * filled}{'.' * (30 - filled)}] " + text
        return f"{self.label}: {text}"

    def _write(self, text: str) -> None:
        out = self._out()
        if out is None:
            return
        try:
            if self.live:
                pad = " " * max(0, self._width - len(text))
                out.write("\r" + text + pad)
                self._width = len(text)
            else:
                out.write(text + "\n")
            out.flush()
        except (OSError, ValueError):  # a closed or full stderr: progress is not worth failing
            self.enabled = False

    def done(self) -> None:
        """Clear the live line; write the last plain line (when anything was counted)."""
        if not self.enabled:
            return
        if self.live:
            self._write(" " * self._width)
            out = self._out()
            if out is not None and self._width:
                try:
                    out.write("\r")
                    out.flush()
                except (OSError, ValueError):
                    pass
            self._width = 0
        elif self._wrote:  # a command shorter than a period writes nothing to a log
            self._write(self.line())
        self.enabled = False


def _duration(seconds: float) -> str:
    """``42 s``, ``3 min 05 s``, ``2 h 07 min``."""
    s = round(seconds)
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


def print_summary(summary: dict[str, object], directory: Path) -> None:
    """The summary of one run, as ``legvs run`` prints it."""

    def fmt(v: object, unit: str = "", scale: float = 1.0, digits: str = ".3g") -> str:
        return "n/a" if v is None else f"{float(v) * scale:{digits}}{unit}"  # type: ignore[arg-type]

    print(f"scenario   {summary['scenario']} ({summary['backend']}, {summary['features']})")
    print(f"status     {summary['status']}: {summary['message']}")
    print(
        f"iterations {summary['iterations']}   simulated {fmt(summary['sim_time_s'], ' s')}"
        f"   wall {fmt(summary['wall_time_s'], ' s')}"
    )
    print(
        f"final      |s - s*| = {fmt(summary['final_feature_error'])}   "
        f"translation {fmt(summary['final_translation_error_m'], ' mm', 1e3)}   "
        f"rotation {fmt(summary['final_rotation_error_deg'], ' deg')}"
    )
    print(
        f"cond(L^)   {fmt(summary['min_condition_number'])} .. "
        f"{fmt(summary['max_condition_number'])}"
    )
    print(f"written    {directory}/")
