"""legvs behaves as a library and as a command: no import side effects, exact key paths in
every error, refused empty files, documented exit statuses, version and entry points."""

from __future__ import annotations

import copy
import dataclasses
import doctest
import io
import json
import os
import subprocess
import sys
import typing
from pathlib import Path

import pytest

import legvs
from legvs.cli import main as cli
from legvs.errors import InputError
from legvs.scenario import spec as scenario

ROOT = Path(__file__).resolve().parents[1]


def run_python(code: str) -> str:
    """Run ``code`` in a fresh interpreter without ``MUJOCO_GL`` (the tests set it)."""
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env
    )
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout.strip()


def test_importing_the_command_line_loads_no_simulator_plotting_or_kernels():
    loaded = run_python(
        "import sys, legvs.cli.main; from legvs.cli.main import build_parser; build_parser(); "
        "print(sorted(m for m in ('mujoco', 'cv2', 'matplotlib', 'numba', 'pinocchio') "
        "if m in sys.modules))"
    )
    assert loaded == "[]"


def test_imports_leave_matplotlib_numba_and_mujoco_settings_alone():
    out = run_python(
        "import os, matplotlib, numba; backend = matplotlib.get_backend(); "
        "rc = dict(matplotlib.rcParams); cache = numba.config.CACHE_DIR; "
        "import legvs.output.plots, legvs.moments, legvs.loop.runner, legvs.sim.kinematic, "
        "legvs.runs.build, legvs.runs.execute, legvs.runs.record, legvs.sim.arm; "
        "print(matplotlib.get_backend() == backend, dict(matplotlib.rcParams) == rc, "
        "numba.config.CACHE_DIR == cache, 'MUJOCO_GL' in os.environ)"
    )
    assert out == "True True True False"


def test_legvs_kernels_are_cached_in_the_package_folder_and_yours_are_not(tmp_path):
    """The package's kernels go to its digest folder; a user's kernel does not."""
    code = (
        "import numba, legvs.core.kernel as k; from numba.core import caching\n"
        "def mine(x):\n    return x + 1\n"
        "loc = [c for c in caching.CacheImpl._locator_classes]\n"
        "print(loc.index(k._PackageCacheLocator) == 1)\n"
        "import legvs.moments.geometric as g\n"
        "print(k._PackageCacheLocator.from_function(mine, __file__ if '__file__' in dir() "
        "else 'x.py') is None)\n"
    )
    assert run_python(code) == "True\nTrue"


def test_help_documents_every_argument():
    parser = cli.build_parser()
    sub = parser._subparsers._group_actions[0]
    assert set(sub.choices) >= {"run", "compare", "sweep", "validate", "features"}
    for name, p in sub.choices.items():
        for action in p._actions:
            if action.dest in ("help",):
                continue
            assert action.help, f"legvs {name}: {action.dest} has no help"


def test_version_and_module_entry_point():
    out = subprocess.run(
        [sys.executable, "-m", "legvs", "--version"], capture_output=True, text=True, timeout=60
    )
    assert out.returncode == 0 and out.stdout.strip() == f"legvs {legvs.__version__}"
    assert (ROOT / "LICENSE").read_text().startswith("BSD 3-Clause License")
    assert (ROOT / "legvs" / "py.typed").exists()


def test_flat_api_and_its_docstring_example():
    for name in legvs.__all__:
        if name != "make_eye_in_hand":  # imports MuJoCo; covered by the arm tests
            assert getattr(legvs, name) is not None
    failures, tried = doctest.testmod(legvs)
    assert tried > 0 and failures == 0


@pytest.mark.parametrize("text", ["", "# only a comment\n", "---\n"])
def test_an_empty_scenario_file_is_refused(tmp_path, capsys, text):
    path = tmp_path / "empty.yaml"
    path.write_text(text)
    assert cli.main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: expected a mapping of scenario keys, got an empty file" in err


def test_binary_and_duplicate_keys_are_input_errors(tmp_path, capsys):
    binary = tmp_path / "bin.yaml"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff\xfe")
    assert cli.main(["validate", str(binary)]) == 2
    assert "binary data" in capsys.readouterr().err
    dup = tmp_path / "dup.yaml"
    dup.write_text("backend: kinematic\ncontrol: {gain: 0.5}\ncontrol: {gain: 0.7}\n")
    assert cli.main(["validate", str(dup)]) == 2
    err = capsys.readouterr().err
    assert "'control' twice" in err and "line 3" in err and len(err.splitlines()) == 1


# -- every leaf of a resolved scenario, made invalid, is reported by its exact key path -----
def _leaves(node: object, path: str = ""):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _leaves(v, f"{path}.{k}" if path else k)
    else:
        yield path, node


def _set(data: dict, path: str, value: object) -> None:
    *parents, last = path.split(".")
    for k in parents:
        data = data[k]
    data[last] = value


def _field(path: str) -> dataclasses.Field:
    """The schema field of a key of :func:`resolved` (a tagged union: its kind's member)."""
    cls: type = scenario.Scenario
    *parents, last = path.split(".")
    for k in parents:
        f = {f.name: f for f in dataclasses.fields(cls)}[k]
        if f.metadata.get("members"):
            kind = dict(_leaves(resolved()))[f"{k}.{f.metadata['tag']}"]
            cls = f.metadata["members"][kind]
        else:
            cls = typing.get_type_hints(cls)[k]
    return {f.name: f for f in dataclasses.fields(cls)}[last]


def resolved() -> dict:
    sc = scenario.load(ROOT / "scenarios" / "er2.yaml")
    return scenario.to_mapping(sc)


LEAVES = [p for p, _ in _leaves(resolved())]


@pytest.mark.parametrize("path", LEAVES)
def test_a_wrongly_typed_leaf_is_named_by_its_path(path):
    data = copy.deepcopy(resolved())
    value = dict(_leaves(data))[path]
    if isinstance(value, list) and value:
        _set(data, path, [["wrong"], *value[1:]])
        expected = f"{path}[0]"
    else:
        _set(data, path, ["wrong"])
        expected = path
    with pytest.raises(InputError) as err:
        scenario.from_mapping(data, "f.yaml")
    message = str(err.value)
    assert message.startswith((f"f.yaml: {expected}:", f"f.yaml: {expected}[")), message


CHECKED = [p for p in LEAVES if _field(p).metadata.get("check")]


@pytest.mark.parametrize("path", CHECKED)
def test_a_leaf_out_of_its_range_is_named_by_its_path(path):
    check = _field(path).metadata["check"]
    value = dict(_leaves(resolved()))[path]
    candidates = ("a/b", "." * 3) if isinstance(value, str) else (-1, 0, 10**9)
    if isinstance(value, list):  # every number of the (nested) list replaced by a candidate

        def fill(v: object, c: object) -> object:
            return [fill(x, c) for x in v] if isinstance(v, list) else c

        def refused(v: list) -> bool:
            try:
                return not check(tuple(v))
            except (TypeError, ValueError):  # not of the leaf's shape
                return False

        # an empty default (a schedule): one entry of a pair or triple of candidates
        shaped = [[[c, c]] for c in candidates] + [[[c, c, c]] for c in candidates]
        tries = [fill(value, c) for c in candidates] if value else shaped
        bad = next(v for v in tries if refused(v))
    else:
        bad = next(c for c in candidates if not check(c))
    data = copy.deepcopy(resolved())
    _set(data, path, bad)
    with pytest.raises(InputError) as err:
        scenario.from_mapping(data, "f.yaml")
    assert str(err.value).startswith(f"f.yaml: {path}:"), str(err.value)


def test_checked_leaves_cover_the_ranges_of_the_schema():
    assert {"control.gain", "camera.rate_hz", "noise.frame_sigma", "target.dot_radius"} <= set(
        CHECKED
    )


@pytest.mark.parametrize(
    ("gain", "path"),
    [
        ({"l0": 1.0, "linf": 2.0, "slope": 3.0}, "control.gain.linf"),
        ({"l0": 4.0, "linf": 0.4, "slope": -1.0}, "control.gain.slope"),
        ({"l0": 4.0, "linf": 0.4, "slope": 30.0, "x": 1}, "control.gain.x"),
    ],
)
def test_adaptive_gain_keys(gain, path):
    data = resolved()
    data["control"]["gain"] = gain
    with pytest.raises(InputError, match=f"f.yaml: {path}"):
        scenario.from_mapping(data, "f.yaml")


def test_robot_names_come_from_the_assets_registry():
    from legvs.robot.assets import ROBOTS

    assert _field("robot.name").metadata["choices"] == tuple(sorted(ROBOTS))


# -- exit statuses ----------------------------------------------------------------------------
def small(tmp_path: Path, **control: object) -> Path:
    text = {
        "backend": "kinematic",
        "start": {"translation": [0.02, -0.01, -0.05], "rpy_deg": [3, -2, 5]},
        "control": {"gain": 1.0, "max_iterations": 1000, **control},
        "output": {"plots": False},
    }
    path = tmp_path / "small.yaml"
    path.write_text(json.dumps(text))
    return path


def test_exit_status_converged_and_not_converged(tmp_path):
    assert cli.main(["run", str(small(tmp_path)), "--out", str(tmp_path / "a")]) == 0
    path = small(tmp_path, max_iterations=5)
    assert cli.main(["run", str(path), "--out", str(tmp_path / "b")]) == 1
    assert cli.main(["run", str(tmp_path / "missing.yaml")]) == 2


def test_features_json_accepts_polygon_as_an_alias_of_region():
    req = {
        "set": "legendre",
        "points": [[-0.2, 0.21], [0.2, 0.2], [0.25, -0.2], [-0.2, -0.2]],
        "plane": [0, 0, 2],
        "desired": {
            "points": [[-0.2, 0.2], [0.2, 0.2], [0.2, -0.2], [-0.2, -0.2]],
            "plane": [0, 0, 2],
            "z": 0.5,
        },
    }
    from legvs.cli import features_json

    outs = []
    for kind in ("region", "polygon"):
        out = io.StringIO()
        assert features_json.serve(io.StringIO(json.dumps({**req, "kind": kind})), out) == 0
        outs.append(json.loads(out.getvalue()))
    assert outs[0] == outs[1]


def test_validating_a_kinematic_scenario_loads_no_mujoco():
    out = run_python(
        "import sys; from legvs.cli import main as cli; "
        f"rc = cli.main(['validate', {str(ROOT / 'scenarios' / 'sim_quad.yaml')!r}]); "
        "print(rc, 'mujoco' in sys.modules, 'cv2' in sys.modules, 'matplotlib' in sys.modules)"
    )
    assert out.splitlines()[-1] == "0 False False False"


def test_the_flat_api_declares_every_lazy_name():
    extra = {"DegenerateError", "InputError", "LegvsError", "TargetLost", "__version__"}
    assert set(legvs.__all__) == set(legvs._EXPORTS) | extra
    assert len(legvs.__all__) == len(set(legvs.__all__))


def test_every_public_function_and_class_has_a_docstring():
    import inspect

    for name in legvs.__all__:
        if name == "make_eye_in_hand":  # imports MuJoCo; documented in legvs.sim.mujoco
            continue
        value = getattr(legvs, name)
        if inspect.isfunction(value) or inspect.isclass(value):
            doc = inspect.getdoc(value) or ""
            assert doc.strip() and not doc.startswith(f"{value.__name__}("), name  # not a stub


def test_the_names_studies_use_are_public():
    """What the reports measure is reachable from ``from legvs import ...`` alone."""
    for name in ("run_sweep", "summarize_sweep", "sweep_summary_markdown", "run_basin",
                 "BasinPlan", "wilson_interval", "rate_text", "simulate", "target_scene",
                 "scenario_from_mapping", "dense_moments", "parse_feature_spec"):  # fmt: skip
        assert name in legvs.__all__ and callable(getattr(legvs, name)), name
    assert legvs.rate_text(18, 20) == "90 % [70-97]"
    assert legvs.scenario_from_mapping({"backend": "kinematic"}, "f").backend == "kinematic"
