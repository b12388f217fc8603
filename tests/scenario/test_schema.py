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
    tagged,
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


# -- a tagged union: the value of one key chooses the dataclass of the section ---------------
@dataclass(frozen=True)
class Dots:
    """Dots."""

    kind: str = opt("dots", "the kind")
    radius: float = opt(0.1, "a radius", check=positive, expected="a positive radius")


@dataclass(frozen=True)
class Disc:
    """A disc, with a rule across its keys."""

    kind: str = opt("disc", "the kind")
    inner: float = opt(0.0, "inner radius")
    outer: float = opt(1.0, "outer radius")

    def check(self, path: str) -> None:
        if not self.inner < self.outer:
            raise InputError(f"{path}.inner: expected below outer, got {self.inner}")


@dataclass(frozen=True)
class Scene:
    """A root with a tagged union."""

    thing: Dots | Disc = tagged(  # noqa: RUF009
        Dots(), "the thing", tag="kind", members={"dots": Dots, "disc": Disc}
    )


def test_a_tagged_union_reads_the_member_its_tag_names():
    assert parse_section(Scene, {}) == Scene(Dots())
    assert parse_section(Scene, {"thing": {"radius": 2}}).thing == Dots("dots", 2.0)
    assert parse_section(Scene, {"thing": {"kind": "disc", "outer": 3}}).thing == Disc(
        "disc", 0.0, 3.0
    )


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"thing": {"kind": "cube"}}, "thing.kind: expected one of ['dots', 'disc'], got 'cube'"),
        ({"thing": {"kind": ["disc"]}}, "thing.kind: expected one of ['dots', 'disc'], got"),
        (
            {"thing": {"kind": "dots", "outer": 1}},
            "thing.outer: expected one of ['kind', 'radius'] for kind dots, got unknown key",
        ),
        ({"thing": {"radius": -1}}, "thing.radius: expected a positive radius, got -1"),
        ({"thing": {"kind": "disc", "inner": 2}}, "thing.inner: expected below outer, got 2"),
        ({"thing": 3}, "thing: expected a mapping, got 3"),
    ],
)
def test_a_tagged_union_names_the_key_the_member_and_its_keys(data, message):
    with pytest.raises(InputError) as err:
        parse_section(Scene, data)
    assert str(err.value).startswith(message), str(err.value)


def test_the_markdown_table_lists_each_members_keys():
    table = schema_markdown(Scene)
    assert "`thing.kind`" in table and "`dots` \\| `disc`" in table
    assert table.index("*thing.kind: `dots`*") < table.index("`thing.radius`")
    assert table.index("*thing.kind: `disc`*") < table.index("`thing.outer`")
