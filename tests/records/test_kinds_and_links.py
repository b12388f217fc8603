"""One kind of record per folder, one writer, and no output written through a link
(``legvs.records.files``: ``FolderLock``'s kinds, exclusive temporary files, ``open_append``)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import TINY

from legvs.errors import InputError
from legvs.records import files as records
from legvs.records.files import RECORD_KINDS, FolderLock


def _scenario(tmp_path: Path) -> Path:
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(TINY))
    return path


@pytest.mark.parametrize("kind", sorted(RECORD_KINDS))
def test_a_folder_of_one_kind_of_record_refuses_every_other_kind(tmp_path, kind):
    for marker in RECORD_KINDS[kind]:
        folder = tmp_path / f"{kind}-{marker}"
        folder.mkdir()
        (folder / marker).write_text("kept")
        for other in RECORD_KINDS:
            if other == kind:
                with FolderLock(folder, f"{other} folder"):
                    pass
                continue
            with pytest.raises(InputError, match=f"got the folder of a {kind} record"):
                with FolderLock(folder, f"{other} folder"):
                    pytest.fail("entered")
            assert (folder / marker).read_text() == "kept"
            assert not (folder / records.LOCK_NAME).exists()  # refused: released


def test_servo_save_is_refused_in_a_folder_another_writer_holds(tmp_path):
    from legvs.real.servo import Servo

    servo = Servo.from_scenario(_scenario(tmp_path))
    with FolderLock(tmp_path / "held", "run folder"):
        with pytest.raises(InputError, match="in use by process"):
            servo.save(tmp_path / "held")
    assert sorted(p.name for p in (tmp_path / "held").iterdir()) == []


def test_servo_save_is_refused_in_a_sweeps_folder(tmp_path):
    from legvs.real.servo import Servo

    servo = Servo.from_scenario(_scenario(tmp_path))
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    (sweep / "sweep.csv").write_text("run\n")
    (sweep / "summary.json").write_text("{}")
    with pytest.raises(InputError, match="got the folder of a sweep record"):
        servo.save(sweep)
    assert (sweep / "summary.json").read_text() == "{}"
    assert sorted(p.name for p in sweep.iterdir()) == ["summary.json", "sweep.csv"]


@pytest.mark.parametrize(
    "command",
    [
        ["sweep", "{sc}", "--runs", "1", "--workers", "1", "--out", "{out}"],
        ["basin", "{sc}", "--grid", "2", "--rings", "0", "--workers", "1", "--out", "{out}"],
        ["compare", "{sc}", "--out", "{out}"],
    ],
)
def test_tables_and_comparisons_are_refused_in_a_runs_folder(tmp_path, capsys, command):
    from legvs.cli import main as cli

    sc = _scenario(tmp_path)
    run = tmp_path / "run"
    run.mkdir()
    for name in ("trajectory.npz", "summary.json", "scenario.yaml"):
        (run / name).write_text(name)
    assert cli.main([a.format(sc=sc, out=run) for a in command]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "got the folder of a run record" in err, err
    assert sorted(p.name for p in run.iterdir()) == [
        "scenario.yaml",
        "summary.json",
        "trajectory.npz",
    ]
    assert all((run / n).read_text() == n for n in ("summary.json", "scenario.yaml"))


def _plant(folder: Path, name: str) -> Path:
    victim = folder.parent / f"victim-{name}"
    victim.write_text("victim")
    (folder / name).symlink_to(victim)
    return victim


def test_no_writer_follows_a_link_planted_at_its_file(tmp_path):
    folder = tmp_path / "out"
    folder.mkdir()
    writes = {
        "a.txt": lambda p: records.write_text(p, "new"),
        "a.json": lambda p: records.write_json(p, {"a": 1}),
        "a.bin": lambda p: records.write_bytes(p, b"new"),
        "a.npy": lambda p: _replacing_npy(p),
    }
    for name, write in writes.items():
        victim = _plant(folder, name)
        write(folder / name)
        assert victim.read_text() == "victim", name
        assert not (folder / name).is_symlink() and (folder / name).stat().st_size > 0
    victim = _plant(folder, "rows.csv")
    with pytest.raises(OSError):
        records.open_append(folder / "rows.csv")
    assert victim.read_text() == "victim"
    assert not [p for p in folder.iterdir() if p.name.startswith(".")]  # no temporary left


def _replacing_npy(path: Path) -> None:
    with records.replacing(path) as tmp:
        np.save(tmp, np.zeros(3))


def test_a_planted_temporary_name_is_never_opened(tmp_path, monkeypatch):
    """The temporary file is created exclusively: a link already at the name it draws is
    skipped for another name, not written through."""
    victim = tmp_path / "victim"
    victim.write_text("victim")
    names = iter([tmp_path / ".a.tmp-planted.txt", tmp_path / ".a.tmp-free.txt"])
    from legvs.core import files as core_files

    monkeypatch.setattr(core_files, "temporary_path", lambda path: next(names))
    (tmp_path / ".a.tmp-planted.txt").symlink_to(victim)
    records.write_text(tmp_path / "a.txt", "new")
    assert victim.read_text() == "victim" and (tmp_path / "a.txt").read_text() == "new"


def test_a_sweep_table_that_is_a_link_is_not_appended_to(tmp_path):
    from legvs.records.table import Appender

    victim = _plant(tmp_path, "sweep.csv")
    with pytest.raises(InputError, match=r"sweep\.csv: expected a writable table"):
        with Appender(tmp_path / "sweep.csv", ["a"]):
            pass
    assert victim.read_text() == "victim"


def test_detect_overlays_replace_a_planted_link_and_leave_its_target(tmp_path, capsys):
    import cv2

    from legvs.cli import main as cli

    frame = tmp_path / "f.png"
    cv2.imwrite(str(frame), np.full((480, 640), 255, np.uint8))
    overlay = tmp_path / "overlay"
    overlay.mkdir()
    victim = _plant(overlay, "frame_000000.png")
    argv = ["detect", str(frame), "--target", str(_scenario(tmp_path)), "--overlay", str(overlay)]
    assert cli.main(argv) == 0, capsys.readouterr().err
    assert victim.read_text() == "victim"
    png = overlay / "frame_000000.png"
    assert not png.is_symlink() and cv2.imread(str(png)).shape == (480, 640, 3)


def test_a_figure_replaces_a_planted_link(tmp_path):
    from matplotlib.figure import Figure

    from legvs.output.plots import save_figure

    victim = _plant(tmp_path, "fig.png")
    fig = Figure()
    fig.subplots().plot([0, 1])
    save_figure(fig, tmp_path / "fig.png")
    assert victim.read_text() == "victim" and (tmp_path / "fig.png").read_bytes()[:4] == b"\x89PNG"
    assert os.path.islink(tmp_path / "fig.png") is False
