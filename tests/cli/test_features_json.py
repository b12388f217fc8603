"""``legvs features --json``: the stable JSON interface."""

from __future__ import annotations

import contextlib
import io
import json
import subprocess
import sys

import numpy as np
import pytest

SQ = [[-0.2, 0.2], [0.2, 0.2], [0.2, -0.2], [-0.2, -0.2]]
QUAD = [[-0.37, 0.5], [0.03, 0.3], [0.53, -0.6], [-0.19, -0.2]]


def call(payload, raw: bool = False):
    """``legvs features --json`` on ``payload``: (exit status, stdout, stderr).

    In this process, through the command line's own entry point (parser, error handling and
    exit statuses): a subprocess would compile the feature kernels again on a cold cache
    (about half a minute). The real process, pipes and all, is tested below.
    """
    from legvs.cli.main import main

    text = payload if raw else json.dumps(payload)
    out, err, stdin = io.StringIO(), io.StringIO(), sys.stdin
    sys.stdin = io.StringIO(text)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            rc = main(["features", "--json"])
    finally:
        sys.stdin = stdin
    return rc, out.getvalue(), err.getvalue()


def request(**kw):
    req = {
        "set": "legendre",
        "kind": "points",
        "points": QUAD,
        "plane": [0.1, -0.2, 2.0],
        "desired": {"points": QUAD, "plane": [0, 0, 2.0], "z": 0.5},
    }
    req.update(kw)
    return req


def test_single_request():
    rc, out, err = call(request())
    assert rc == 0, err
    r = json.loads(out)
    assert r["names"] == ["xn", "yn", "an", "r1", "r2", "alpha"]
    assert np.allclose(r["error"], 0.0) and np.array(r["L"]).shape == (6, 6)
    assert r["warnings"] == []


def test_array_of_requests_in_order_with_warnings():
    reqs = [
        request(set=s, kind=k)
        for s in ("legendre", "legendre-paper", "geometric")
        for k in ("points", "polygon")
    ]
    reqs.append(
        request(
            set="legendre-paper", points=SQ, desired={"points": SQ, "plane": [0, 0, 2.0], "z": 0.5}
        )
    )
    rc, out, err = call(reqs)
    assert rc == 0, err
    res = json.loads(out)
    assert len(res) == len(reqs)
    assert res[2]["names"][-1] == "beta" and res[4]["names"][3] == "r1"
    assert any("near-singular" in w for w in res[-1]["warnings"])


@pytest.mark.parametrize(
    "bad,field",
    [
        (request(set="hu"), "set"),
        (request(kind="blob"), "kind"),
        (request(points=[[0, 0, 1]]), "points"),
        (request(plane=[0, 2]), "plane"),
        (request(desired={"points": QUAD, "plane": [0, 0, 2]}), "desired.z"),
        (request(options={"orientation": "x"}), "options.orientation"),
        (request(color=1), "color"),
    ],
)
def test_invalid_requests_exit_2_naming_the_field(bad, field):
    rc, out, err = call(bad)
    assert rc == 2 and out == ""
    assert err.startswith(f"legvs features: {field}") and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_invalid_request_in_array_names_its_index():
    rc, _, err = call([request(), request(kind="blob")])
    assert rc == 2 and "request[1].kind" in err


def test_invalid_json():
    rc, _, err = call("{not json", raw=True)
    assert rc == 2 and "invalid JSON" in err


def test_a_reader_that_closes_the_pipe_gets_no_traceback():
    # `legvs features --json < many.json | head -c 100`: the reader stops early
    proc = subprocess.Popen(
        [sys.executable, "-m", "legvs.cli.main", "features", "--json"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert proc.stdin is not None and proc.stdout is not None and proc.stderr is not None
    proc.stdin.write(json.dumps([request()] * 3000).encode())
    proc.stdin.close()
    head = proc.stdout.read(100)
    proc.stdout.close()  # the reader is gone: the next writes raise BrokenPipeError
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141, err
    assert len(head) == 100 and "Traceback" not in err and err == ""


def test_the_real_process_exits_2_naming_the_field_without_a_traceback():
    p = subprocess.run(
        [sys.executable, "-m", "legvs", "features", "--json"],
        input=json.dumps(request(kind="blob")),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr.startswith("legvs features: kind") and "Traceback" not in p.stderr
