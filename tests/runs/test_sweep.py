"""legvs sweep: reproducible tables, resume after interruption, Dask = processes."""

from __future__ import annotations

import csv
import dataclasses
import json
import re
from pathlib import Path

import pytest
import yaml
from helpers import count_cells

from legvs.cli import main as cli
from legvs.runs import jobs, sweep
from legvs.scenario.spec import from_mapping

# with the other tests that compile the batched loop: in one test worker, so it compiles once
pytestmark = pytest.mark.xdist_group("batched")

SCENARIO = {
    "backend": "kinematic",
    "target": {"shape": "quadrilateral"},
    "control": {"max_iterations": 60},
    "sweep": {"translation_range": [0.05, 0.05, 0.1], "rotation_range_deg": [10, 10, 20]},
}


HEADER = ",".join(jobs.START_COLUMNS)


def scenario():
    return from_mapping(SCENARIO, "tiny")


def table(path):
    return (path / "sweep.csv").read_text()


def test_same_seed_gives_the_same_table_and_rows_replay(tmp_path):
    sc = scenario()
    rows = sweep.run_sweep(sc, tmp_path / "a", 3, ("legendre", "geometric"), (0.0, 1.0), seed=7)
    sweep.run_sweep(sc, tmp_path / "b", 3, ("legendre", "geometric"), (0.0, 1.0), seed=7)
    sweep.run_sweep(sc, tmp_path / "c", 3, ("legendre", "geometric"), (0.0, 1.0), seed=8)
    assert len(rows) == 3 * 2 * 2
    assert table(tmp_path / "a") == table(tmp_path / "b")
    assert table(tmp_path / "a") != table(tmp_path / "c")
    # The same start is shared by every set and noise level of a run.
    starts = {(r["run"], r["tx_m"], r["yaw_deg"]) for r in rows}
    assert len(starts) == 3
    # A row replays alone with legvs run and the documented overrides.
    row = next(r for r in rows if r["noise_px"] == 1.0 and r["features"] == "geometric")
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(SCENARIO))
    cli.main(["run", str(path), *sweep.replay_args(row), "--out", str(tmp_path / "replay")])
    summary = json.loads((tmp_path / "replay" / "summary.json").read_text())
    assert summary["final_translation_error_m"] == row["final_translation_error_m"]


def test_feature_options_in_a_sweep(tmp_path):
    rows = sweep.run_sweep(
        scenario(),
        tmp_path,
        1,
        ("geometric:invariants=pxpy", "geometric"),
        (0.0,),
        seed=5,
        workers=1,
    )
    a, b = (r["final_translation_error_m"] for r in rows)
    assert a != b  # really two different feature sets
    with pytest.raises(sweep.InputError, match="invariants"):
        sweep.run_sweep(scenario(), tmp_path / "x", 1, ("geometric:invariants=nope",), (0.0,))


def test_resume_runs_only_the_missing_rows(tmp_path, monkeypatch):
    sc = scenario()
    full = tmp_path / "full"
    sweep.run_sweep(sc, full, 3, ("legendre",), (0.0, 0.5), seed=1, workers=1)
    part = tmp_path / "part"
    part.mkdir()
    lines = table(full).splitlines(keepends=True)
    (part / "sweep.csv").write_text("".join(lines[:4]))  # header + 3 of 6 rows: interrupted
    (part / "sweep.json").write_text((full / "sweep.json").read_text())
    calls = count_cells(monkeypatch)
    sweep.run_sweep(sc, part, 3, ("legendre",), (0.0, 0.5), seed=1, workers=1)
    assert len(calls) == 3
    assert table(part) == table(full)
    with pytest.raises(sweep.InputError, match="same scenario and seed"):
        sweep.run_sweep(sc, part, 3, ("legendre",), (0.0, 0.5), seed=2, workers=1)
    # Extending with a feature set runs only its rows; the summary covers the request.
    calls.clear()
    rows = sweep.run_sweep(sc, part, 3, ("legendre", "geometric"), (0.0, 0.5), seed=1, workers=1)
    assert len(calls) == 6 and len(rows) == 12


def test_a_table_without_the_iterations_to_the_goal_resumes_with_today_s_columns(
    tmp_path, monkeypatch
):
    sc = scenario()
    full = tmp_path / "full"
    sweep.run_sweep(sc, full, 2, ("legendre",), (0.0,), seed=1, workers=1)
    with (full / "sweep.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    old = tmp_path / "old"
    old.mkdir()
    (old / "sweep.json").write_text((full / "sweep.json").read_text())
    with (old / "sweep.csv").open("w", newline="") as fh:  # one row, the older columns
        w = csv.DictWriter(fh, fieldnames=sweep.LEGACY_COLUMNS, extrasaction="ignore")
        w.writeheader()
        w.writerow(rows[0])
    (kept,) = sweep.read_rows(old / "sweep.csv")
    assert kept["goal_iteration"] is None and kept["status"] == rows[0]["status"]
    calls = count_cells(monkeypatch)
    again = sweep.run_sweep(sc, old, 2, ("legendre",), (0.0,), seed=1, workers=1)
    assert len(calls) == 1 and len(again) == 2  # the missing run only
    header = table(old).splitlines()[0]
    assert header == ",".join(jobs.COLUMNS)  # rewritten with today's columns
    assert again[0]["goal_iteration"] is None  # unknown for the older row
    assert table(old).splitlines()[2] == table(full).splitlines()[2]  # the new row in full


def test_a_folder_resumes_from_another_checkout_with_the_same_image(tmp_path, monkeypatch):
    import shutil

    from legvs.scenario.spec import load

    root = __import__("pathlib").Path(__file__).resolve().parents[2] / "scenarios"
    sets = ["backend=kinematic", "control.max_iterations=5"]

    def copy(name):  # a checkout elsewhere: the scenario and its image
        (tmp_path / name / "images").mkdir(parents=True)
        shutil.copy(root / "texture.yaml", tmp_path / name / "texture.yaml")
        shutil.copy(root / "images" / "blobs.png", tmp_path / name / "images" / "blobs.png")
        return load(f"{name}/texture.yaml", sets)  # relative to the working directory

    monkeypatch.chdir(tmp_path)
    a, b = copy("a"), copy("b")
    assert a.target.image != b.target.image
    out = tmp_path / "out"
    sweep.run_sweep(a, out, 2, ("legendre",), (0.0,), seed=1, workers=1)
    calls = count_cells(monkeypatch)
    assert len(sweep.run_sweep(a, out, 2, ("legendre",), (0.0,), seed=1, workers=1)) == 2
    assert calls == []  # a relative scenario path resumes (its image path is absolute)
    assert len(sweep.run_sweep(b, out, 2, ("legendre",), (0.0,), seed=1, workers=1)) == 2
    assert calls == []  # the same image content: nothing to run again
    (tmp_path / "b" / "images" / "blobs.png").write_bytes(
        (root / "images" / "letter.png").read_bytes()
    )
    with pytest.raises(sweep.InputError, match="same scenario and seed"):
        sweep.run_sweep(load("b/texture.yaml", sets), out, 2, ("legendre",), (0.0,))


def test_cli_sweep_and_undefined_rows(tmp_path, capsys):
    path = tmp_path / "sq.yaml"
    path.write_text(yaml.safe_dump({**SCENARIO, "target": {"shape": "square"}}))
    out = tmp_path / "out"
    assert (
        cli.main(
            ["sweep", str(path), "--runs", "2", "--noise", "0", "--out", str(out), "--workers", "1"]
        )
        == 0
    )
    with (out / "sweep.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    geo = [r for r in rows if r["features"] == "geometric"]
    assert geo and all(r["status"] == "undefined" for r in geo)  # alpha: isotropic square
    assert "| legendre | 0 | 2 |" in capsys.readouterr().out
    assert (out / "summary.md").exists() and (out / "summary.json").exists()
    assert cli.main(["sweep", str(path), "--runs", "1", "--noise", "a"]) == 2


def test_given_starts_run_as_given_and_resume_only_with_the_same(tmp_path):
    sc = scenario()
    drawn = sweep.run_sweep(sc, tmp_path / "drawn", 3, ("legendre",), (0.0,), seed=4, workers=1)
    starts = jobs.read_starts(tmp_path / "drawn" / "sweep.csv")  # a sweep.csv is a starts file
    assert starts == [(tuple(r[c] for c in jobs.START_COLUMNS[:3]),
                       tuple(r[c] for c in jobs.START_COLUMNS[3:])) for r in drawn]  # fmt: skip
    # another seed, the same starts: the rows start there (the seed only sets the noise)
    given = sweep.run_sweep(
        sc, tmp_path / "given", 3, ("legendre",), (0.0,), seed=9, workers=1, starts=starts
    )
    for a, b in zip(drawn, given, strict=True):
        assert [a[c] for c in jobs.START_COLUMNS] == [b[c] for c in jobs.START_COLUMNS]
        assert a["final_translation_error_m"] == b["final_translation_error_m"]
    with pytest.raises(sweep.InputError, match="same starts"):
        sweep.run_sweep(sc, tmp_path / "given", 3, ("legendre",), (0.0,), seed=9, workers=1,
                        starts=starts[::-1])  # fmt: skip
    with pytest.raises(sweep.InputError, match="same starts"):  # drawn vs given
        sweep.run_sweep(sc, tmp_path / "given", 3, ("legendre",), (0.0,), seed=9, workers=1)
    with pytest.raises(sweep.InputError, match="at most the 3 given starts"):
        sweep.run_sweep(sc, tmp_path / "x", 4, ("legendre",), (0.0,), starts=starts)


def test_a_sweep_of_given_starts_resumes_and_extends_only_with_them(tmp_path, monkeypatch):
    sc, out = scenario(), tmp_path / "s"
    a = [((0.01 * i, 0.0, -0.02), (1.0, -1.0, 2.0 * i)) for i in range(3)]
    sweep.run_sweep(sc, out, 3, ("legendre",), (0.0,), seed=2, workers=1, starts=a)
    calls = count_cells(monkeypatch)
    sweep.run_sweep(sc, out, 3, ("legendre",), (0.0,), seed=2, workers=1, starts=a)
    assert calls == []  # the same request: nothing runs again
    sweep.run_sweep(sc, out, 1, ("legendre",), (0.0,), seed=2, workers=1, starts=a[:1])
    # a shorter request keeps the record of every start: another third start is refused
    b = [*a[:2], ((0.03, 0.0, 0.0), (0.0, 0.0, 0.0))]
    with pytest.raises(sweep.InputError, match="same starts"):
        sweep.run_sweep(sc, out, 3, ("legendre",), (0.0,), seed=2, workers=1, starts=b)
    # a longer list with the same first starts extends the sweep by the new runs only
    sweep.run_sweep(sc, out, 4, ("legendre",), (0.0,), seed=2, workers=1,
                    starts=[*a, ((0.0, 0.01, 0.0), (0.0, 2.0, 0.0))])  # fmt: skip
    assert [c[0] for c in calls] == [3]


def test_a_given_start_is_never_redrawn(monkeypatch):
    sc = scenario()
    (job,) = jobs.plan(sc, 1, ("legendre",), (0.0,), 3, starts=[((9.0, 0, 0), (0, 0, 0))])
    assert not job.redraw and job.translation == (9.0, 0, 0)
    assert all(j.redraw for j in jobs.plan(sc, 2, ("legendre",), (0.0,), 3))
    # a rendering backend whose first frame misses the target: a drawn start is redrawn,
    # a given one runs as it is (its run reports the loss)
    import types

    exp = types.SimpleNamespace(plan=types.SimpleNamespace(renders=True))
    redraws = []

    def no_start(*args, **kwargs):
        redraws.append(args)
        raise jobs.LegvsError("no start in view")  # seen_start then keeps the job

    monkeypatch.setattr(jobs, "_first_frame_sees_target", lambda exp: False)
    monkeypatch.setattr(jobs, "draw_start", no_start)
    assert jobs.seen_start(job, exp) == (job, exp) and redraws == []
    drawn = dataclasses.replace(job, redraw=True)
    assert jobs.seen_start(drawn, exp) == (drawn, exp) and len(redraws) == 1


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("tx_m,ty_m\n1,2\n", "missing tz_m, roll_deg, pitch_deg, yaw_deg"),
        (f"{HEADER}\n0,0,x,0,0,0\n", "line 2, column tz_m: expected a finite number, got 'x'"),
        (f"{HEADER}\n0,0,0,0,0,nan\n", "line 2, column yaw_deg: expected a finite number"),
        (f"{HEADER}\n0,0,0,0,0\n", "line 2, column yaw_deg: expected a finite number, got None"),
        (f"run,{HEADER}\n0,0,0,0,0,0,0\n0,1,0,0,0,0,0\n", "line 3: expected one start per run"),
        (f"run,{HEADER}\nA,0,0,0,0,0,0\n", "line 2, column run: expected an integer"),
        (f"{HEADER}\n", "expected at least one start, got none"),
        (f"run,{HEADER}\n0,0,0,0,0,0,0\n2,0,0,0,0,0,0\n", "got no row for run 1"),
        (f"run,{HEADER}\n-1,0,0,0,0,0,0\n", "column run: expected an integer >= 0, got '-1'"),
        (f"{HEADER}\n0,0,0,0,0,0\n0,{'1' * 200_000},0,0,0,0\n", "line 3: expected a CSV record"),
        (f'{HEADER}\n0,0,0,0,0,0\n"0,0,0,0,0,0\n0,0,0,0,0,0\n', "line 3, column tx_m: expected a"),
    ],
)
def test_bad_starts_files_are_refused_in_one_line(tmp_path, text, message):
    path = tmp_path / "starts.csv"
    path.write_text(text)
    with pytest.raises(sweep.InputError, match=re.escape(message)) as err:
        jobs.read_starts(path)
    assert str(path) in str(err.value)


def test_a_starts_file_may_have_a_byte_order_mark_and_spaces(tmp_path):
    path = tmp_path / "starts.csv"
    path.write_text("\ufeff" + ", ".join(jobs.START_COLUMNS) + "\n1, 2, 3, 4, 5, 6\n")
    assert jobs.read_starts(path) == [((1.0, 2.0, 3.0), (4.0, 5.0, 6.0))]


def test_cli_sweep_from_a_starts_file(tmp_path, capsys):
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(SCENARIO))
    starts = tmp_path / "starts.csv"
    starts.write_text(f"{HEADER}\n0.01,0,-0.05,2,0,5\n0,0.02,0.03,0,-3,0\n")
    out = tmp_path / "out"
    args = ["sweep", str(path), "--starts", str(starts), "--features", "legendre"]
    assert cli.main([*args, "--out", str(out), "--workers", "1"]) == 0
    rows = jobs.read_starts(out / "sweep.csv")
    assert rows == [((0.01, 0.0, -0.05), (2.0, 0.0, 5.0)), ((0.0, 0.02, 0.03), (0.0, -3.0, 0.0))]
    assert cli.main(["sweep", str(path), "--starts", str(tmp_path / "none.csv")]) == 2
    assert "none.csv: expected a readable starts file" in capsys.readouterr().err
    assert cli.main(["sweep", str(path)]) == 2  # neither --runs nor --starts


# -- cells that fail for a reason of the machine, files sent with the tasks -------------
@pytest.mark.parametrize("workers", [1, 2])
def test_a_machine_fault_records_no_row_and_the_sweep_resumes(tmp_path, monkeypatch, workers):
    from legvs.runs import sweep_batch

    sc, out = scenario(), tmp_path / "out"
    clean = tmp_path / "clean"
    sweep.run_sweep(sc, clean, 3, ("legendre",), (0.5,), 2, workers=1)
    real = sweep_batch.run_unit

    def out_of_memory(unit):
        if unit.run == 1:
            raise MemoryError("cannot allocate 2 GiB")
        return real(unit)

    monkeypatch.setattr(sweep_batch, "run_unit", out_of_memory)
    with pytest.raises(sweep.SweepFault) as err:
        sweep.run_sweep(sc, out, 3, ("legendre",), (0.5,), 2, workers=workers)
    assert re.match(r"run 1 \(legendre, 0.5 px\) on worker .*: MemoryError: cannot", str(err.value))
    assert 1 not in {r["run"] for r in sweep.read_rows(out / "sweep.csv")}
    monkeypatch.undo()
    sweep.run_sweep(sc, out, 3, ("legendre",), (0.5,), 2, workers=1)
    assert table(out) == table(clean)


def test_a_failed_run_from_the_machine_is_not_a_row(tmp_path, monkeypatch, capsys):
    from legvs.runs import sweep_batch

    real = sweep_batch.run_unit

    def disk_error(unit):
        (row,) = real(unit)
        return [{**row, "status": "failed", "message": "OSError: [Errno 5] Input/output error"}]

    monkeypatch.setattr(sweep_batch, "run_unit", disk_error)
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(SCENARIO))
    args = ["sweep", str(path), "--runs", "1", "--features", "legendre", "--noise", "0.5"]
    assert cli.main([*args, "--out", str(tmp_path / "o"), "--workers", "1"]) == 3
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "run 0 (legendre, 0.5 px) on worker" in err
    assert "OSError: [Errno 5]" in err and "run the same command again to resume" in err
    assert sweep.read_rows(tmp_path / "o" / "sweep.csv") == []
    assert jobs.machine_fault({"status": "failed", "message": "LinAlgError: singular"}) is None


def test_tasks_carry_the_scenarios_files(tmp_path, monkeypatch):
    import shutil
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))  # where workers copy files
    (tmp_path / "tmp").mkdir()

    from legvs.scenario.spec import load

    root = Path(__file__).resolve().parents[2]
    folder = tmp_path / "a"
    shutil.copytree(root / "scenarios" / "images", folder / "images")
    target = {"kind": "region", "shape": "image", "image": "images/letter.png", "width": 0.25}
    (folder / "s.yaml").write_text(yaml.safe_dump({**SCENARIO, "target": target}))
    sc = load(str(folder / "s.yaml"))
    (job,) = jobs.plan(sc, 1, ("legendre",), (0.0,), 5)
    context = jobs.task_context([sc])
    (copy,) = context.files
    assert copy.key == "target.image" and copy.data == (folder / "images/letter.png").read_bytes()
    before = jobs.run_job(job)
    shutil.rmtree(folder)  # another machine: the files are not there
    assert jobs.run_job(job)["status"] == "undefined"
    jobs.install(context)
    moved = jobs.localized(job, jobs.installed(context.name))
    assert moved.scenario.target.image.startswith(str(tmp_path / "tmp" / "legvs-files-"))
    assert jobs.run_job(moved) == before
