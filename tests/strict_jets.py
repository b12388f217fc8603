"""Run every registered feature set on jets that refuse to be multiplied together.

``a * b`` of two jets compiles and gives wrong derivatives (``legvs.core.jet.mul`` is the
product rule). Run with ``NUMBA_DISABLE_JIT=1``: the kernels are then plain Python, the
moment jets are :class:`StrictJet` arrays, and any elementwise product, quotient or power
of two jets raises. Prints ``ok <n>`` (evaluations done) or fails with a traceback.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys

import numpy as np

import legvs


class StrictJet(np.ndarray):
    """A jet (or table of jets) whose products with another jet are refused."""

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        jets = [x for x in inputs if isinstance(x, StrictJet) and x.ndim > 0]
        if ufunc in (np.multiply, np.divide, np.true_divide, np.power) and len(jets) > 1:
            raise TypeError(
                f"{ufunc.__name__} of two jets: use legvs.core.jet.mul / div (product rule)"
            )
        plain = [x.view(np.ndarray) if isinstance(x, StrictJet) else x for x in inputs]
        if "out" in kwargs:  # in-place updates (a *= c) write into the jet itself
            kwargs["out"] = tuple(
                x.view(np.ndarray) if isinstance(x, StrictJet) else x for x in kwargs["out"]
            )
        out = getattr(ufunc, method)(*plain, **kwargs)
        return out.view(StrictJet) if isinstance(out, np.ndarray) and out.ndim > 0 else out


def strict(fn):
    def wrapped(*args, **kwargs):
        return fn(*args, **kwargs).view(StrictJet)

    return wrapped


def patch_everywhere(module_name: str, name: str) -> None:
    """Replace ``module.name`` by its strict version in every legvs module that holds it."""
    original = getattr(importlib.import_module(module_name), name)
    for info in pkgutil.walk_packages(legvs.__path__, "legvs."):
        skip = ("legvs.__main__", "legvs.sim.mujoco", "legvs.sim.scene", "legvs.output.viewer")
        if info.name.startswith(skip):
            continue
        mod = importlib.import_module(info.name)
        if getattr(mod, name, None) is original:
            setattr(mod, name, strict(original))


def main() -> int:
    from legvs.features import make_feature_set
    from legvs.features.registry import FEATURE_SETS
    from legvs.targets import QUADRILATERAL, SQUARE, PointsTarget, RegionTarget

    for module, name in (
        ("legvs.features.moment_jet", "seed"),
        ("legvs.features.moment_jet", "moment_jet"),
        ("legvs.core.jet", "constant"),
    ):
        patch_everywhere(module, name)
    rng = np.random.default_rng(7)
    n = 0
    for set_name in FEATURE_SETS:
        for options in ({}, {"orientation": "theta4"}, {"invariants": "pxpy"}):
            try:
                fs = make_feature_set(set_name, options)
            except legvs.InputError:
                continue
            if fs.scene_only:  # numpy on a scene's frame: no jet kernel to check
                continue
            for cls in (PointsTarget, RegionTarget):
                for shape in (QUADRILATERAL, SQUARE):
                    target = cls(shape)
                    xy_star = (shape - shape.mean(0)) * 2.0
                    try:
                        bound = fs.bind(target.moments(xy_star, fs.moment_order()), 0.5)
                    except legvs.DegenerateError:
                        continue  # e.g. alpha of the square: undefined, not a jet misuse
                    for _ in range(3):
                        xy = xy_star * rng.uniform(0.8, 1.2) + rng.normal(0, 0.02, xy_star.shape)
                        plane = np.array([rng.normal(0, 0.3), rng.normal(0, 0.3), 2.0])
                        bound.evaluate(target.moments(xy, fs.moment_order()), plane)
                        n += 1
    print(f"ok {n}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
