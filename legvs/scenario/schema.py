"""A small schema engine: frozen dataclasses as schemas, parsed from YAML-like mappings.

A schema is a tree of frozen dataclasses whose fields are declared with :func:`opt`
(default, one-line doc, choices or a range check) or :func:`tagged` (one of several
dataclasses, chosen by the value of one of its keys: a tagged union). :func:`parse_section`
converts a mapping into it, checking keys, types, choices and ranges, then calls a
dataclass's own ``check(path)`` for its rules across keys; every error names the exact key
path (``control.gain``, ``camera.resolution[1]``) and, in a union's member, the member
(``for kind points``). :func:`schema_markdown` documents every key. Nothing here knows legvs:
the scenario schema is :mod:`legvs.scenario.spec`, the fields are declared with
:mod:`legvs.core.fields`.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Mapping
from typing import Any

import yaml

from legvs.core.fields import non_negative, opt, positive, tagged
from legvs.errors import InputError, finite_float, quote

__all__ = [
    "fail",
    "non_negative",
    "opt",
    "parse_section",
    "positive",
    "quote",
    "schema_markdown",
    "tagged",
    "to_plain",
]

#: Longest string a schema accepts [characters] and most items in one of its lists.
MAX_STRING, MAX_ITEMS = 10_000, 10_000
#: Integers a schema accepts: 64-bit, ``[-2^63, 2^63)`` (NumPy and every file format hold them).
INT_RANGE = (-(2**63), 2**63)


def _type_name(tp: Any) -> str:
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        return " or ".join("null" if a is type(None) else _type_name(a) for a in args)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of {_type_name(args[0])}"
        return f"a list of {len(args)} {_type_name(args[0])}s"
    if origin is dict:
        return "a mapping"
    if dataclasses.is_dataclass(tp):
        return "a mapping"
    return {float: "number", int: "integer", bool: "boolean", str: "string"}.get(tp, str(tp))


def fail(path: str, expected: str, got: object) -> InputError:
    """The error of the key ``path``: ``path: expected <expected>, got <value>``."""
    return InputError(f"{path}: expected {expected}, got {quote(got)}")


def _convert(value: Any, tp: Any, path: str) -> Any:
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        if value is None:
            if type(None) in args:
                return None
            raise fail(path, _type_name(tp), value)
        options = [a for a in args if a is not type(None)]

        def is_mapping(a: Any) -> bool:
            return typing.get_origin(a) is dict or dataclasses.is_dataclass(a)

        # a mapping picks the mapping branch (e.g. an adaptive gain), anything else the other
        options = [a for a in options if is_mapping(a) == isinstance(value, Mapping)] or options
        return _convert(value, options[0], path)
    if dataclasses.is_dataclass(tp):
        return parse_section(tp, value, path)
    if origin is dict:
        if not isinstance(value, Mapping):
            raise fail(path, "a mapping", value)
        if len(value) > MAX_ITEMS:
            raise fail(path, f"at most {MAX_ITEMS} keys", f"{len(value)} keys")
        return dict(value)
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise fail(path, _type_name(tp), value)
        if len(args) == 2 and args[1] is Ellipsis:
            if len(value) > MAX_ITEMS:
                raise fail(path, f"at most {MAX_ITEMS} items", f"{len(value)} items")
            item_types = [args[0]] * len(value)
        else:
            if len(value) != len(args):
                raise fail(path, _type_name(tp), value)
            item_types = list(args)
        return tuple(
            _convert(v, t, f"{path}[{i}]")
            for i, (v, t) in enumerate(zip(value, item_types, strict=True))
        )
    if tp is float:
        if not isinstance(value, int | float):  # numbers only: not "1" nor a LongInteger
            raise fail(path, "a finite number", value)
        return finite_float(value, path)  # refuses 10**400, which no float holds
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise fail(path, "an integer", value)
        if not INT_RANGE[0] <= value < INT_RANGE[1]:
            raise fail(path, "an integer in [-2^63, 2^63)", value)
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise fail(path, "true or false", value)
        return value
    if tp is str:
        if not isinstance(value, str):
            raise fail(path, "a string", value)
        if len(value) > MAX_STRING:
            raise fail(path, f"a string of at most {MAX_STRING} characters", value)
        return value
    raise TypeError(f"unsupported schema type {tp!r}")  # a bug in the schema, not user input


def _one_of(choices: Any) -> str:
    """``one of ['a', 'b']``, or the one choice itself."""
    choices = list(choices)
    return str(choices[0]) if len(choices) == 1 else f"one of {choices}"


def parse_section(cls: type, data: Any, path: str = "", within: str = "") -> Any:
    """Build the dataclass ``cls`` from a mapping, checking keys, types, choices, ranges,
    then the dataclass's own ``check(path)`` (its rules across keys), if it has one.

    Args:
        within: Said after the expected value of an unknown key or a wrong choice (``for
            kind points``: the member of a tagged union).
    """
    where = path or "scenario"
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise fail(where, "a mapping", data)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = [k for k in data if k not in fields]
    if unknown:
        key = f"{path}.{unknown[0]}" if path else str(unknown[0])
        raise InputError(
            f"{key}: expected one of {sorted(fields)}{within}, got unknown key {quote(unknown[0])}"
        )
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for name, f in fields.items():
        if name not in data:
            continue
        key = f"{path}.{name}" if path else name
        meta = f.metadata
        if meta.get("members"):
            kwargs[name] = _parse_tagged(data[name], f, key)
            continue
        value = _convert(data[name], hints[name], key)
        if meta.get("choices") and value not in meta["choices"]:
            raise fail(key, _one_of(meta["choices"]) + within, value)
        checkable = value is not None and not dataclasses.is_dataclass(value)
        if meta.get("check") and checkable and not meta["check"](value):
            raise fail(key, meta["expected"], data[name])
        kwargs[name] = value
    obj = cls(**kwargs)
    check = getattr(obj, "check", None)
    if callable(check):
        check(where)
    return obj


def _parse_tagged(data: Any, f: dataclasses.Field, path: str) -> Any:
    """The member of the tagged union field ``f`` that ``data[tag]`` names, parsed."""
    tag, members = f.metadata["tag"], f.metadata["members"]
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise fail(path, "a mapping", data)
    name = data.get(tag, getattr(f.default_factory(), tag))  # type: ignore[misc]
    if not isinstance(name, str) or name not in members:
        raise fail(f"{path}.{tag}", _one_of(members), name)
    return parse_section(members[name], data, path, f" for {tag} {name}")


def schema_markdown(root: type, leaves: tuple[type, ...] = ()) -> str:
    """The reference table of every key of ``root`` (one row per leaf).

    Args:
        root: The schema's top dataclass.
        leaves: Dataclasses shown as one value (e.g. a pose) instead of their fields.
    """
    lines = ["| key | type | default | meaning |", "|---|---|---|---|"]

    def row(key: str, tp: Any, default: Any, meta: Mapping[str, Any]) -> None:
        if dataclasses.is_dataclass(default):
            default = dataclasses.asdict(default)  # type: ignore[arg-type]
        doc = meta.get("doc", "")
        if meta.get("choices"):
            doc += " (" + " \\| ".join(f"`{c}`" for c in meta["choices"]) + ")"
        shown = yaml.safe_dump(to_plain(default), default_flow_style=True).strip()
        shown = shown.removesuffix("...").strip()
        lines.append(f"| `{key}` | {_type_name(tp)} | `{shown}` | {doc} |")

    def walk(cls: type, prefix: str, skip: str = "") -> None:
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            key = f"{prefix}{f.name}"
            tp = hints[f.name]
            default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
            if f.name == skip:
                continue
            if f.metadata.get("members"):  # a tagged union: its tag, then each member's keys
                tag, members = f.metadata["tag"], f.metadata["members"]
                tag_field = {g.name: g for g in dataclasses.fields(type(default))}[tag]
                meta = dict(tag_field.metadata, choices=tuple(members))
                row(f"{key}.{tag}", str, getattr(default, tag), meta)
                for name, member in members.items():
                    summary = (member.__doc__ or "").strip().split("\n\n")[0]
                    summary = " ".join(summary.split()).replace("``", "`")
                    lines.append(f"| *{key}.{tag}: `{name}`* | | | {summary} |")
                    walk(member, key + ".", skip=tag)
                continue
            if dataclasses.is_dataclass(tp) and tp not in leaves:
                walk(tp, key + ".")
                continue
            row(key, tp, default, f.metadata)

    walk(root, "")
    return "\n".join(lines) + "\n"


def to_plain(v: Any) -> Any:
    """Tuples to lists, recursively (for YAML output)."""
    if isinstance(v, tuple | list):
        return [to_plain(x) for x in v]
    if isinstance(v, dict):
        return {k: to_plain(x) for k, x in v.items()}
    return v
