"""Signals: SIGTERM handled like Ctrl-C, and sections that an interrupt cannot cut.

``legvs`` turns SIGINT (Ctrl-C) and SIGTERM (``kill PID``, a job scheduler's stop) into
one event, :class:`KeyboardInterrupt` in the main thread, so that every command stops the
same way: the loop ends with status ``interrupted``, the record is written and the
command exits 130. While a record's files are written (:func:`deferred`), both signals
are held and delivered when the section ends, so a record is never left half-written by
an interrupt.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType

#: The signals that mean "stop now, keep what is done".
STOP_SIGNALS: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM)


class Interrupted(KeyboardInterrupt):
    """An interrupt that says what it cut short (its message is shown on stderr)."""


_received = [0]  # stop signals seen by terminate_as_interrupt's handler


def _raise_interrupt(signum: int, frame: FrameType | None) -> None:
    _received[0] += 1
    raise KeyboardInterrupt


def received() -> int:
    """How many stop signals the handler of :func:`terminate_as_interrupt` has raised.

    Compiled code (Numba) that a :class:`KeyboardInterrupt` lands in may turn it into
    another exception (``SystemError: ... returned a result with an exception set``);
    comparing this count before and after tells that such a failure was an interrupt.
    """
    return _received[0]


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextlib.contextmanager
def terminate_as_interrupt() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`KeyboardInterrupt` like Ctrl-C does.

    Both signals are counted (:func:`received`). The previous handlers are restored on
    exit. Outside the main thread this does nothing (Python delivers signals to the main
    thread only).
    """
    if not _main_thread():
        yield
        return
    previous = {s: signal.signal(s, _raise_interrupt) for s in STOP_SIGNALS}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM during the block; deliver them (once) when it ends.

    Raises:
        KeyboardInterrupt: at the end of the block, if a stop signal arrived within it.
    """
    if not _main_thread():
        yield
        return
    pending: list[int] = []

    def hold(signum: int, frame: FrameType | None) -> None:
        pending.append(signum)

    previous = {s: signal.signal(s, hold) for s in STOP_SIGNALS}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    if pending:
        raise KeyboardInterrupt


def ignore_stop_signals() -> None:
    """Make this process ignore Ctrl-C (a pool worker: its parent decides when it stops).

    On Linux the process also receives SIGTERM when its parent dies (``PR_SET_PDEATHSIG``),
    so a worker never outlives a killed sweep.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    with contextlib.suppress(Exception):  # Linux only; elsewhere the parent terminates them
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGTERM), 0, 0, 0)  # PR_SET_PDEATHSIG = 1
