"""What the command line shows: one-line errors, exit statuses, the progress bar."""

from __future__ import annotations

import io

from legvs.cli.console import (
    EXIT_CONVERGED,
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_NOT_CONVERGED,
    MESSAGE_LIMIT,
    Progress,
    exit_code,
    exit_code_of_many,
    one_line,
)


def test_one_line_joins_and_bounds_a_message():
    assert one_line("a\n  b\tc") == "a b c"
    long = one_line("x" * 10_000)
    assert len(long) == MESSAGE_LIMIT and long.endswith("...")


def test_exit_codes_of_statuses():
    assert exit_code("converged") == EXIT_CONVERGED
    assert exit_code("false_equilibrium") == EXIT_NOT_CONVERGED
    assert exit_code("failed") == EXIT_FAILED and exit_code("interrupted") == EXIT_INTERRUPTED


def test_the_most_severe_status_of_several_runs_wins():
    assert exit_code_of_many([]) == EXIT_CONVERGED
    assert exit_code_of_many(["converged", "max_iterations"]) == EXIT_NOT_CONVERGED
    assert exit_code_of_many(["failed", "interrupted", "converged"]) == EXIT_INTERRUPTED


def test_a_short_command_writes_no_progress_to_a_log(capsys):
    bar = Progress("run")
    bar(0, 10, 0.0)
    bar.done()
    assert capsys.readouterr().err == ""


class _Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


class _Stream(io.StringIO):
    def __init__(self, tty: bool) -> None:
        super().__init__()
        self.tty = tty

    def isatty(self) -> bool:
        return self.tty


def test_a_batch_log_gets_a_plain_line_every_period():
    clock, log = _Clock(), _Stream(tty=False)
    bar = Progress("er2/legendre", stream=log, clock=clock)
    for k in range(1200):  # 100 iterations a second for 12 s
        clock.t = 100.0 + (k + 1) / 100
        bar(k, 3000)
    bar.done()
    lines = log.getvalue().splitlines()
    assert "\r" not in log.getvalue() and len(lines) == 3  # at 5 s, 10 s, and the end
    assert lines[0] == "er2/legendre: 500/3000 it, 100 it/s, 25 s left at most, 5 s so far"
    assert lines[-1].startswith("er2/legendre: 1200/3000 it, 100 it/s, 18 s left at most")


def test_a_terminal_gets_one_live_line_and_quiet_gets_nothing():
    clock, tty = _Clock(), _Stream(tty=True)
    bar = Progress("compare 1/2 legendre", stream=tty, clock=clock)
    for k in range(50):
        clock.t = 100.0 + 0.0625 * (k + 1)  # exact in binary
        bar(k, 100, "|s - s*| = 0.1")
    bar.done()
    text = tty.getvalue()
    assert "\n" not in text and text.count("\r") == 27  # 25 redraws at <= 10 Hz, the clearing
    assert "[##############................] 49/100 it, 16 it/s, 3 s left at most" in text
    assert text.endswith("\r") and "|s - s*| = 0.1" in text
    quiet = _Stream(tty=True)
    bar = Progress("run", quiet=True, stream=quiet, clock=clock)
    bar(0, 10)
    bar.done()
    assert quiet.getvalue() == ""


def test_progress_of_an_unknown_total_counts_and_rates():
    clock, log = _Clock(), _Stream(tty=False)
    bar = Progress("replay", unit="frames", stream=log, clock=clock)
    clock.t = 106.0
    bar(299, None)
    assert log.getvalue() == "replay: 300 frames, 50 frames/s, 6 s so far\n"


def test_a_run_logs_plain_progress_unless_quiet(monkeypatch, capsys, tmp_path):
    from pathlib import Path

    from legvs.cli import console
    from legvs.cli import main as cli

    monkeypatch.setattr(console, "PLAIN_PERIOD_S", 0.0)  # a line per iteration
    sc = str(Path(__file__).parents[2] / "scenarios" / "sim_quad.yaml")
    argv = ["run", sc, "--set", "control.max_iterations=5", "--set", "output.plots=false"]
    for quiet in (False, True):
        flags = ["--out", str(tmp_path / f"run-{quiet}"), *(["--quiet"] if quiet else [])]
        cli.main([*argv, *flags])
        err = capsys.readouterr().err
        lines = [ln for ln in err.splitlines() if ln.startswith("sim_quad/legendre: ")]
        if quiet:
            assert err == ""
        else:
            assert "\r" not in err and lines[0].startswith("sim_quad/legendre: 1/5 it, ")
            assert len(lines) == 6 and "it/s" in lines[-1]  # each iteration, and the last
