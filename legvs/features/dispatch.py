"""A feature set's kernel called from compiled code, named rather than passed.

A compiled loop that evaluates whichever feature set it is given (the batched free-flying
loop, :mod:`legvs.loop.batched`) cannot take the set's kernel as an argument: numba types a
kernel argument by the kernel object's identity, so the loop's disk cache would miss in
every new process. It takes a :class:`KernelRef` instead, the kernel's ``module:name``, whose
numba type carries that name: :func:`call_kernel` compiles, for each name, a direct call of
that kernel and nothing else (the loop compiles only the kernel it runs), and the machine
code is cached under the name, stable from one process to the next.

The name of a kernel of this package stands for its source, which the kernel cache's digest
covers (:func:`legvs.core.kernel.cache_dir`); a kernel from another file (a set of your own)
is named with a digest of its file too, so an edit of that file compiles the loop afresh.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba.core import types
from numba.core.datamodel.models import OpaqueModel
from numba.extending import NativeValue, overload, register_model, typeof_impl, unbox

from legvs.core.jet import Workspace
from legvs.core.kernel import kernel
from legvs.errors import InputError

_PACKAGE = Path(__file__).resolve().parents[1]
#: Kernels named in this process (so a set of your own resolves without being importable).
_NAMED: dict[str, Callable[..., tuple[np.ndarray, bool]]] = {}


@dataclass(frozen=True)
class KernelRef:
    """A feature kernel by name: ``module:qualname`` (``@digest`` for a file outside legvs).

    Attributes:
        path: The name; :meth:`resolve` gives the kernel back.
    """

    path: str

    @staticmethod
    def of(fn: Callable[..., tuple[np.ndarray, bool]]) -> KernelRef:
        """The reference of the kernel ``fn`` (a :func:`legvs.core.kernel.kernel`)."""
        return _ref(fn)

    def resolve(self) -> Callable[..., tuple[np.ndarray, bool]]:
        """The kernel named (imported on first use)."""
        if self.path in _NAMED:
            return _NAMED[self.path]
        module, _, name = self.path.partition("@")[0].partition(":")
        try:
            obj = importlib.import_module(module)
            for part in name.split("."):
                obj = getattr(obj, part)
        except (ImportError, AttributeError) as exc:
            raise InputError(
                f"feature kernel: expected an importable kernel, got {self.path!r}"
            ) from exc
        return obj  # type: ignore[return-value]


@functools.cache
def _ref(fn: Callable[..., tuple[np.ndarray, bool]]) -> KernelRef:
    py = getattr(fn, "py_func", fn)
    path = f"{py.__module__}:{py.__qualname__}"
    file = Path(py.__code__.co_filename).resolve()
    if not file.is_relative_to(_PACKAGE):
        path += "@" + hashlib.sha256(file.read_bytes()).hexdigest()[:16]
    _NAMED[path] = fn
    return KernelRef(path)


class KernelRefType(types.Dummy):
    """numba's type of a :class:`KernelRef`: the name is the type (no run-time value)."""

    def __init__(self, path: str) -> None:
        self.path = path
        super().__init__(f"KernelRef({path})")


@typeof_impl.register(KernelRef)
def _typeof_ref(val: KernelRef, c: object) -> KernelRefType:
    return KernelRefType(val.path)


register_model(KernelRefType)(OpaqueModel)


@unbox(KernelRefType)
def _unbox_ref(typ: KernelRefType, obj: object, c: object) -> NativeValue:
    return NativeValue(c.context.get_dummy_value())  # type: ignore[attr-defined]


def call_kernel(
    ref: KernelRef,
    m: np.ndarray,
    dense: bool,
    plane: np.ndarray,
    a_star: float,
    z_star: float,
    params: tuple,
    ws: Workspace | None,
) -> tuple[np.ndarray, bool]:
    """``kernel(m, dense, plane, a_star, z_star, *params, ws)`` of the kernel ``ref`` names
    (:meth:`legvs.features.base.FeatureSet.compiled`); compiled, a direct call of it."""
    return ref.resolve()(m, dense, plane, a_star, z_star, *params, ws)


@overload(call_kernel, inline="always")  # no call of its own: the kernel's only
def _call_kernel(ref, m, dense, plane, a_star, z_star, params, ws):  # type: ignore[no-untyped-def]
    if not isinstance(ref, KernelRefType):
        return None
    fn = KernelRef(ref.path).resolve()

    def impl(ref, m, dense, plane, a_star, z_star, params, ws):  # type: ignore[no-untyped-def]
        return fn(m, dense, plane, a_star, z_star, *params, ws)

    return impl


@kernel
def set_features(
    m: np.ndarray,
    dense: bool,
    plane: np.ndarray,
    a_star: float,
    z_star: float,
    ref: KernelRef,
    params: tuple,
    ws: Workspace | None,
) -> tuple[np.ndarray, bool]:
    """Feature rows ``(k, 7)`` and whether all are finite, from the kernel ``ref`` names with
    its ``params`` and workspace ``ws`` (:meth:`legvs.features.base.FeatureSet.batch_args`):
    what a compiled loop calls, compiled with that kernel only."""
    return call_kernel(ref, m, dense, plane, a_star, z_star, params, ws)
