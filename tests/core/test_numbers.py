"""Numbers that are not floats: integers beyond a float's range, literals beyond Python's
integer-string limit, infinities. Every reader refuses them in one line naming the key
(``legvs.errors.finite_float``, ``float_array``, ``representable``, ``LongInteger``)."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest

from legvs.core.files import load_yaml
from legvs.errors import (
    InputError,
    LongInteger,
    check_numbers,
    finite_float,
    float_array,
    quote,
)

HUGE = 10**400  # an integer no float holds
LONG = "1" * 6000  # a literal past Python's integer-string limit (4,300 digits)


def test_the_guard_refuses_what_no_float_holds():
    assert finite_float(3, "k") == 3.0 and finite_float(np.float32(2.5), "k") == 2.5
    for bad in (HUGE, -HUGE, float("inf"), float("nan"), True, "1", None, LongInteger(6000)):
        with pytest.raises(InputError, match=r"^k: expected a finite number, got "):
            finite_float(bad, "k")
    with pytest.raises(InputError, match=r"^p: expected finite numbers, got \[1, <an integer"):
        float_array([1, HUGE], "p")
    with pytest.raises(InputError, match=r"^t: "):
        check_numbers(plane=[0, 0, 2], t=HUGE)
    check_numbers(plane=np.array([0.0, 0.0, 2.0]), t=1.5, T_wc=None)


def test_quoting_a_long_integer_says_its_size_and_never_fails():
    assert quote(10**5000) == "<an integer of 5001 digits>"
    assert quote(HUGE) == "<an integer of 401 digits>"
    assert quote([-(10**6000)]) == "[<an integer of 6001 digits>]"
    assert quote(12345) == "12345"


def test_yaml_reads_numbers_as_yaml_1_2_and_long_literals_as_tokens():
    assert load_yaml("1:2", "x") == "1:2"  # YAML 1.1: the sexagesimal 62
    assert load_yaml("12:30:00", "x") == "12:30:00"
    assert load_yaml("010", "x") == 10  # YAML 1.1: octal 8
    assert load_yaml("0o17", "x") == 15 and load_yaml("0x1F", "x") == 31
    assert load_yaml("1e-6", "x") == 1e-6 and load_yaml("-.inf", "x") == -float("inf")
    assert load_yaml("[1, 2.5, 1_000]", "x") == [1, 2.5, 1000]
    token = load_yaml(LONG, "x")
    assert isinstance(token, LongInteger) and token.digits == 6000
    assert isinstance(load_yaml("0x" + "f" * 5000, "x"), LongInteger)


@pytest.mark.parametrize(
    ("assignment", "words"),
    [
        (f"control.gain={HUGE}", "control.gain: expected a finite number, got <an integer of 401"),
        (f"control.gain={LONG}", "control.gain: expected a finite number, got <an integer of 6000"),
        ("control.gain=1:2", "control.gain: expected a finite number, got '1:2'"),
        ("control.gain=1e400", "control.gain: expected a finite number, got inf"),
        (f"noise.seed={LONG}", "noise.seed: expected an integer, got <an integer of 6000"),
        (f"control.max_iterations={HUGE}", "control.max_iterations: expected an integer in"),
        (f"target.exponent={2**70}", "target.exponent: expected an integer in [-2^63, 2^63)"),
        (f"desired.depth={HUGE}", "desired.depth: expected a finite number"),
        (f"start.translation=[0, 0, {HUGE}]", "start.translation[2]: expected a finite number"),
        (f"features.options={{rho: {HUGE}}}", "features.options.rho: expected a finite number"),
        (f"control.gain={{l0: {HUGE}, linf: 1}}", "control.gain.l0: expected a finite number"),
        ("target.radius=1e300", "target.radius: expected a radius in (0, 100] m"),  # SVD failed
        ("target.points=[[1e20, 0], [0, 1], [1, 1]]", "target.points: expected coordinates"),
        ("target.harmonics=[[3, 1e300, 0]]", "target.harmonics: expected orders n in"),
    ],
)
def test_scenario_numbers_no_float_holds_are_one_line(tmp_path, capsys, assignment, words):
    from legvs.cli import main as cli

    path = tmp_path / "s.yaml"
    # a curve's keys belong to the region kind (a key of another kind is refused by name)
    region = assignment.split("=")[0] in ("target.exponent", "target.radius", "target.harmonics")
    path.write_text("backend: kinematic\n" + ("target: {kind: region}\n" if region else ""))
    assert cli.main(["validate", str(path), "--set", assignment]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err, err


def test_a_gain_that_validates_also_runs(tmp_path, capsys):
    """A gain of 1e200 overflowed the twist ("math domain error", exit 3): refused where it is
    read; a gain of 1e-300 allocated a stagnation window of 1e302 iterations: capped by the
    budget. Both ends of what validates run (never status failed)."""
    from legvs.cli import main as cli
    from legvs.runs import build, execute
    from legvs.scenario.spec import load

    path = tmp_path / "s.yaml"
    path.write_text(
        "backend: kinematic\ncamera: {rate_hz: 30}\ncontrol: {max_iterations: 5}\n"
        "start: {translation: [0.01, 0, 0]}\n"
    )
    for gain in ("1e200", "3000", "{l0: 3000, linf: 1}"):
        assert cli.main(["validate", str(path), "--set", f"control.gain={gain}"]) == 2
        assert "a gain below 100 x camera.rate_hz = 3000 1/s" in capsys.readouterr().err
    for gain in ("2999", "1e-300", "5e-324", "{linf: 1e-300}", "{l0: 2999, linf: 1e-300}"):
        exp = build.prepare(load(path, [f"control.gain={gain}"]), str(path))
        assert execute.simulate(exp).status != "failed", gain


def _request(**change: object) -> dict:
    sq = [[0.1, 0.1], [-0.1, 0.1], [-0.1, -0.1], [0.1, -0.12]]
    req = {
        "set": "geometric",
        "points": sq,
        "plane": [0, 0, 2],
        "desired": {"points": sq, "plane": [0, 0, 2], "z": 0.5},
    }
    req.update(change)
    return req


def _serve(text: str) -> tuple[int, str, str]:
    from legvs.cli import features_json

    out, err = io.StringIO(), io.StringIO()
    import contextlib

    with contextlib.redirect_stderr(err):
        rc = features_json.serve(io.StringIO(text), out)
    return rc, out.getvalue(), err.getvalue()


@pytest.mark.parametrize(
    ("text", "words"),
    [
        (json.dumps(_request(plane=[0, 0, HUGE])), "plane: expected [A, B, C]"),
        (
            json.dumps(_request(set="legendre"))[:-1] + f', "options": {{"rho": {LONG}}}}}',
            "options.rho: expected float, got <an integer of 6000 digits>",
        ),
        (
            json.dumps(_request(set="legendre", options={"rho": HUGE})),
            "options.rho: expected a finite number, got <an integer of 401 digits>",
        ),
        (json.dumps(_request()).replace('"z": 0.5', f'"z": {LONG}'), "desired.z: expected a"),
        (json.dumps(_request()).replace('"z": 0.5', '"z": 1e400'), "desired.z: expected a"),
        (json.dumps(_request(points=[[HUGE, 0], [0, 1], [1, 1]])), "points: expected at least"),
        (json.dumps(_request(points=[[1e20, 0], [0, 1], [1, 1]])), "points: expected normalized"),
    ],
)
def test_features_requests_with_numbers_no_float_holds_are_one_line(text, words):
    rc, out, err = _serve(text)
    assert rc == 2 and out == "" and err.count("\n") == 1 and words in err, err


def test_calibration_numbers_no_float_holds_are_one_line(tmp_path):
    from legvs.camera.calibration import load_calibration

    path = tmp_path / "cal.yaml"
    for k in (str(HUGE), LONG):
        path.write_text(
            f"image_width: 640\nimage_height: 480\ncamera_matrix: {{data: [{k}, 0, 320, 0, 500, "
            "240, 0, 0, 1]}\n"
        )
        with pytest.raises(InputError, match=r"camera_matrix.data: expected a list of 9"):
            load_calibration(path)
    path.write_text(
        f"image_width: {LONG}\nimage_height: 480\n"
        "camera_matrix: {data: [500, 0, 320, 0, 500, 240, 0, 0, 1]}\n"
    )
    with pytest.raises(InputError, match="image_width: expected an integer"):
        load_calibration(path)


def test_servo_step_refuses_a_time_stamp_or_plane_no_float_holds(tmp_path):
    from legvs.real.servo import Servo

    path = tmp_path / "s.yaml"
    path.write_text("backend: kinematic\ncamera: {resolution: [64, 48]}\n")
    servo = Servo.from_scenario(path)
    frame = np.full((48, 64), 255, np.uint8)
    for kwargs, key in (({"t": HUGE}, "t"), ({"plane": [0, 0, HUGE]}, "plane")):
        with pytest.raises(InputError, match=f"^{key}: expected"):
            servo.step(frame, **kwargs)
    with pytest.raises(InputError, match=r"^teach plane: expected"):
        servo.teach(frame, [0, 0, HUGE])
