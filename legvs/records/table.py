"""CSV tables that are appended row by row and read back safely (``sweep.csv``).

A table is a header line and one record per row, each ended by a line break. Appending a
row is one write, so a crash, a ``kill -9`` or a full disk can only tear the *last*
record; the whole file is only ever rewritten atomically (:mod:`legvs.records.files`). Reading
back (:func:`read_table`) therefore:

* drops a torn last line (the text after the file's last line break): its cell is simply
  run again;
* refuses any other damaged record (a broken quote, a wrong number of fields, a value that
  does not parse, a field over the CSV limit), even the last complete one, with a one-line
  :class:`~legvs.errors.InputError` naming the file and the line, since silently skipping
  it, or the rows after it, would lose data;
* keeps the first of several records with the same key (two writers, a replayed append),
  so that no cell is ever counted twice.

Every record is written on one line (a line break inside a text field is written as a
space), so "the last line" and "the last record" are the same.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable, Hashable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from legvs.errors import InputError, quote
from legvs.records import files as records

Row = dict[str, Any]


@dataclass(frozen=True)
class TableRead:
    """What :func:`read_table` found.

    Attributes:
        rows: The parsed rows, in file order, each key once.
        torn: The line of a dropped torn last line (no line break after it), or None.
        duplicates: How many records repeated an earlier key (dropped).
    """

    rows: list[Row]
    torn: int | None
    duplicates: int

    @property
    def clean(self) -> bool:
        """Whether the file holds exactly ``rows`` (nothing dropped)."""
        return self.torn is None and self.duplicates == 0


def read_table(
    path: Path,
    columns: Sequence[str],
    parse: Callable[[Row], Row],
    key: Callable[[Row], Hashable],
) -> TableRead:
    """Read a table written by :func:`write_table` and :class:`Appender`.

    Args:
        path: The CSV file (missing: no rows).
        columns: The expected header.
        parse: Converts one record (column -> text) into a row; raises ``ValueError``
            (or ``KeyError``, ``TypeError``, ``OverflowError``) for a value it cannot read.
        key: A row's identity (duplicates keep the first).

    Raises:
        InputError: ``<path>: line <n>: expected ..., got ...`` for a damaged header or
            any damaged record before the torn last line.
    """
    if not path.exists():
        return TableRead([], None, 0)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{path}: expected a CSV table (text), got binary data") from None
    except OSError as exc:
        raise InputError(f"{path}: expected a readable CSV table, got {exc.strerror}") from None
    if not text:
        return TableRead([], None, 0)
    end = text.rfind("\n") + 1  # what follows the last line break is a torn append
    whole, tail = (text[:end], text[end:]) if end else (text, "")
    records_ = _records(path, whole)
    if not records_ or records_[0][1] != list(columns):
        got = records_[0][1] if records_ else None
        raise InputError(
            f"{path}: line 1: expected the header {','.join(columns)}, got {quote(got)}; "
            "not a table this version wrote (use another --out)"
        )
    rows: list[Row] = []
    seen: set[Hashable] = set()
    duplicates = 0
    for line, fields in records_[1:]:
        error = f"{len(columns)} fields, got {len(fields)}"
        row: Row | None = None
        if len(fields) == len(columns):
            try:
                row = parse(dict(zip(columns, fields, strict=True)))
            except (ValueError, KeyError, TypeError, OverflowError) as exc:
                error = str(exc)
        if row is None:
            raise _damaged(path, line, len(columns), error)
        k = key(row)
        if k in seen:
            duplicates += 1
            continue
        seen.add(k)
        rows.append(row)
    torn = whole.count("\n") + 1 if tail and end else None
    return TableRead(rows, torn, duplicates)


def _records(path: Path, text: str) -> list[tuple[int, list[str]]]:
    """``(first line, fields)`` of each CSV record of ``text`` (complete lines only).

    Raises:
        InputError: a record the CSV reader refuses (an unmatched quote, a field over
            ``csv.field_size_limit``, a NUL byte), naming its line.
    """
    reader = csv.reader(io.StringIO(text, newline=""), strict=True)
    out: list[tuple[int, list[str]]] = []
    while True:
        line = reader.line_num + 1
        try:
            fields = next(reader)
        except StopIteration:
            return out
        except csv.Error as exc:  # the reader cannot go on past a broken quote
            raise _damaged(path, line, None, str(exc)) from None
        out.append((line, fields))


def _damaged(path: Path, line: int, n: int | None, error: str) -> InputError:
    """The error for the damaged record at ``line`` (``n``: the fields a row has)."""
    what = f"a complete row of {n} fields" if n else "a complete CSV record"
    return InputError(
        f"{path}: line {line}: expected {what}, got a damaged record ({quote(error)}); "
        "repair or delete that line to resume"
    )


def _text(value: Any) -> Any:
    """Floats with ``repr`` (round-trips exactly), so equal rows give identical files; text
    on one line (a line break becomes a space), so that a record is one line."""
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str) and ("\n" in value or "\r" in value):
        return " ".join(value.splitlines())
    return value


def write_table(path: Path, columns: Sequence[str], rows: Iterable[Row]) -> None:
    """Write the header and ``rows`` to ``path`` atomically
    (:func:`legvs.records.files.replacing`)."""
    with records.atomic_open(path, newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(columns))
        w.writeheader()
        for row in rows:
            w.writerow({c: _text(row[c]) for c in columns})


class Appender:
    """Appends rows to an existing table, each flushed to disk as one write.

    Use as a context manager; ``add(row)`` writes one record.
    """

    def __init__(self, path: Path, columns: Sequence[str]) -> None:
        self.path = path
        self.columns = list(columns)

    def __enter__(self) -> Appender:
        try:
            self._fh = records.open_append(self.path)  # never through a link
        except OSError as exc:
            raise self._failed(exc) from None
        return self

    def add(self, row: Row) -> None:
        """Append ``row`` (one record, one write, flushed).

        Raises:
            InputError: the disk cannot take it (full, read-only); the rows before it stay,
                and a torn record is redone by the next run (:func:`read_table`).
        """
        buf = io.StringIO(newline="")
        csv.DictWriter(buf, fieldnames=self.columns).writerow(
            {c: _text(row[c]) for c in self.columns}
        )
        try:
            self._fh.write(buf.getvalue())
            self._fh.flush()
        except OSError as exc:
            raise self._failed(exc) from None

    def _failed(self, exc: OSError) -> InputError:
        return InputError(
            f"{self.path}: expected a writable table, got {exc.strerror or exc}; the rows "
            "written so far are kept (run the same command again to resume)"
        )

    def __exit__(self, *exc: object) -> None:
        try:
            self._fh.close()
        except OSError:  # what did not reach the disk was reported by add()
            pass
