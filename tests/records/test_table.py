"""CSV tables appended row by row: torn last records, damaged ones, duplicates."""

from __future__ import annotations

import pytest

from legvs.errors import InputError
from legvs.records.table import Appender, read_table, write_table

COLUMNS = ("key", "value")


def parse(raw: dict) -> dict:
    return {"key": int(raw["key"]), "value": float(raw["value"])}


def read(path):
    return read_table(path, COLUMNS, parse, lambda r: r["key"])


def test_written_and_appended_rows_read_back_in_order(tmp_path):
    path = tmp_path / "t.csv"
    write_table(path, COLUMNS, [{"key": 1, "value": 0.5}])
    with Appender(path, COLUMNS) as out:
        out.add({"key": 2, "value": 1.5})
        out.add({"key": 3, "value": float("nan")})
    got = read(path)
    assert [r["key"] for r in got.rows] == [1, 2, 3] and got.clean
    assert got.rows[1]["value"] == 1.5


def test_a_missing_file_has_no_rows(tmp_path):
    got = read(tmp_path / "none.csv")
    assert got.rows == [] and got.clean


def test_a_torn_last_record_is_dropped_and_reported(tmp_path):
    path = tmp_path / "t.csv"
    write_table(path, COLUMNS, [{"key": 1, "value": 0.5}])
    with path.open("a") as fh:
        fh.write("2,1.")  # a write cut before its line break
    got = read(path)
    assert [r["key"] for r in got.rows] == [1] and got.torn == 3 and not got.clean


def test_duplicates_keep_the_first_and_are_counted(tmp_path):
    path = tmp_path / "t.csv"
    write_table(path, COLUMNS, [{"key": 1, "value": 0.5}, {"key": 1, "value": 9.0}])
    got = read(path)
    assert got.rows == [{"key": 1, "value": 0.5}] and got.duplicates == 1


def test_a_damaged_middle_record_names_the_file_and_line(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("key,value\n1,0.5\nx,y\n3,1.0\n")
    with pytest.raises(InputError, match=r"t\.csv: line 3"):
        read(path)


def test_a_foreign_header_is_refused(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("a,b\n1,2\n")
    with pytest.raises(InputError, match=r"t\.csv"):
        read(path)


def test_only_a_last_line_without_its_line_break_is_torn(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("key,value\n1,0.5\n2,1.5\n", newline="")
    # a middle record with an unmatched quote: the reader would take the rest for one field
    path.write_text('key,value\n1,0.5\n2,"1.5\n3,2.5\n4,3.5\n', newline="")
    with pytest.raises(InputError, match=r"t\.csv: line 3: expected a complete CSV record"):
        read(path)
    # the last complete line damaged is not torn either: it was written whole
    path.write_text("key,value\n1,0.5\n2,x\n", newline="")
    with pytest.raises(InputError, match=r"t\.csv: line 3: expected a complete row"):
        read(path)
    path.write_text('key,value\n1,0.5\n2,"1.', newline="")  # cut inside a quoted field
    got = read(path)
    assert [r["key"] for r in got.rows] == [1] and got.torn == 3


def test_a_field_over_the_csv_limit_is_refused_with_its_line(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("key,value\n1,0.5\n2," + "9" * 200_000 + "\n3,1.0\n", newline="")
    with pytest.raises(InputError, match=r"t\.csv: line 3: .*field larger than field limit"):
        read(path)


def test_text_with_line_breaks_is_written_on_one_line(tmp_path):
    path = tmp_path / "t.csv"
    columns = ("key", "note")
    write_table(path, columns, [{"key": 1, "note": "a\nb"}])
    with Appender(path, columns) as out:
        out.add({"key": 2, "note": "c\r\nd"})
    assert path.read_text().splitlines()[1:] == ["1,a b", "2,c d"]
