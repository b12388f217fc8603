"""Property-based tests of the parsers and protocols (``hypothesis``): the scenario schema,
``--set``, ``legvs features --json``, calibration files and ``--starts`` files, each
through its public entry point. Whatever the input, a parser returns a valid value or
raises one ``LegvsError`` whose message is one line; never another exception.

Bounded and deterministic: a fixed number of examples each, derandomized, no example
database, no deadline (a loaded machine is slow, not wrong).
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import sys
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from legvs.errors import LegvsError

BOUNDED = settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)

#: Hostile scalars: integers past a float's range and past the integer-string limit,
#: infinities, NaN, booleans, control characters, sexagesimal-looking strings.
hostile_scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(),
    st.integers(min_value=10**300, max_value=10**320),
    st.sampled_from([2**63, -(2**63) - 1]),
    st.sampled_from([400, -400, 4400]).map(lambda e: 10 ** abs(e) * (1 if e > 0 else -1)),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([1e400, -1e400, 1e308, 5e-324, -0.0]),
    st.text(max_size=12),
    st.sampled_from(["1:2", "12:30:00", "010", "0x1F", "0o17", ".inf", "a\nb", "1e400", "~"]),
)
hostile_values = st.recursive(
    hostile_scalars,
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=3)
    ),
    max_leaves=8,
)

#: Key paths of the scenario schema (and a few that are not).
KEYS = [
    "name", "backend", "camera.resolution", "camera.fovy_deg", "camera.rate_hz",
    "camera.supersample", "target.shape", "target.kind", "target.points", "target.components",
    "target.exponent", "target.harmonics", "target.dot_radius", "desired.depth",
    "desired.translation", "start.translation", "start.rpy_deg", "features.set",
    "features.options", "control.gain", "control.gain.l0", "control.max_iterations",
    "control.damping", "control.settle_time", "noise.seed", "noise.pixel_sigma",
    "noise.lighting", "sweep.translation_range", "output.directory", "nonsense", "control.x",
]  # fmt: skip


def _one_line(exc: BaseException) -> None:
    text = str(exc)
    assert text and "\n" not in text.strip() and "Traceback" not in text, text


def _base() -> dict:
    return {"backend": "kinematic", "target": {"shape": "quadrilateral"}}


def _assign(data: dict, path: str, value: object) -> None:
    *parents, leaf = path.split(".")
    node = data
    for k in parents:
        node = node.setdefault(k, {}) if isinstance(node.get(k, {}), dict) else {}
    node[leaf] = value


@BOUNDED
@given(st.lists(st.tuples(st.sampled_from(KEYS), hostile_values), min_size=1, max_size=3))
def test_the_scenario_schema_takes_any_values(assignments):
    from legvs.scenario.spec import from_mapping

    data = _base()
    for path, value in assignments:
        _assign(data, path, value)
    try:
        sc = from_mapping(data, "prop.yaml")
    except LegvsError as exc:
        _one_line(exc)
        assert str(exc).startswith("prop.yaml: ")
        return
    assert math.isfinite(sc.desired.depth) and sc.control.max_iterations >= 1


yaml_texts = st.one_of(
    st.text(max_size=30),
    st.from_regex(r"[-+]?[0-9_]{0,12}(\.[0-9_]{0,6})?([eE][-+]?[0-9]{1,4})?", fullmatch=True),
    st.from_regex(r"[0-9]{1,3}(:[0-9]{1,2}){1,3}(\.[0-9]*)?", fullmatch=True),
    st.sampled_from(
        ["1" * 6000, "0x" + "f" * 5000, "[" * 50, "{a: *b}", "&a [*a]", "!!python/none"]
    ),
)


@BOUNDED
@given(st.sampled_from(KEYS), yaml_texts)
def test_set_takes_any_text(key, text):
    from legvs.scenario.spec import from_mapping, set_key

    data = _base()
    try:
        set_key(data, f"{key}={text}")
        from_mapping(data, "prop.yaml")
    except LegvsError as exc:
        _one_line(exc)


@BOUNDED
@given(st.from_regex(r"[0-9]{1,3}(:[0-9]{1,2}){1,2}", fullmatch=True))
def test_set_never_reads_a_sexagesimal_number(text):
    from legvs.scenario.spec import set_key

    data: dict = {}
    set_key(data, f"control.gain={text}")
    assert data["control"]["gain"] == text  # a string, refused by the schema as a gain


@BOUNDED
@given(st.floats(min_value=1e-300, max_value=1e300))
def test_set_reads_back_every_finite_number_exactly(x):
    from legvs.scenario.spec import set_key

    data: dict = {}
    set_key(data, f"control.feature_tol={x!r}")
    assert data["control"]["feature_tol"] == x


def _serve(text: str) -> tuple[int, str, str]:
    from legvs.cli import features_json

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err):
        rc = features_json.serve(io.StringIO(text), out)
    return rc, out.getvalue(), err.getvalue()


coordinates = st.one_of(
    st.floats(min_value=-0.3, max_value=0.3),
    st.sampled_from([0.0, 1e20, -1e20, 1e6, 10**400, float("inf")]),
)
point_lists = st.lists(st.lists(coordinates, min_size=2, max_size=2), min_size=0, max_size=7)
requests = st.fixed_dictionaries(
    {
        "set": st.sampled_from(["legendre", "geometric", "legendre-redundant", "nope"]),
        "kind": st.sampled_from(["points", "region", "polygon", "scene"]),
        "points": point_lists,
        "plane": st.one_of(
            st.just([0, 0, 2]), st.lists(coordinates, min_size=3, max_size=3), hostile_values
        ),
        "desired": st.one_of(
            st.fixed_dictionaries(
                {
                    "points": point_lists,
                    "plane": st.just([0.0, 0.0, 2.0]),
                    "z": st.one_of(st.just(0.5), hostile_scalars),
                }
            ),
            hostile_values,
        ),
    }
)


@BOUNDED
@given(requests)
def test_features_requests_answer_or_refuse_in_one_line(req):
    limit = sys.get_int_max_str_digits()
    sys.set_int_max_str_digits(0)  # write integers past the limit as their digits
    try:
        text = json.dumps(req)
    finally:
        sys.set_int_max_str_digits(limit)
    rc, out, err = _serve(text)
    assert rc in (0, 2), err
    if rc == 0:
        response = json.loads(out)
        assert set(response) >= {"names", "s", "s_star", "error", "L", "L_star", "warnings"}
        assert all(math.isfinite(v) for row in [response["s"], *response["L"]] for v in row)
        assert err == ""
    else:
        assert out == "" and err.count("\n") == 1 and err.startswith("legvs features: "), err


SQUARE = [[0.1, 0.1], [-0.1, 0.1], [-0.1, -0.1], [0.1, -0.12]]
near_square = st.lists(
    st.tuples(st.floats(min_value=-0.05, max_value=0.05), st.floats(-0.05, 0.05)),
    min_size=4,
    max_size=4,
).map(lambda d: [[x + dx, y + dy] for (x, y), (dx, dy) in zip(SQUARE, d, strict=True)])
plausible_requests = st.fixed_dictionaries(
    {
        "set": st.sampled_from(["legendre", "geometric", "legendre-redundant"]),
        "kind": st.sampled_from(["points", "region"]),
        "points": st.one_of(near_square, point_lists),
        "plane": st.tuples(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5), st.floats(0.5, 5)).map(list),
        "desired": st.fixed_dictionaries(
            {"points": st.just(SQUARE), "plane": st.just([0, 0, 2]), "z": st.floats(0.1, 5)}
        ),
    }
)


@BOUNDED
@given(st.one_of(requests, plausible_requests))
def test_plausible_requests_answer_with_finite_numbers(req):
    test_features_requests_answer_or_refuse_in_one_line.hypothesis.inner_test(req)


@BOUNDED
@given(st.text(max_size=200))
def test_features_takes_any_text_on_stdin(text):
    rc, _, err = _serve(text)
    assert rc == 2 and err.count("\n") == 1, err


calibration_fields = st.fixed_dictionaries(
    {
        "image_width": st.one_of(st.just(640), hostile_scalars),
        "image_height": st.one_of(st.just(480), hostile_scalars),
        "camera_matrix": st.one_of(
            st.just({"data": [500, 0, 320, 0, 500, 240, 0, 0, 1]}),
            st.fixed_dictionaries({"data": st.lists(hostile_scalars, max_size=10)}),
            hostile_values,
        ),
        "distortion_model": st.sampled_from(
            ["plumb_bob", "equidistant", "rational_polynomial", "x"]
        ),
        "distortion_coefficients": st.one_of(
            st.none(),
            st.fixed_dictionaries({"data": st.lists(hostile_scalars, max_size=9)}),
        ),
    }
)


@BOUNDED
@given(calibration_fields)
def test_calibration_files_load_or_refuse_in_one_line(tmp_path_factory, fields):
    from legvs.camera.calibration import load_calibration

    path = Path(tmp_path_factory.mktemp("cal")) / "cal.yaml"
    try:
        text = yaml.safe_dump(fields)
    except (ValueError, yaml.YAMLError):
        return
    path.write_text(text)
    try:
        cal = load_calibration(path)
    except LegvsError as exc:
        _one_line(exc)
        return
    assert cal.width >= 1 and cal.height >= 1


@BOUNDED
@given(st.text(alphabet=st.characters(codec="utf-8"), max_size=300))
def test_calibration_text_of_either_format_loads_or_refuses(tmp_path_factory, text):
    from legvs.camera.calibration import load_calibration

    folder = Path(tmp_path_factory.mktemp("caltext"))
    for head in ("", "%YAML:1.0\n"):
        path = folder / "cal.yaml"
        path.write_text(head + text, encoding="utf-8")
        try:
            load_calibration(path)
        except LegvsError as exc:
            _one_line(exc)


START_COLUMNS = ["tx_m", "ty_m", "tz_m", "roll_deg", "pitch_deg", "yaw_deg"]
cells = st.one_of(
    st.floats(min_value=-1, max_value=1).map(repr),
    st.sampled_from(["", "nan", "inf", "1e400", "1" * 6000, "x", '"', "1,2", "\n"]),
    st.text(max_size=8),
)


@BOUNDED
@given(
    st.lists(st.sampled_from([*START_COLUMNS, "run", "other"]), min_size=1, max_size=8),
    st.lists(st.lists(cells, min_size=0, max_size=9), max_size=5),
)
def test_starts_files_load_or_refuse_in_one_line(tmp_path_factory, header, rows):
    from legvs.runs.jobs import read_starts

    path = Path(tmp_path_factory.mktemp("starts")) / "starts.csv"
    path.write_text("\n".join([",".join(header), *(",".join(r) for r in rows)]) + "\n")
    try:
        starts = read_starts(path)
    except LegvsError as exc:
        _one_line(exc)
        return
    assert starts and all(math.isfinite(x) for t, r in starts for x in (*t, *r))


@BOUNDED
@given(
    st.lists(
        st.lists(st.floats(min_value=-1, max_value=1), min_size=6, max_size=6),
        min_size=1,
        max_size=5,
    )
)
def test_starts_read_back_as_written(tmp_path_factory, starts):
    from legvs.runs.jobs import read_starts

    path = Path(tmp_path_factory.mktemp("starts")) / "starts.csv"
    lines = [",".join(START_COLUMNS), *(",".join(repr(x) for x in s) for s in starts)]
    path.write_text("\n".join(lines) + "\n")
    assert [list(t) + list(r) for t, r in read_starts(path)] == starts


@pytest.mark.parametrize("digits", [4300, 4301, 6000])
def test_long_literals_are_tokens_at_the_limit(digits):
    from legvs.core.files import load_yaml
    from legvs.errors import LongInteger

    value = load_yaml("9" * digits, "x")
    assert isinstance(value, LongInteger) == (digits > 4300)


#: Values at the edges of what the schema accepts, per key (a scenario that validates runs).
EDGES = {
    "control.gain": [1e-300, 1e-6, 0.5, 59.0, {"l0": 59.0, "linf": 1e-300, "slope": 1e300}],
    "control.damping": [0.0, 1e-300, 1e300],
    "control.max_linear": [None, 1e-300, 1e300],
    "control.max_angular": [None, 1e-300, 1e300],
    "control.feature_tol": [1e-300, 1e300],
    "control.divergence": [1.0000001, 1e300],
    "control.floor_factor": [0.0, 1000.0],
    "control.settle_time": [None, 1e-300, 60.0],
    "control.visibility_margin": [None, 0.0, 1000.0],
    "control.interaction": ["current", "desired", "mean"],
    "control.pseudo_inverse": ["damped", "truncated", "levenberg-marquardt"],
    "noise.pixel_sigma": [0.0, 1e-300, 1e300],
    "camera.rate_hz": [30.0, 1000.0],
    "control.stall_window": [None, 1e-300, 1000.0],
    "control.stall_change": [1e-300, 0.999999],
    "control.near_goal_tol": [[1e-300, 1e-300], [1e300, 1e300]],
    "start.rpy_deg": [[0.0, 0.0, 0.0], [0.0, 0.0, 179.0], [1e-300, 0.0, 0.0]],
}


@settings(BOUNDED, max_examples=25)
@given(st.lists(st.sampled_from(sorted(EDGES)), min_size=1, max_size=4, unique=True), st.data())
def test_a_scenario_that_validates_also_runs(keys, data):
    from legvs.runs import build, execute
    from legvs.scenario.spec import from_mapping

    sc_data = dict(_base(), control={"max_iterations": 4}, output={"plots": False})
    for key in keys:
        _assign(sc_data, key, data.draw(st.sampled_from(EDGES[key]), label=key))
    try:
        exp = build.prepare(from_mapping(sc_data, "prop.yaml"), "prop.yaml")
    except LegvsError as exc:
        _one_line(exc)
        return
    tr = execute.simulate(exp)
    assert tr.status != "failed", (sc_data, tr.message)
