"""A small schema engine: frozen dataclasses as schemas, parsed from YAML-like mappings.

A schema is a tree of frozen dataclasses whose fields are declared with :func:`opt`
(default, one-line doc, choices or a range check). :func:`parse_section` converts a
mapping into it, checking keys, types, choices and ranges, and every error names the exact
key path (``control.gain``, ``camera.resolution[1]``); :func:`schema_markdown` documents
every key. Nothing here knows legvs: the scenario schema is :mod:`legvs.scenario.spec`.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Callable, Mapping
from dataclasses import field
from typing import Any

import yaml

from legvs.errors import InputError, finite_float, quote

#: Longest string a schema accepts [characters] and most items in one of its lists.
MAX_STRING, MAX_ITEMS = 10_000, 10_000
#: Integers a schema accepts: 64-bit, ``[-2^63, 2^63)`` (NumPy and every file format hold them).
INT_RANGE = (-(2**63), 2**63)


def opt(
    default: Any,
    doc: str,
    *,
    choices: tuple[str, ...] | None = None,
    check: Callable[[Any], bool] | None = None,
    expected: str = "",
) -> Any:
    """A schema field: default, one-line doc, and an optional choice list or range check."""
    meta = {"doc": doc, "choices": choices, "check": check, "expected": expected}
    if isinstance(default, Mapping | list) or dataclasses.is_dataclass(default):
        return field(default_factory=lambda: default, metadata=meta)
    return field(default=default, metadata=meta)


def positive(v: float) -> bool:
    return v > 0


def non_negative(v: float) -> bool:
    return v >= 0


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


def parse_section(cls: type, data: Any, path: str = "") -> Any:
    """Build the dataclass ``cls`` from a mapping, checking keys, types, choices, ranges."""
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
            f"{key}: expected one of {sorted(fields)}, got unknown key {quote(unknown[0])}"
        )
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for name, f in fields.items():
        if name not in data:
            continue
        key = f"{path}.{name}" if path else name
        value = _convert(data[name], hints[name], key)
        meta = f.metadata
        if meta.get("choices") and value not in meta["choices"]:
            raise fail(key, f"one of {list(meta['choices'])}", value)
        checkable = value is not None and not dataclasses.is_dataclass(value)
        if meta.get("check") and checkable and not meta["check"](value):
            raise fail(key, meta["expected"], data[name])
        kwargs[name] = value
    return cls(**kwargs)


def schema_markdown(root: type, leaves: tuple[type, ...] = ()) -> str:
    """The reference table of every key of ``root`` (one row per leaf).

    Args:
        root: The schema's top dataclass.
        leaves: Dataclasses shown as one value (e.g. a pose) instead of their fields.
    """
    lines = ["| key | type | default | meaning |", "|---|---|---|---|"]

    def walk(cls: type, prefix: str) -> None:
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            key = f"{prefix}{f.name}"
            tp = hints[f.name]
            if dataclasses.is_dataclass(tp) and tp not in leaves:
                walk(tp, key + ".")
                continue
            default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
            if dataclasses.is_dataclass(default):
                default = dataclasses.asdict(default)  # type: ignore[arg-type]
            doc = f.metadata.get("doc", "")
            if f.metadata.get("choices"):
                doc += " (" + " \\| ".join(f"`{c}`" for c in f.metadata["choices"]) + ")"
            shown = yaml.safe_dump(to_plain(default), default_flow_style=True).strip()
            shown = shown.removesuffix("...").strip()
            lines.append(f"| `{key}` | {_type_name(tp)} | `{shown}` | {doc} |")

    walk(root, "")
    return "\n".join(lines) + "\n"


def to_plain(v: Any) -> Any:
    """Tuples to lists, recursively (for YAML output)."""
    if isinstance(v, tuple | list):
        return [to_plain(x) for x in v]
    if isinstance(v, dict):
        return {k: to_plain(x) for k, x in v.items()}
    return v
