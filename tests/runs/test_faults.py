"""Faults: two writers, damaged tables, signals, hostile inputs, bounded resources.

One test (or a few) per numbered item; each reproduces the fault on a small file or a
short free-flying run and checks that nothing is lost or corrupted, and that bad input
exits 2 with one line. Signals are sent to subprocesses that the test starts, every wait
has a timeout.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import TINY, count_cells, merged

from legvs.cli import main as cli
from legvs.errors import InputError
from legvs.records import files as records
from legvs.runs import jobs, sweep
from legvs.scenario.spec import from_mapping

ROOT = Path(__file__).resolve().parents[2]

#: The same, never converging (stopped by a signal; 100000 iterations last several seconds):
#: no floor-based tolerance (the free-flying floor is rounding noise, about 2e-10, which a
#: run reaches in about 1,200 iterations), and a gain too small for the error to underflow.
LONG = merged(
    TINY, {"control": {"gain": 0.05, "max_iterations": 100000, "feature_tol": 1e-300,
                       "floor_factor": 0}}
)  # fmt: skip


def write_scenario(path: Path, data: dict) -> Path:
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope="module")
def warm() -> None:
    """Compile (or load) the run's kernels here first: subprocesses then load them from the
    disk cache instead of compiling them again."""
    from legvs.runs import build, execute

    execute.simulate(build.prepare(from_mapping(TINY, "tiny")))


def legvs(*args: str, **kw) -> subprocess.Popen:
    """``python -m legvs ARGS`` in a subprocess (this checkout first on the path)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": "egl"}
    return subprocess.Popen(
        [sys.executable, "-m", "legvs", *args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kw,
    )


def wait_for(predicate, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError("timed out waiting")
        time.sleep(0.05)


def raw(path: Path) -> str:
    """A file's text with its line ends as written (``\\r\\n`` in CSV files)."""
    return path.read_bytes().decode()


def no_temporaries(folder: Path) -> bool:
    return not [p for p in folder.iterdir() if ".tmp" in p.name]


# -- one writer per folder, atomic files -------------------------------------------------
def test_second_writer_refused_and_a_killed_holder_frees_the_folder(tmp_path, capsys):
    path = write_scenario(tmp_path / "tiny.yaml", TINY)
    out = tmp_path / "out"
    with records.FolderLock(out):
        assert cli.main(["run", str(path), "--out", str(out)]) == 2
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and "in use by process" in err and str(out) in err
        with pytest.raises(InputError, match="in use by process"):
            sweep.run_sweep(from_mapping(TINY, "tiny"), out, 1, ("legendre",), workers=1)
    assert not (out / "summary.json").exists()  # the refused writers wrote nothing
    # A holder killed with SIGKILL leaves no stale lock (the kernel drops it).
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from pathlib import Path; "
         "from legvs.records.files import FolderLock; FolderLock(Path(sys.argv[1])).__enter__(); "
         "print('held', flush=True); time.sleep(60)", str(out)],
        env={**os.environ, "PYTHONPATH": str(ROOT)}, stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(InputError, match=f"process {holder.pid}"):
            records.FolderLock(out).__enter__()
    finally:
        holder.kill()
        holder.wait(timeout=10)
    assert cli.main(["run", str(path), "--out", str(out)]) == 0
    assert json.loads((out / "summary.json").read_text())["status"] == "converged"
    assert no_temporaries(out)


def test_atomic_files_keep_the_old_content_when_writing_fails(tmp_path):
    f = tmp_path / "summary.json"
    records.write_json(f, {"old": 1})
    with pytest.raises(KeyboardInterrupt), records.atomic_open(f) as fh:
        fh.write('{"new": ')
        raise KeyboardInterrupt  # cut while writing
    assert json.loads(f.read_text()) == {"old": 1} and no_temporaries(tmp_path)
    rows = [{c: 0.0 for c in jobs.COLUMNS} for _ in range(3)]

    def cut():
        yield rows[0]
        raise OSError(28, "No space left on device")

    table = tmp_path / "sweep.csv"
    sweep._write_rows(table, rows)
    before = table.read_bytes()
    with pytest.raises(InputError, match="No space left"):
        sweep._write_rows(table, cut())  # the final rewrite of a sweep, cut by a full disk
    assert table.read_bytes() == before and no_temporaries(tmp_path)
    with pytest.raises(InputError, match="expected a writable run folder, got a file"):
        records.FolderLock(f, "run folder").__enter__()


def test_a_video_gets_its_name_only_when_finished(tmp_path):
    import cv2

    from legvs.output.video import H264Writer

    path = tmp_path / "camera.mp4"
    writer = H264Writer(path, (33, 21), 30.0)  # odd sizes: padded
    for i in range(5):
        writer.write(np.full((21, 33, 3), 40 * i, np.uint8))
    assert not path.exists()  # a run killed now leaves no torn camera.mp4
    writer.close()
    assert path.exists() and not list(tmp_path.glob(".*.part.mp4"))
    video = cv2.VideoCapture(str(path))
    try:
        assert int(video.get(cv2.CAP_PROP_FRAME_COUNT)) == 5
    finally:
        video.release()


# -- damaged sweep tables ----------------------------------------------------------------
@pytest.fixture(scope="module")
def full_sweep(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("full")
    sweep.run_sweep(from_mapping(TINY, "tiny"), out, 2, ("legendre",), (0.0, 0.5), 4, 1)
    return out


def resume(folder: Path, monkeypatch, noises=(0.0, 0.5)) -> list:
    calls = count_cells(monkeypatch)
    sweep.run_sweep(from_mapping(TINY, "tiny"), folder, 2, ("legendre",), noises, 4, 1)
    return calls


def damaged(tmp_path: Path, full: Path, text: str) -> Path:
    folder = tmp_path / "part"
    folder.mkdir()
    (folder / "sweep.json").write_text((full / "sweep.json").read_text())
    (folder / "sweep.csv").write_text(text, newline="")
    return folder


def test_torn_last_row_is_redone(tmp_path, monkeypatch, full_sweep):
    text = raw(full_sweep / "sweep.csv")
    lines = text.splitlines(keepends=True)
    cut = lines[-1].index("0.") + 3  # inside a number of the last row (a full disk)
    folder = damaged(tmp_path, full_sweep, "".join(lines[:-1]) + lines[-1][:cut])
    assert len(sweep.read_rows(folder / "sweep.csv")) == 3
    assert len(resume(folder, monkeypatch)) == 1
    assert raw(folder / "sweep.csv") == text


def test_torn_message_and_duplicates_count_once(tmp_path, monkeypatch, full_sweep):
    text = raw(full_sweep / "sweep.csv")
    lines = text.splitlines(keepends=True)
    # Two writers appended the same row; the last append was cut inside its message.
    torn = lines[1] + lines[-1][: lines[-1].rindex(",") + 8]  # ...,400 ite
    folder = damaged(tmp_path, full_sweep, "".join(lines[:3]) + torn)
    rows = sweep.read_rows(folder / "sweep.csv")
    assert len(rows) == 2 and len({sweep._key(r) for r in rows}) == 2
    assert len(resume(folder, monkeypatch)) == 2
    assert raw(folder / "sweep.csv") == text
    assert sweep.summarize(sweep.read_rows(folder / "sweep.csv"))[0]["runs"] == 2


def test_damaged_middle_is_refused_with_file_and_line(tmp_path, monkeypatch, full_sweep):
    lines = raw(full_sweep / "sweep.csv").splitlines(keepends=True)
    lines[2] = lines[2][:30] + "\r\n"  # row 2 lost its end: not the last row
    folder = damaged(tmp_path, full_sweep, "".join(lines))
    with pytest.raises(InputError, match=r"sweep\.csv: line 3: expected a complete row"):
        resume(folder, monkeypatch)
    lines[2] = lines[2].replace(",", ",x", 1) + lines[3]  # a field that is not a number
    (folder / "sweep.csv").write_text("".join(lines[:3]) + lines[4], newline="")
    with pytest.raises(InputError, match="line 3"):
        sweep.read_rows(folder / "sweep.csv")
    (folder / "sweep.json").write_text('{"scenario": ')
    with pytest.raises(InputError, match=r"sweep\.json: expected the JSON record"):
        resume(folder, monkeypatch)


def test_repeated_cells_run_once(tmp_path, monkeypatch, full_sweep):
    folder = damaged(tmp_path, full_sweep, "")
    (folder / "sweep.csv").unlink()
    calls = resume(folder, monkeypatch, noises=(0.0, 0.0, 0.5, 0.50))
    assert len(calls) == 4 == len(set(calls))
    assert (folder / "sweep.csv").read_text() == (full_sweep / "sweep.csv").read_text()


# -- rows with empty fields, starts redrawn until the first frame sees the target --------
def test_empty_numbers_read_back_and_summarize(tmp_path):
    row = {c: "" for c in jobs.COLUMNS}
    row.update(run=2, seed=9, features="legendre", noise_px=0.0, status="target_lost",
               converged=False, iterations=0, message="expected 4 dots, found 11")  # fmt: skip
    for c in ("tx_m", "ty_m", "tz_m", "roll_deg", "pitch_deg", "yaw_deg"):
        row[c] = 0.1
    sweep._write_rows(tmp_path / "sweep.csv", [row])
    (back,) = sweep.read_rows(tmp_path / "sweep.csv")
    assert np.isnan(back["final_translation_error_m"]) and back["iterations"] == 0
    (s,) = sweep.summarize([back])
    assert s["median_translation_error_m"] is None and s["statuses"] == {"target_lost": 1}


def test_arm_start_hidden_in_its_first_frame_is_redrawn():
    """Run 2 of ``er2 --seed 555``: in view by geometry, but an arm link hides the dots."""
    from legvs.scenario import spec as scenario

    sc = scenario.load(ROOT / "scenarios" / "er2.yaml")
    seed = jobs.run_seed(555, 2)
    drawn = jobs.draw_start(sc, seed)
    job = jobs.Job(sc, 2, seed, "legendre", 0.0, *drawn)
    from legvs.runs.build import prepare

    exp = prepare(jobs.job_scenario(job))
    assert not jobs._first_frame_sees_target(exp)
    seen, seen_exp = jobs.seen_start(job, exp)
    assert (seen.translation, seen.rpy_deg) != drawn
    assert jobs._first_frame_sees_target(seen_exp)
    assert jobs._first_frame_sees_target(prepare(jobs.job_scenario(seen)))  # the same start
    assert jobs.seen_start(job, exp)[0] == seen  # deterministic: every cell of run 2 agrees
    kin = from_mapping(TINY, "tiny")
    plain = jobs.Job(kin, 0, seed, "legendre", 0.0, *jobs.draw_start(kin, seed))
    assert jobs.seen_start(plain, prepare(jobs.job_scenario(plain)))[0] == plain  # nothing rendered


# -- SIGTERM to a sweep ------------------------------------------------------------------
def test_sigterm_stops_the_workers_and_keeps_the_rows(tmp_path, warm):
    path = write_scenario(tmp_path / "s.yaml", merged(LONG, {"control": {"max_iterations": 1500}}))
    out = tmp_path / "out"
    proc = legvs("sweep", str(path), "--runs", "40", "--features", "legendre",
                 "--workers", "2", "--out", str(out))  # fmt: skip
    try:
        table = out / "sweep.csv"
        wait_for(lambda: table.exists() and table.read_text().count("\n") >= 3)
        children = [int(p) for p in Path(f"/proc/{proc.pid}/task/{proc.pid}/children")
                    .read_text().split()]  # fmt: skip
        assert len(children) >= 2
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == 130 and "Traceback" not in err and "resume" in err

    def gone(pid: int) -> bool:
        try:
            return Path(f"/proc/{pid}/stat").read_text().split()[2] == "Z"
        except FileNotFoundError:
            return True

    wait_for(lambda: all(gone(p) for p in children), timeout=10)
    rows = sweep.read_rows(table)
    assert 2 <= len(rows) < 40 and all(r["status"] != "interrupted" for r in rows)
    assert not (out / ".legvs.lock").exists()  # released and removed on the way out
    with records.FolderLock(out):
        pass


def test_a_killed_worker_is_one_line_and_exit_3(tmp_path, warm):
    path = write_scenario(tmp_path / "s.yaml", merged(LONG, {"control": {"max_iterations": 1500}}))
    out = tmp_path / "out"
    proc = legvs("sweep", str(path), "--runs", "40", "--features", "legendre",
                 "--workers", "2", "--out", str(out), "--quiet")  # fmt: skip
    try:
        table = out / "sweep.csv"
        wait_for(lambda: table.exists() and table.read_text().count("\n") >= 2)
        worker = int(Path(f"/proc/{proc.pid}/task/{proc.pid}/children").read_text().split()[0])
        os.kill(worker, signal.SIGKILL)  # e.g. the out-of-memory killer
        _, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == 3 and "Traceback" not in err and "worker process died" in err
    assert err.strip().count("\n") == 0
    assert 1 <= len(sweep.read_rows(table)) < 40


# -- SIGTERM and interrupts to a run -----------------------------------------------------
def test_sigterm_to_a_run_writes_an_interrupted_record(tmp_path, warm):
    path = write_scenario(tmp_path / "long.yaml", LONG)
    out = tmp_path / "out"
    proc = legvs("run", str(path), "--out", str(out))
    try:
        wait_for(lambda: (out / ".legvs.lock").exists() and (out / ".legvs.lock").read_text())
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == 130 and "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and "incomplete" not in summary
    with np.load(out / "trajectory.npz") as npz:
        assert len(npz["t"]) == summary["iterations"]
    assert no_temporaries(out)


def test_interrupt_in_start_up_or_plots_leaves_a_marked_record(tmp_path, monkeypatch, capsys):
    from legvs.output import plots
    from legvs.runs import execute

    path = write_scenario(tmp_path / "tiny.yaml", merged(TINY, {"output": {"plots": True}}))

    def interrupt(*a, **k):
        raise KeyboardInterrupt

    with monkeypatch.context() as m:
        m.setattr(execute, "teach", interrupt)  # Ctrl-C while the goal is taught
        assert cli.main(["run", str(path), "--out", str(tmp_path / "a")]) == 130
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["iterations"] == 0
    assert "Traceback" not in capsys.readouterr().err
    with monkeypatch.context() as m:
        m.setattr(plots, "_plot_run", interrupt)  # Ctrl-C while plotting
        assert cli.main(["run", str(path), "--out", str(tmp_path / "b")]) == 130
    err = capsys.readouterr().err
    assert "while plotting" in err and err.strip().count("\n") == 0
    summary = json.loads((tmp_path / "b" / "summary.json").read_text())
    assert summary["status"] == "converged" and summary["incomplete"] == ["plots"]
    assert (tmp_path / "b" / "trajectory.csv").exists() and no_temporaries(tmp_path / "b")
    assert cli.main(["run", str(path), "--out", str(tmp_path / "c")]) == 0
    assert (tmp_path / "c" / "run.png").exists() and (tmp_path / "c" / "run.pdf").exists()


# -- bounded resources ----------------------------------------------------------------
def alias_bomb(levels: int, key: str) -> str:
    """Nested YAML anchors: each level repeats the previous one 9 times (9^levels values)."""
    lines = ["backend: kinematic", "a0: &a0 [x, x, x, x, x, x, x, x, x]"]
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]" for i in range(1, levels)]
    return "\n".join(lines) + f"\n{key}: *a{levels - 1}\n"


def test_alias_bombs_and_huge_values_give_short_errors(tmp_path, capsys):
    for key in ("description", "features: {options: {rho: *a8}}\nx"):
        path = tmp_path / "bomb.yaml"
        path.write_text(alias_bomb(9, key).replace("\nx: *a8", ""))
        assert cli.main(["validate", str(path)]) == 2
        err = capsys.readouterr().err
        assert "aliases are expanded" in err and len(err) < 300
    levels = ["&a0 [x, x, x, x, x, x, x, x, x]"]
    levels += [f"&a{i} [{', '.join([f'*a{i - 1}'] * 9)}]" for i in range(1, 4)]
    path.write_text(f"description: [{', '.join(levels)}]\n")  # 9^4 values: within budget
    assert cli.main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert "description: expected a string" in err and len(err) < 300
    path.write_text("a: &a [*a]\n")
    assert cli.main(["validate", str(path)]) == 2 and "recursive" in capsys.readouterr().err
    path.write_text(f"backend: kinematic\ndescription: {'x' * 20000}\n")
    assert cli.main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert "at most 10000 characters" in err and len(err) < 300
    from legvs.cli.features_json import serve

    class In:
        def read(self, size=-1):
            return json.dumps({"set": "x" * 10**6})

    assert serve(In(), sys.stdout) == 2 and len(capsys.readouterr().err) < 300


def test_max_iterations_is_bounded_by_the_record_memory(tmp_path, capsys):
    from legvs.scenario.spec import MAX_ITERATIONS, RECORD_BUDGET, RECORD_BYTES

    path = write_scenario(tmp_path / "s.yaml", TINY)
    assert cli.main(["validate", str(path), "--set", "control.max_iterations=1000000000000"]) == 2
    assert f"[1, {MAX_ITERATIONS}]" in capsys.readouterr().err
    limit = RECORD_BUDGET // (RECORD_BYTES[0] + 4 * RECORD_BYTES[1])
    assert cli.main(["validate", str(path), "--set", f"control.max_iterations={limit + 1}"]) == 2
    assert f"at most {limit} iterations for a target of 4 points" in capsys.readouterr().err
    assert cli.main(["validate", str(path), "--set", f"control.max_iterations={limit}"]) == 0
    # The stated memory per iteration is what a run's record takes (within 2x).
    import tracemalloc

    from legvs.runs import build, execute

    sc = from_mapping(merged(LONG, {"control": {"max_iterations": 1000}}))
    exp = build.prepare(sc)
    execute.simulate(exp)  # warm (compiled kernels, caches)
    tracemalloc.start()
    execute.simulate(exp)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    stated = RECORD_BYTES[0] + 4 * RECORD_BYTES[1]
    assert 0.5 * stated < peak / 1000 < 2 * stated


# -- tracebacks that became one line and exit 2 ------------------------------------------
@pytest.mark.parametrize(
    "args",
    [
        ["validate", "{bin}"],
        ["validate", "{deep}"],
        ["run", "{tiny}", "--set", "noise.seed=-1"],
        ["sweep", "{tiny}", "--runs", "1", "--seed", "-1", "--out", "{tmp}/sw"],
        ["run", "{tiny}", "--out", "{tiny}"],
        ["run", "{tiny}", "--out", "/proc/legvs-test"],
        ["sweep", "{tiny}", "--runs", "1", "--out", "{tmp}/bad"],
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, args):
    tiny = write_scenario(tmp_path / "tiny.yaml", TINY)
    (tmp_path / "bin.yaml").write_bytes(bytes(range(256)))
    (tmp_path / "deep.yaml").write_text("[" * 100000 + "]" * 100000)
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "sweep.json").write_text("{not json")
    paths = {"bin": tmp_path / "bin.yaml", "deep": tmp_path / "deep.yaml", "tiny": tiny,
             "tmp": tmp_path}  # fmt: skip
    assert cli.main([a.format(**paths) for a in args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("legvs: ") and err.count("\n") == 1 and "Traceback" not in err


def test_features_requests_deep_or_with_a_list_set_exit_2(capsys):
    from legvs.cli.features_json import serve

    class In:
        def __init__(self, text):
            self.text = text

        def read(self, size=-1):
            return self.text

    assert serve(In("[" * 100000 + "]" * 100000), sys.stdout) == 2
    assert "nesting too deep" in capsys.readouterr().err
    assert serve(In('{"set": ["legendre"]}'), sys.stdout) == 2
    assert "set: expected one of" in capsys.readouterr().err


# -- validate checks what the run checks -------------------------------------------------
@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        (["target.shape=custom", "target.points=[[0, 0]]"], "features.set"),
        (["target.shape=custom", "target.points=[[0, 0], [0.1, 0]]"], "features.set"),
        (["target.shape=custom", "target.points=[[0,0],[0,0],[0.1,0.1],[0.1,0]]"], "distinct"),
        (["target.shape=custom", "target.points=[[0,0],[0.05,0],[0.1,0],[0.15,0]]"],
         "features.set"),
        (["target.shape=custom", "target.kind=region",
          "target.points=[[0,0],[0.1,0.12],[0.1,0],[0,0.1]]"], "simple polygon"),
        (["target.shape=custom", "target.kind=region",
          "target.points=[[0,0],[0.1,0.1],[0.1,0],[0,0.1]]"], "target.points"),
        (["backend=mujoco", "target.dot_radius=0.5"], "target.dot_radius"),
        (["features.options.rho=.nan"], "features.options.rho"),
        (["control.gain={l0: .inf, linf: 1, slope: 1}"], "control.gain.l0"),
        (["desired.depth=1.0e+308"], "desired.depth"),
        (["target.shape=square", "features.set=geometric"], "features.set"),
    ],
)  # fmt: skip
def test_validate_refuses_what_the_run_would(tmp_path, capsys, overrides, key):
    path = write_scenario(tmp_path / "s.yaml", {**TINY, "start": {}})
    sets = [a for o in overrides for a in ("--set", o)]
    assert cli.main(["validate", str(path), *sets]) == 2
    err = capsys.readouterr().err
    assert f"{path}: " in err and key in err and err.count("\n") == 1


def test_shipped_targets_pass_the_preflight():
    from legvs.targets import TARGETS, target_kind
    from legvs.targets.dense import crossing_edges

    for pts in TARGETS.values():
        for kind in ("points", "region"):
            target = target_kind(kind)(np.asarray(pts, dtype=float))
            target.check(renders=True)
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    assert crossing_edges(square) is None
    assert crossing_edges(square[[0, 2, 1, 3]]) is not None  # a bow tie
    assert crossing_edges(np.array([[0, 0], [2, 0], [1, 0], [1, 1]], float))


# -- planes behind the camera or at infinity --------------------------------------------
@pytest.mark.parametrize(("plane", "desired"), [([0, 0, -2], [0, 0, 2]), ([0, 0, 0], [0, 0, 2]),
                                                ([0, 0, 2], [2, 0, 0])])  # fmt: skip
def test_features_refuses_planes_not_in_front(capsys, plane, desired):
    from legvs.cli.features_json import serve

    sq = [[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]]
    req = {"set": "legendre", "points": sq, "plane": plane,
           "desired": {"points": sq, "plane": desired, "z": 0.5}}  # fmt: skip

    class In:
        def read(self, size=-1):
            return json.dumps(req)

    assert serve(In(), sys.stdout) == 2
    err = capsys.readouterr().err
    field = "plane" if plane != [0, 0, 2] else "desired.plane"
    assert f"legvs features: {field}: expected a plane in front of the camera" in err


# -- YAML and --set details -------------------------------------------------------------
def test_yaml_details_and_names_confined_to_runs(tmp_path, capsys, monkeypatch):
    path = write_scenario(tmp_path / "s.yaml", TINY)
    cases = {
        "control.gain=[1": "--set control.gain: expected valid YAML",
        "start.translation=[true, 0, 0]": "start.translation[0]: expected a finite number",
        'start.translation=["0.1", 0, 0]': "start.translation[0]: expected a finite number",
        "name=/tmp/escaped": "name: expected a name",
        "name=../up": "name: expected a name",
    }
    for override, message in cases.items():
        assert cli.main(["validate", str(path), "--set", override]) == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1, err
    tab = tmp_path / "tab.yaml"
    tab.write_text("backend: kinematic\ncontrol:\n\tgain: 1\n")
    dup = tmp_path / "dup.yaml"
    dup.write_text("backend: kinematic\nbackend: mujoco\n")
    assert cli.main(["validate", str(tab), str(dup)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert "line 3, column 1" in err[0] and "'backend' twice" in err[1] and len(err) == 2
    monkeypatch.chdir(tmp_path)
    assert cli.main(["run", str(path), "--set", "name=plain"]) == 0
    (folder,) = (tmp_path / "runs").iterdir()
    assert folder.name.startswith("plain-legendre-")


def test_an_interrupt_that_compiled_code_turned_into_an_error_is_an_interrupt(monkeypatch):
    """Numba turns a KeyboardInterrupt landing in a kernel into a SystemError."""
    from legvs.records import signals
    from legvs.runs import build, execute, record

    def loop(*args, **kw):
        with pytest.raises(KeyboardInterrupt):
            signals._raise_interrupt(signal.SIGTERM, None)  # what the handler does
        return record.empty_trajectory("failed", "SystemError: ... with an exception set")

    from legvs.loop import runner

    exp = build.prepare(from_mapping(TINY, "tiny"))
    monkeypatch.setattr(runner, "run_loop", loop)
    assert execute.simulate(exp).status == "interrupted"
    monkeypatch.setattr(
        runner, "run_loop", lambda *a, **k: record.empty_trajectory("failed", "bug")
    )
    assert execute.simulate(exp).status == "failed"  # a real failure stays one


def test_an_interrupt_turned_into_an_error_exits_130(tmp_path, capsys, monkeypatch):
    from legvs.records import signals
    from legvs.runs import build

    def prepare(*args, **kw):
        with pytest.raises(KeyboardInterrupt):
            signals._raise_interrupt(signal.SIGINT, None)
        raise SystemError("returned a result with an exception set")

    monkeypatch.setattr(build, "prepare", prepare)
    path = write_scenario(tmp_path / "s.yaml", TINY)
    assert cli.main(["run", str(path), "--out", str(tmp_path / "o")]) == 130
    assert capsys.readouterr().err == "legvs: interrupted\n"
    monkeypatch.setattr(build, "prepare", lambda *a, **k: 1 / 0)
    with pytest.raises(ZeroDivisionError):  # a bug stays a bug
        cli.main(["run", str(path), "--out", str(tmp_path / "o")])


def test_an_interrupted_compare_stops_and_writes_what_ran(tmp_path, monkeypatch):
    from legvs.runs import execute

    def interrupt(*a, **k):
        raise KeyboardInterrupt

    path = write_scenario(tmp_path / "s.yaml", TINY)
    monkeypatch.setattr(execute, "teach", interrupt)
    assert cli.main(["compare", str(path), "--out", str(tmp_path / "c")]) == 130
    rows = json.loads((tmp_path / "c" / "comparison.json").read_text())
    assert [r["status"] for r in rows] == ["interrupted"]  # the second set did not start
    assert not (tmp_path / "c" / "geometric").exists()


# -- hostile outputs: full disks, foreign folders, closed outputs -------------------------
def test_a_rerun_that_hits_a_full_disk_leaves_no_old_summary(tmp_path, monkeypatch, capsys):
    import errno

    from legvs.cli import main as cli
    from legvs.loop.trajectory import Trajectory

    path = write_scenario(tmp_path / "s.yaml", TINY)
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out)]) == 0
    assert (out / "summary.json").exists()

    def full(self, path):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(Trajectory, "save_npz", full)
    assert cli.main(["run", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "No space left on device" in err and "Traceback" not in err
    assert not (out / "summary.json").exists()  # the folder does not look complete


def test_a_run_into_a_sweep_folder_is_refused(tmp_path, capsys):
    from legvs.cli import main as cli

    path = write_scenario(tmp_path / "s.yaml", TINY)
    out = tmp_path / "sweep"
    assert cli.main(["sweep", str(path), "--runs", "2", "--workers", "1", "--out", str(out)]) == 0
    summary = (out / "summary.json").read_text()
    assert cli.main(["run", str(path), "--out", str(out)]) == 2
    assert "sweep" in capsys.readouterr().err and (out / "summary.json").read_text() == summary


def test_a_sweep_table_on_a_full_disk_is_one_line(tmp_path):
    import errno

    from legvs.records.table import Appender

    class Full:
        def write(self, text):
            raise OSError(errno.ENOSPC, "No space left on device")

        def close(self):
            pass

    table = tmp_path / "t.csv"
    table.write_text("a\n")
    with Appender(table, ["a"]) as out:
        out._fh = Full()
        with pytest.raises(InputError, match=r"No space left on device.*resume"):
            out.add({"a": 1})


@pytest.mark.parametrize("command", ["features", "detect"])
def test_outputs_that_cannot_be_written_are_one_line(tmp_path, command):
    quad = [[-0.2, 0.21], [0.2, 0.2], [0.2, -0.2], [-0.2, -0.25]]
    req = json.dumps({"set": "legendre", "kind": "points", "points": quad, "plane": [0, 0, 2],
                      "desired": {"points": quad, "plane": [0, 0, 2], "z": 0.5}})  # fmt: skip
    if command == "features":
        args, stdin = ("features", "--json"), req
    else:
        import cv2

        frame = tmp_path / "f.png"
        cv2.imwrite(str(frame), np.full((480, 640), 255, np.uint8))
        sc = write_scenario(tmp_path / "s.yaml", TINY)
        args, stdin = ("detect", str(frame), "--target", str(sc), "--json"), ""
    with open("/dev/full", "w") as full:
        proc = subprocess.run(
            [sys.executable, "-m", "legvs", *args], input=stdin, stdout=full,
            stderr=subprocess.PIPE, text=True,
            env={**os.environ, "PYTHONPATH": str(ROOT), "MUJOCO_GL": "egl"},
        )  # fmt: skip
    assert proc.returncode == 2 and "No space left" in proc.stderr
    assert "Traceback" not in proc.stderr and proc.stderr.strip().count("\n") == 0


def test_features_reads_a_bounded_stdin(monkeypatch):
    import io

    from legvs.cli import features_json

    monkeypatch.setattr(features_json, "MAX_REQUEST_CHARS", 100)
    assert features_json.serve(io.StringIO(" " * 200), io.StringIO()) == 2
    monkeypatch.setattr(features_json, "MAX_REQUEST_CHARS", 10**6)
    monkeypatch.setattr(features_json, "MAX_REQUESTS", 2)
    assert features_json.serve(io.StringIO("[{}, {}, {}]"), io.StringIO()) == 2


@pytest.mark.parametrize("camera", ["-1", "64"])
def test_a_camera_index_out_of_range_is_refused(tmp_path, capsys, camera):
    from legvs.cli import main as cli

    sc = write_scenario(tmp_path / "s.yaml", TINY)
    assert cli.main(["detect", "--camera", camera, "--target", str(sc), "--json"]) == 2
    assert "--camera: expected a camera index in 0..63" in capsys.readouterr().err


def test_an_overlay_that_names_a_file_is_refused(tmp_path, capsys):
    import cv2

    from legvs.cli import main as cli

    frame = tmp_path / "f.png"
    cv2.imwrite(str(frame), np.full((480, 640), 255, np.uint8))
    sc = write_scenario(tmp_path / "s.yaml", TINY)
    taken = tmp_path / "taken"
    taken.write_text("x")
    argv = ["detect", str(frame), "--target", str(sc), "--overlay", str(taken)]
    assert cli.main(argv) == 2
    assert "overlay folder" in capsys.readouterr().err and taken.read_text() == "x"
