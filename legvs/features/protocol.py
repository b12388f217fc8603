"""The JSON protocol of ``legvs features --json`` (``docs/features-cli.md``).

A request ``{set, kind, points, plane, desired: {points, plane, z}, options}`` names a
feature set, a target kind whose moments follow from image points (``points``: discrete
moments; ``region``: the polygon's interior, ``polygon`` accepted as an alias), the current
image points and plane ``(A, B, C)``, and the desired ones; the response holds
``{names, s, s_star, error, L, L_star, warnings}``.
"""

from __future__ import annotations

import json
import math
import sys
import warnings

import numpy as np

from legvs.errors import LegvsError
from legvs.features.evaluate import SingularInteractionWarning, evaluate_pair
from legvs.features.registry import FEATURE_SETS, make_feature_set
from legvs.targets import KIND_ALIASES, target_kind

#: Kinds whose moments are a function of the image points alone.
REQUEST_KINDS: tuple[str, ...] = ("points", "region")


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
    if not isinstance(name, str) or name not in FEATURE_SETS:
        shown = json.dumps(name)[:80]
        raise RequestError(f"set: expected one of {sorted(FEATURE_SETS)}, got {shown}")
    kind = req.get("kind", "points")
    if not isinstance(kind, str) or KIND_ALIASES.get(kind, kind) not in REQUEST_KINDS:
        raise RequestError(
            f"kind: expected one of {list(REQUEST_KINDS)} ('polygon' is an alias of "
            f"'region'), got {kind!r}"
        )
    cls = target_kind(kind)
    n_min = cls.min_points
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
            ev = evaluate_pair(fs, cls(xy_star), xy, plane, xy_star, plane_star, float(z))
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


def serve(stdin=sys.stdin, stdout=sys.stdout) -> int:
    """Read the request(s) on ``stdin``, write the response(s) on ``stdout``; exit status."""
    text = stdin.read()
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
    json.dump(out, stdout)
    stdout.write("\n")
    return 0
