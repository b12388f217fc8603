"""What the command line shows: a progress bar, run summaries, and exit statuses."""

from __future__ import annotations

import sys
import time
from pathlib import Path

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


class Progress:
    """A one-line progress bar on a terminal (silent when stderr is not a TTY)."""

    def __init__(self, label: str) -> None:
        self.label = label
        self.enabled = sys.stderr.isatty()
        self.last = 0.0

    def __call__(self, k: int, total: int, _: float) -> None:
        now = time.monotonic()
        if not self.enabled or now - self.last < 0.1:
            return
        self.last = now
        n = int(30 * (k + 1) / total)
        sys.stderr.write(f"\r{self.label} [{'#' * n}{'.' * (30 - n)}] {k + 1}/{total}")
        sys.stderr.flush()

    def done(self) -> None:
        if self.enabled:
            sys.stderr.write("\r" + " " * (len(self.label) + 50) + "\r")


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
