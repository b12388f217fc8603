"""Record folders: the lock follows no link, is removed on a clean exit, and a rewritten
record is never a mix of an old summary and new files."""

from __future__ import annotations

import os

import pytest

from legvs.errors import InputError
from legvs.records.files import LOCK_NAME, FolderLock, finite_json, write_json


def test_the_lock_is_removed_on_a_clean_exit(tmp_path):
    with FolderLock(tmp_path / "out"):
        assert (tmp_path / "out" / LOCK_NAME).read_text().strip() == str(os.getpid())
    assert not (tmp_path / "out" / LOCK_NAME).exists()


def test_the_lock_follows_no_symbolic_link(tmp_path):
    victim = tmp_path / "precious.txt"
    victim.write_text("keep me\n")
    out = tmp_path / "out"
    out.mkdir()
    (out / LOCK_NAME).symlink_to(victim)
    with pytest.raises(InputError, match="symbolic link"):
        with FolderLock(out):
            pass
    assert victim.read_text() == "keep me\n"


def test_the_lock_must_be_a_regular_file(tmp_path):
    out = tmp_path / "out"
    (out / LOCK_NAME).mkdir(parents=True)
    with pytest.raises(InputError):
        with FolderLock(out):
            pass


def test_json_records_are_strict(tmp_path):
    assert finite_json({"a": [float("nan"), 1.0, float("inf")]}) == {"a": [None, 1.0, None]}
    write_json(tmp_path / "s.json", {"x": float("nan")})
    assert (tmp_path / "s.json").read_text() == '{\n  "x": null\n}\n'
