"""Schema fields: a frozen dataclass field with its default, a one-line doc, and its choices
or range check, and a field that holds one of several dataclasses chosen by one of its keys.

The metadata is read by the schema engine (:mod:`legvs.scenario.schema`), which parses a
mapping into the dataclasses and documents their keys; it lives here, below every stage, so
that a stage declares its own schema (a target kind its keys, next to its type) without
importing the engine.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import field
from typing import Any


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


def tagged(default: Any, doc: str, *, tag: str, members: Mapping[str, type]) -> Any:
    """A schema field holding one of several dataclasses (a tagged union): the value of its
    key ``tag`` names the member (``members[value]``), whose own fields are its keys; a
    mapping without ``tag`` is the member of ``default``'s.

    Args:
        default: The default value (an instance of one member).
        doc: One-line doc.
        tag: The key that names the member (``kind``); every member has it as a field.
        members: The members by tag value, in the order the docs list them.
    """
    meta = {"doc": doc, "tag": tag, "members": dict(members)}
    return field(default_factory=lambda: default, metadata=meta)


def positive(v: float) -> bool:
    return v > 0


def non_negative(v: float) -> bool:
    return v >= 0
