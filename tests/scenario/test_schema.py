"""The schema engine: typed sections, key paths in errors, strict and bounded YAML."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import pytest

from legvs.core.files import MAX_NODES, load_yaml
from legvs.errors import InputError
from legvs.scenario.schema import (
    opt,
    parse_section,
    positive,
    schema_markdown,
    to_plain,
)


@dataclass(frozen=True)
class Inner:
    """An inner section."""

    gain: float = opt(0.5, "the gain", check=positive, expected="a positive number")
    mode: str = opt("a", "a mode", choices=("a", "b"))


@dataclass(frozen=True)
class Outer:
    """The root."""

    size: tuple[int, int] = opt((2, 3), "a size")
    inner: Inner = opt(Inner(), "the inner section")  # noqa: RUF009


def test_a_mapping_parses_into_the_dataclasses_with_defaults():
    got = parse_section(Outer, {"inner": {"gain": 2}})
    assert got == Outer((2, 3), Inner(2.0, "a")) and isinstance(got.inner.gain, float)
    assert to_plain(dataclasses.asdict(got)) == {
        "size": [2, 3],
        "inner": {"gain": 2.0, "mode": "a"},
    }


@pytest.mark.parametrize(
    ("data", "key"),
    [
        ({"inner": {"gain": -1}}, "inner.gain"),
        ({"inner": {"mode": "c"}}, "inner.mode"),
        ({"size": [1, "x"]}, "size[1]"),
        ({"inner": {"gian": 1}}, "inner.gian"),
    ],
)
def test_errors_name_the_key_path(data, key):
    with pytest.raises(InputError, match=key.replace("[", r"\[").replace("]", r"\]")):
        parse_section(Outer, data)


def test_yaml_refuses_duplicate_keys_and_alias_bombs():
    with pytest.raises(InputError, match="twice"):
        load_yaml("a: 1\na: 2\n", "f.yaml")
    bomb = "a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]\n" + "".join(
        f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]\n" for i in range(1, 7)
    )
    with pytest.raises(InputError, match=str(MAX_NODES)):
        load_yaml(bomb, "f.yaml")
    assert load_yaml("x: 1e-6\n", "f.yaml") == {"x": 1e-6}  # a number, as YAML 1.2 reads it


def test_the_markdown_table_lists_every_key():
    table = schema_markdown(Outer)
    assert "`size`" in table and "`inner.gain`" in table and "the gain" in table
