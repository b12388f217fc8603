"""The JSON protocol of ``legvs features --json`` (``docs/features-cli.md``).

A request ``{set, kind, points, plane, desired: {points, plane, z}, options}`` names a
feature set, a target kind whose moments follow from image points (``points``: discrete
moments; ``region``: the polygon's interior, ``polygon`` accepted as an alias), the current
image points and plane ``(A, B, C)``, and the desired ones; the response holds
``{names, s, s_star, error, L, L_star, warnings}``.
"""

from __future__ import annotations

import json
import sys
import warnings

import numpy as np

from legvs.cli.console import write_stdout
from legvs.errors import (
    InputError,
    LegvsError,
    finite_float,
    long_integer_or_int,
    quote,
    representable,
)
from legvs.features.evaluate import SingularInteractionWarning, evaluate_pair
from legvs.features.registry import FEATURE_SETS, make_feature_set
from legvs.scenario.schema import MAX_ITEMS
from legvs.targets import KIND_ALIASES, target_kind

#: Kinds whose moments are a function of the image points alone.
REQUEST_KINDS: tuple[str, ...] = ("points", "region")


class RequestError(LegvsError):
    """A malformed ``legvs features`` request."""


#: Most points in one request (the schema's list bound).
MAX_POINTS = MAX_ITEMS
#: Largest normalized image coordinate in a request (``|x|``, ``|y|``): 89.99994 deg off
#: the optical axis; moments of order 6 of such points (1e36) stay far within a float.
MAX_COORDINATE = 1e6


def _numbers(obj: object) -> np.ndarray | None:
    """A nested list of JSON numbers (no booleans, no strings) as an array, else None."""

    def ok(v: object) -> bool:
        if isinstance(v, list):
            return len(v) <= MAX_POINTS and all(ok(x) for x in v)
        return isinstance(v, int | float) and not isinstance(v, bool)

    try:
        if not ok(obj):
            return None
        representable(obj, "numbers")  # no integer beyond a float's range (10**400)
    except (RecursionError, InputError):
        return None
    try:
        return np.asarray(obj, dtype=float)
    except (TypeError, ValueError, OverflowError):  # ragged
        return None


def _points(obj: object, field: str, n_min: int) -> np.ndarray:
    a = _numbers(obj)
    if a is None or a.ndim != 2 or a.shape[1] != 2 or len(a) < n_min:
        raise RequestError(
            f"{field}: expected at least {n_min} (at most {MAX_POINTS}) [x, y] pairs of "
            f"numbers, got {quote(obj)}"
        )
    if not np.all(np.isfinite(a)):
        raise RequestError(f"{field}: expected finite coordinates, got {quote(obj)}")
    if np.abs(a).max() > MAX_COORDINATE:
        raise RequestError(
            f"{field}: expected normalized coordinates within +-{MAX_COORDINATE:g} (a point "
            f"{MAX_COORDINATE:g} focal lengths off the axis), got {quote(obj)}"
        )
    return a


def _plane(obj: object, field: str) -> np.ndarray:
    a = _numbers(obj)
    if a is None or a.shape != (3,) or not np.all(np.isfinite(a)):
        raise RequestError(f"{field}: expected [A, B, C] (3 finite numbers), got {quote(obj)}")
    return a


def _target(cls: type, xy: np.ndarray, field: str) -> object:
    """The target of kind ``cls`` whose points are ``xy``: the one validity check of the
    kind (a region's polygon simple, of non-zero area, ...), for the current and the desired
    points alike.

    Raises:
        RequestError: ``<field>: expected ..., got ...``.
    """
    try:
        with np.errstate(all="ignore"):
            return cls(xy)
    except LegvsError as exc:
        detail = str(exc).split(": ", 1)[-1] if str(exc).startswith("target.points") else exc
        raise RequestError(f"{field}: {detail}") from None


def _check_plane(plane: np.ndarray, xy: np.ndarray, field: str) -> None:
    """The plane ``1/Z = A x + B y + C`` must be in front of the camera at every point.

    ``1/Z <= 0`` is a plane behind the camera (or seen edge-on), ``1/Z = 0`` one at
    infinity: depths, and hence the interaction matrix, are undefined there.
    """
    inv_z = xy @ plane[:2] + plane[2]
    if not np.all(inv_z > 0):
        i = int(np.argmin(inv_z))
        raise RequestError(
            f"{field}: expected a plane in front of the camera at every point (1/Z = Ax + By "
            f"+ C > 0), got 1/Z = {inv_z[i]:.3g} at point {i} for {quote(plane.tolist())}"
        )


def evaluate_request(req: object) -> dict[str, object]:
    """Evaluate one request object (see the module docstring) into a response dict."""
    if not isinstance(req, dict):
        raise RequestError(f"request: expected a JSON object, got {type(req).__name__}")
    allowed = {"set", "kind", "points", "plane", "desired", "options"}
    unknown = sorted(set(req) - allowed)
    if unknown:
        raise RequestError(f"{unknown[0][:80]}: unknown field, expected one of {sorted(allowed)}")
    name = req.get("set")
    if not isinstance(name, str) or name not in FEATURE_SETS:
        raise RequestError(f"set: expected one of {sorted(FEATURE_SETS)}, got {quote(name)}")
    kind = req.get("kind", "points")
    if not isinstance(kind, str) or KIND_ALIASES.get(kind, kind) not in REQUEST_KINDS:
        raise RequestError(
            f"kind: expected one of {list(REQUEST_KINDS)} ('polygon' is an alias of "
            f"'region'), got {quote(kind)}"
        )
    cls = target_kind(kind)
    n_min = cls.min_points
    if "points" not in req:
        raise RequestError("points: missing (expected a list of [x, y] pairs)")
    xy = _points(req["points"], "points", n_min)
    plane = _plane(req.get("plane"), "plane")
    _check_plane(plane, xy, "plane")
    desired = req.get("desired")
    if not isinstance(desired, dict):
        raise RequestError(
            f"desired: expected an object with points, plane, z, got {quote(desired)}"
        )
    bad = sorted(set(desired) - {"points", "plane", "z"})
    if bad:
        raise RequestError(f"desired.{bad[0][:80]}: unknown field, expected points, plane, z")
    xy_star = _points(desired.get("points"), "desired.points", n_min)
    plane_star = _plane(desired.get("plane"), "desired.plane")
    _check_plane(plane_star, xy_star, "desired.plane")
    z = desired.get("z")
    try:
        depth = finite_float(z, "desired.z", "a positive depth [m]")
    except InputError as exc:
        raise RequestError(str(exc)) from None
    if not depth > 0:
        raise RequestError(f"desired.z: expected a positive depth [m], got {quote(z)}")
    options = req.get("options", {})
    if not isinstance(options, dict):
        raise RequestError(f"options: expected an object, got {quote(options)}")
    try:
        fs = make_feature_set(name, options)
    except LegvsError as exc:
        raise RequestError(str(exc)) from None
    # the same validity rules on both sides: the current points make a target of the kind
    # as the desired ones do (a region's polygon simple, ...), each named by its field
    target = _target(cls, xy_star, "desired.points")
    _target(cls, xy, "points")
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        # numbers out of a float's reach (coordinates of 1e20) end in the one error below,
        # not in RuntimeWarnings printed before it
        warnings.simplefilter("ignore", SingularInteractionWarning)
        try:
            ev = evaluate_pair(fs, target, xy, plane, xy_star, plane_star, depth)
        except LegvsError as exc:
            raise RequestError(f"points: {exc}") from None
    response = {
        "names": list(ev.current.names),
        "s": ev.current.s.tolist(),
        "s_star": ev.desired.s.tolist(),
        "error": ev.error.tolist(),
        "L": ev.current.L.tolist(),
        "L_star": ev.desired.L.tolist(),
    }
    for key, value in response.items():
        if key != "names" and not np.all(np.isfinite(value)):
            raise RequestError(
                f"points: expected coordinates whose features are finite numbers, got {key} "
                "not finite (coordinates too large, or a degenerate configuration)"
            )
    return {**response, "warnings": list(ev.warnings)}


#: Largest request document read from stdin [characters], and most requests in one array.
MAX_REQUEST_CHARS = 16 * 1024 * 1024
MAX_REQUESTS = 10_000


def serve(stdin=None, stdout=None) -> int:
    """Read the request(s) on ``stdin``, write the response(s) on ``stdout``; exit status.

    At most :data:`MAX_REQUEST_CHARS` characters are read, and an array holds at most
    :data:`MAX_REQUESTS` requests (each costs milliseconds): beyond either, exit 2.
    """
    stdin = sys.stdin if stdin is None else stdin
    if stdin is None:
        print("legvs features: stdin: expected JSON requests, got stdin closed", file=sys.stderr)
        return 2
    text = stdin.read(MAX_REQUEST_CHARS + 1)
    if len(text) > MAX_REQUEST_CHARS:
        print(
            f"legvs features: stdin: expected at most {MAX_REQUEST_CHARS} characters of JSON, "
            "got more",
            file=sys.stderr,
        )
        return 2
    try:
        # an integer literal past Python's integer-string limit is a token that the
        # request's checks refuse, naming its field (not a ValueError of the parser)
        data = json.loads(text, parse_int=long_integer_or_int)
    except json.JSONDecodeError as exc:
        print(f"legvs features: stdin: invalid JSON ({exc})", file=sys.stderr)
        return 2
    except RecursionError:
        print("legvs features: stdin: invalid JSON (nesting too deep)", file=sys.stderr)
        return 2
    if isinstance(data, list) and len(data) > MAX_REQUESTS:
        print(
            f"legvs features: stdin: expected at most {MAX_REQUESTS} requests in an array, "
            f"got {len(data)}",
            file=sys.stderr,
        )
        return 2
    try:
        if isinstance(data, list):
            out: object = []
            for i, req in enumerate(data):
                try:
                    out.append(evaluate_request(req))  # type: ignore[union-attr]
                except RequestError as exc:
                    raise RequestError(f"request[{i}].{exc}") from None
        else:
            out = evaluate_request(data)
    except RequestError as exc:
        print(f"legvs features: {exc}", file=sys.stderr)
        return 2
    text = json.dumps(out) + "\n"
    if stdout is None:
        write_stdout(text)  # InputError (exit 2) when stdout cannot take it
    else:
        stdout.write(text)
    return 0
