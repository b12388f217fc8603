"""Every command is one module in ``COMMANDS``: its sub-parser, its handler, its dispatch."""

from __future__ import annotations

import ast
import contextlib
from pathlib import Path

import pytest

from legvs.cli import main as cli

CLI = Path(cli.__file__).parent


def _defines_add_parser(path: Path) -> bool:
    tree = ast.parse(path.read_text())
    return any(isinstance(n, ast.FunctionDef) and n.name == "add_parser" for n in tree.body)


def test_every_command_module_is_registered_with_the_contract():
    modules = {f"legvs.cli.{p.stem}" for p in CLI.glob("*.py") if _defines_add_parser(p)}
    assert modules == {c.__name__ for c in cli.COMMANDS}
    for command in cli.COMMANDS:
        assert callable(command.main) and isinstance(command.COMPILES, bool), command
    sub = cli.build_parser()._subparsers._group_actions[0]
    assert list(sub.choices) == [c.NAME for c in cli.COMMANDS]  # the order of --help


def test_a_command_runs_its_own_module_main(monkeypatch, tmp_path):
    from legvs.cli import validate

    seen = []
    monkeypatch.setattr(validate, "main", lambda args: seen.append(args.files) or 7)
    assert cli.main(["validate", str(tmp_path / "a.yaml")]) == 7
    assert seen == [[str(tmp_path / "a.yaml")]]


@pytest.mark.parametrize("compiles", [True, False])
def test_only_servo_commands_say_what_they_compiled(monkeypatch, capsys, compiles):
    from legvs.cli import features
    from legvs.core import kernel

    notes = []

    class Log:
        outer, seconds, kernels = ["k"], 1.0, ["k"]

    def compiling(note):
        notes.append(note)
        return contextlib.nullcontext(Log())

    monkeypatch.setattr(kernel, "compiling", compiling)
    monkeypatch.setattr(features, "COMPILES", compiles)
    monkeypatch.setattr(features, "main", lambda args: 0)
    assert cli.main(["features", "--json"]) == 0
    assert len(notes) == int(compiles)
    err = capsys.readouterr().err
    assert ("legvs: compiled 1 numeric kernels in 1.0 s (k;" in err) == compiles
