"""The ``legvs`` command line.

``legvs features --json`` evaluates feature sets on JSON requests (stdin -> stdout); see
``docs/features-cli.md`` for the stable request/response format. User errors print one line
on stderr and exit with status 2, without a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import warnings
from collections.abc import Sequence

import numpy as np

from legvs.errors import LegvsError
from legvs.features.evaluate import SingularInteractionWarning, evaluate_pair
from legvs.features.registry import FEATURE_SETS, make_feature_set

REQUEST_KINDS = ("points", "polygon")


class RequestError(LegvsError):
    """A malformed ``legvs features`` request."""


def _points(obj: object, field: str, n_min: int) -> np.ndarray:
    try:
        a = np.asarray(obj, dtype=float)
    except (TypeError, ValueError):
        raise RequestError(f"{field}: expected a list of [x, y] pairs, got {obj!r}") from None
    if a.ndim != 2 or a.shape[1] != 2 or len(a) < n_min or not np.all(np.isfinite(a)):
        raise RequestError(
            f"{field}: expected at least {n_min} finite [x, y] pairs, got {json.dumps(obj)[:80]}"
        )
    return a


def _plane(obj: object, field: str) -> np.ndarray:
    try:
        a = np.asarray(obj, dtype=float)
    except (TypeError, ValueError):
        a = np.zeros(0)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise RequestError(f"{field}: expected [A, B, C] (3 finite numbers), got {obj!r}")
    return a


def evaluate_request(req: object) -> dict[str, object]:
    """Evaluate one request object (see the module docstring) into a response dict."""
    if not isinstance(req, dict):
        raise RequestError(f"request: expected a JSON object, got {type(req).__name__}")
    allowed = {"set", "kind", "points", "plane", "desired", "options"}
    unknown = sorted(set(req) - allowed)
    if unknown:
        raise RequestError(f"{unknown[0]}: unknown field, expected one of {sorted(allowed)}")
    name = req.get("set")
    if name not in FEATURE_SETS:
        raise RequestError(f"set: expected one of {sorted(FEATURE_SETS)}, got {name!r}")
    kind = req.get("kind", "points")
    if kind not in REQUEST_KINDS:
        raise RequestError(f"kind: expected one of {list(REQUEST_KINDS)}, got {kind!r}")
    n_min = 3 if kind == "polygon" else 1
    if "points" not in req:
        raise RequestError("points: missing (expected a list of [x, y] pairs)")
    xy = _points(req["points"], "points", n_min)
    plane = _plane(req.get("plane"), "plane")
    desired = req.get("desired")
    if not isinstance(desired, dict):
        raise RequestError(f"desired: expected an object with points, plane, z, got {desired!r}")
    bad = sorted(set(desired) - {"points", "plane", "z"})
    if bad:
        raise RequestError(f"desired.{bad[0]}: unknown field, expected points, plane, z")
    xy_star = _points(desired.get("points"), "desired.points", n_min)
    plane_star = _plane(desired.get("plane"), "desired.plane")
    z = desired.get("z")
    if not (isinstance(z, int | float) and not isinstance(z, bool) and z > 0 and math.isfinite(z)):
        raise RequestError(f"desired.z: expected a positive depth [m], got {z!r}")
    options = req.get("options", {})
    if not isinstance(options, dict):
        raise RequestError(f"options: expected an object, got {options!r}")
    try:
        fs = make_feature_set(name, options)
    except LegvsError as exc:
        raise RequestError(str(exc)) from None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SingularInteractionWarning)
        try:
            ev = evaluate_pair(fs, kind, xy, plane, xy_star, plane_star, float(z))
        except LegvsError as exc:
            raise RequestError(f"points: {exc}") from None
    return {
        "names": list(ev.current.names),
        "s": ev.current.s.tolist(),
        "s_star": ev.desired.s.tolist(),
        "error": ev.error.tolist(),
        "L": ev.current.L.tolist(),
        "L_star": ev.desired.L.tolist(),
        "warnings": list(ev.warnings),
    }


def cmd_features(args: argparse.Namespace) -> int:
    """``legvs features --json``: requests on stdin, responses on stdout."""
    text = sys.stdin.read()
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        print(f"legvs features: stdin: invalid JSON ({exc})", file=sys.stderr)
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
    json.dump(out, sys.stdout)
    sys.stdout.write("\n")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="legvs",
        description="Image-moment visual servoing with Legendre and geometric moments.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser(
        "features",
        help="evaluate feature sets (s, s*, L, L*) on JSON requests",
        description="Read one JSON request object (or an array of them) on stdin and print "
        "the response(s) on stdout. Request: {set, kind, points, plane, desired: {points, "
        "plane, z}, options}. See docs/features-cli.md.",
    )
    p.add_argument(
        "--json", action="store_true", required=True, help="JSON in, JSON out (the only format)"
    )
    p.set_defaults(func=cmd_features)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except LegvsError as exc:
        print(f"legvs: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
