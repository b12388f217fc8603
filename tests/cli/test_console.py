"""What the command line shows: one-line errors, exit statuses, the progress bar."""

from __future__ import annotations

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


def test_progress_is_silent_off_a_terminal(capsys):
    bar = Progress("run")
    bar(0, 10, 0.0)
    bar.done()
    assert capsys.readouterr().err == ""
