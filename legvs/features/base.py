"""The feature-set contract: moments (+ plane) -> value ``s``, interaction matrix ``L_s``.

A feature set is a frozen dataclass of options. :meth:`FeatureSet.bind` fixes what depends
on the desired image (the desired area ``a*`` and depth ``Z*`` of ``a_n``, and any choice
resolved automatically from the desired moments) and returns a bound copy;
:meth:`FeatureSet.evaluate` then maps a moment table and the plane ``(A, B, C)`` to a
:class:`FeatureValue`. Every ``L_s`` is obtained by the chain rule through
:mod:`legvs.core.jet`, never from a hand-copied closed form.

A moment set is declarative: its names (:meth:`FeatureSet.names`), which are angles
(:meth:`FeatureSet.angles`), the moment order it reads, one compiled kernel
(:attr:`FeatureSet.kernel`) and that kernel's parameters (:meth:`FeatureSet.params`). Every
kernel has the one signature ``kernel(m, dense, plane, a_star, z_star, *params, ws) ->
(rows, finite)``; the base class casts the parameters to the kernel's annotated types (an
``int`` where a ``float`` is annotated would compile another overload), evaluates it, and
gives it to the batched free-flying loop by name (:meth:`FeatureSet.batch_args`,
:mod:`legvs.features.dispatch`). A set on a scene's frame and camera rather than on a moment
table is a :class:`FrameFeatureSet`.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
import numpy.typing as npt

from legvs.core.jet import Workspace, atan2, div, lincomb, mul, new_jet, new_rows, rdiv, scale, sqrt
from legvs.core.kernel import inline_kernel, kernel
from legvs.errors import DegenerateError, InputError
from legvs.features.moment_jet import moment_jet, seed, seed_plane
from legvs.moments.geometric import Moments
from legvs.moments.transforms import about

if TYPE_CHECKING:
    from legvs.features.dispatch import KernelRef
    from legvs.moments.photometric import PhotometricMoments

#: A feature kernel: ``kernel(m, dense, plane, a_star, z_star, *params, ws) -> (rows, finite)``.
Kernel = Callable[..., tuple[np.ndarray, bool]]


@dataclass(frozen=True)
class FeatureValue:
    """Features and their interaction matrix at one configuration.

    Attributes:
        names: ASCII names of the features (``xn``, ``an``, ``beta``, ...).
        s: ``(k,)`` feature values.
        L: ``(k, 6)`` interaction matrix, ``ds/dt = L v``.
        angles: ``(k,)`` booleans, True for angular features (errors are wrapped).
    """

    names: tuple[str, ...]
    s: np.ndarray
    L: np.ndarray
    angles: tuple[bool, ...]

    def error(self, s_star: npt.ArrayLike) -> np.ndarray:
        """``s - s*``, angular components wrapped to ``(-pi, pi]``."""
        e = self.s - np.asarray(s_star, dtype=float)
        for i, is_angle in enumerate(self.angles):
            if is_angle:
                e[i] = wrap_angle(float(e[i]))
        return e


def wrap_angle(a: npt.ArrayLike) -> np.ndarray | float:
    """Wrap angles [rad] to ``(-pi, pi]`` (a float for a float, else an array)."""
    if not isinstance(a, float):
        a = np.asarray(a, dtype=float)
    return -((-a + math.pi) % math.tau - math.pi)


def bound_state(default: object = None) -> Any:
    """A field that :meth:`FeatureSet.bind` fills in (not a user option)."""
    return dataclasses.field(default=default, metadata={"bound": True})


def is_option(f: dataclasses.Field) -> bool:
    """True for a user option of a feature set, False for state set by ``bind``."""
    return not f.metadata.get("bound", False)


@dataclass(frozen=True)
class FeatureSet(ABC):
    """Base class of feature sets. Subclasses are frozen dataclasses of their options.

    A moment set declares :attr:`kernel` and :meth:`params` (module docstring); the base
    class provides its evaluation, its binding and its batched form.

    Attributes:
        z_star: Desired depth ``Z*`` [m] used by ``a_n`` (set by :meth:`bind`).
        a_star: Desired "area" ``a*`` (set by :meth:`bind`); ``m00`` for regions and
            ``mu20 + mu02`` for point sets.
    """

    name: ClassVar[str]
    #: True for a set that reads a scene's frame or weighted moments (target kind ``scene``)
    #: rather than any moment table.
    scene_only: ClassVar[bool] = False
    #: The set's compiled kernel (:mod:`legvs.core.kernel`): ``kernel(m, dense, plane, a_star,
    #: z_star, *params, ws) -> (rows, finite)`` with ``m`` the ``(n + 1, n + 1)`` raw moment
    #: table of order :meth:`moment_order`, ``dense`` True for region moments, ``plane``
    #: ``(A, B, C)`` [1/m] (:func:`~legvs.features.moment_jet.seed_plane`), the bound ``a*``,
    #: ``Z*``, the values of :meth:`params` and the :meth:`workspace` (or None); it returns
    #: the feature jets ``(k, 7)`` and whether all are finite (:func:`finite_rows`), in one
    #: compiled call.
    kernel: ClassVar[Kernel | None] = None
    #: False for a set the batched free-flying loop cannot run: it then says so, and its
    #: runs go through the single-run loop (:func:`legvs.loop.batched.pack`).
    batched: ClassVar[bool] = True
    z_star: float | None = bound_state()
    a_star: float | None = bound_state()

    def __init_subclass__(cls, **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        fn = cls.__dict__.get("kernel")
        if fn is not None and not isinstance(fn, staticmethod):
            cls.kernel = staticmethod(fn)  # a kernel, not a method (numba's are descriptors)

    @abstractmethod
    def names(self) -> tuple[str, ...]:
        """Feature names, in the order of ``s``."""

    @abstractmethod
    def moment_order(self) -> int:
        """Order of the raw moment table :meth:`evaluate` needs (one more than the features)."""

    def params(self) -> tuple[object, ...]:
        """The trailing parameters of :attr:`kernel` (default: none), cast by :meth:`compiled`."""
        return ()

    def workspace(self) -> Workspace | None:
        """The :func:`~legvs.core.jet.workspace` :attr:`kernel` takes its temporaries and its
        rows from (default None: new arrays). One per thread: a kernel running as Python can
        be interrupted by another thread's evaluation."""
        return None

    def compiled(self) -> tuple[Kernel, tuple[object, ...]]:
        """:attr:`kernel` and :meth:`params` cast to the types the kernel annotates
        (``float``, ``int``, ``bool``, ``str``): ``kernel(m, dense, plane, a_star, z_star,
        *args, ws)``."""
        fn = self.kernel
        if fn is None:
            raise InputError(f"feature set {self.name!r}: expected a set with a compiled kernel")
        return fn, self._kernel_args

    @functools.cached_property
    def _kernel_args(self) -> tuple[object, ...]:
        """:meth:`params` cast as :meth:`compiled` says, once per (immutable) instance."""
        casts = _casts(self.kernel)  # type: ignore[arg-type]
        params = self.params()
        if len(params) != len(casts):
            raise InputError(
                f"feature set {self.name!r}: expected {len(casts)} kernel parameters, "
                f"got {len(params)}"
            )
        return tuple(c(v) for c, v in zip(casts, params, strict=True))

    def batch_args(self) -> tuple[KernelRef, tuple[object, ...], Workspace | None]:
        """What a compiled loop evaluates this bound set with
        (:func:`legvs.features.dispatch.set_features`): the kernel's reference, its
        parameters and the workspace."""
        from legvs.features.dispatch import KernelRef

        fn, args = self.compiled()
        return KernelRef.of(fn), args, self.workspace()

    def _features(
        self, m: np.ndarray, dense: bool, plane: np.ndarray, a_star: float, z_star: float
    ) -> tuple[np.ndarray, bool]:
        """Feature jets ``(k, 7)`` and whether all are finite: one call of :attr:`kernel`
        (the rows copied out of the workspace, which the next call reuses)."""
        fn, args = self.compiled()
        ws = self.workspace()
        out, finite = fn(m, dense, plane, a_star, z_star, *args, ws)
        return (out if ws is None else out.copy()), finite

    def _resolve(self, mj: np.ndarray, dense: bool) -> FeatureSet:
        """Resolve automatic options from the desired moment jet (default: nothing to do).

        Args:
            mj: :func:`~legvs.features.moment_jet.moment_jet` of the desired moments (the
                derivative part unused).
            dense: True for region moments.
        """
        return self

    def angles(self) -> tuple[bool, ...]:
        """Which features are angles (default: the last one)."""
        k = len(self.names())
        return tuple(i == k - 1 for i in range(k))

    def options(self) -> dict[str, object]:
        """The set's user options as a plain dict (without what :meth:`bind` fills in)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if is_option(f)}

    def bind(self, desired: Moments, z_star: float) -> FeatureSet:
        """Fix ``a*``, ``Z*`` and automatic options from the desired moments.

        Args:
            desired: Moment table at the desired pose.
            z_star: Desired depth of the target [m] (``C* = 1/Z*`` at a parallel pose).
        """
        if not (isinstance(z_star, int | float) and z_star > 0 and math.isfinite(z_star)):
            raise InputError(f"z_star: expected a positive depth in metres, got {z_star!r}")
        bound = dataclasses.replace(self, z_star=float(z_star), a_star=1.0)
        mj = moment_jet(desired, (0.0, 0.0, 1.0))  # built once for the options and a*
        resolved = bound._resolve(mj, desired.dense)
        a = float(area(mj, centred(mj), desired.dense)[0])
        return dataclasses.replace(resolved, a_star=a)

    def evaluate(self, moments: Moments, plane: npt.ArrayLike) -> FeatureValue:
        """Features and interaction matrix of a moment table.

        Args:
            moments: Moment table of order :meth:`moment_order` or more.
            plane: ``(A, B, C)`` of the target plane in the camera frame [1/m].
        """
        if self.z_star is None or self.a_star is None:
            raise InputError(f"feature set {self.name!r}: call bind(desired, z_star) first")
        if moments.order < self.moment_order():
            raise InputError(
                f"feature set {self.name!r}: expected moments of order >= "
                f"{self.moment_order()}, got order {moments.order}"
            )
        n1 = self.moment_order() + 1
        m = np.ascontiguousarray(moments.m[:n1, :n1], dtype=float)
        abc = seed_plane(moments, plane, n1)  # (A, B, C) [+ the moments' own L_m]
        out, finite = self._features(m, moments.dense, abc, self.a_star, self.z_star)
        if not finite:
            bad = [
                n for n, row in zip(self.names(), out, strict=True) if not np.isfinite(row).all()
            ]
            raise DegenerateError(
                f"feature set {self.name!r}: features {bad} are undefined at this "
                "configuration (degenerate moments)"
            )
        names, angles = self._layout
        return FeatureValue(names, out[:, 0].copy(), out[:, 1:].copy(), angles)

    @functools.cached_property
    def _layout(self) -> tuple[tuple[str, ...], tuple[bool, ...]]:
        """``(names(), angles())``, computed once per (immutable) instance."""
        return self.names(), self.angles()


_CASTS: dict[str, Callable[[Any], object]] = {"float": float, "int": int, "bool": bool, "str": str}


@functools.cache
def _casts(fn: Kernel) -> tuple[Callable[[Any], object], ...]:
    """How to cast each trailing parameter of the kernel ``fn`` (those between ``z_star``
    and ``ws``), from its annotations."""
    py = getattr(fn, "py_func", fn)
    code = py.__code__
    names = code.co_varnames[5 : code.co_argcount - 1]
    notes = py.__annotations__
    kinds = (getattr(notes.get(n), "__name__", str(notes.get(n))) for n in names)
    return tuple(_CASTS.get(kind, _same) for kind in kinds)


def _same(v: object) -> object:
    return v


@dataclass(frozen=True)
class FrameFeatureSet(FeatureSet):
    """A set computed from a scene's view, the frame and its camera (with the weighted
    moments the scene measured from it), rather than from a moment table.

    Subclasses implement :meth:`bind_view` and :meth:`evaluate_view`; the base class hands
    them the view of a scene's measurement (:class:`~legvs.moments.photometric
    .PhotometricMoments`: ``frame``, ``intrinsics``, ``weight`` and the moments) and refuses
    other moments. The batched loop projects points, not frames: such a set does not batch.
    """

    scene_only: ClassVar[bool] = True
    batched: ClassVar[bool] = False

    @abstractmethod
    def bind_view(self, view: PhotometricMoments, z_star: float) -> FeatureSet:
        """The set bound at the desired view (``z_star``: its depth [m])."""

    @abstractmethod
    def evaluate_view(self, view: PhotometricMoments, plane: npt.ArrayLike) -> FeatureValue:
        """Features and interaction matrix of a view, the target plane ``(A, B, C)`` [1/m]."""

    def bind(self, desired: Moments, z_star: float) -> FeatureSet:
        """:meth:`bind_view` of a scene's measurement (else ``InputError``)."""
        from legvs.moments.photometric import scene_moments

        return self.bind_view(scene_moments(desired, self.name), z_star)

    def evaluate(self, moments: Moments, plane: npt.ArrayLike) -> FeatureValue:
        """:meth:`evaluate_view` of a scene's measurement (else ``InputError``)."""
        from legvs.moments.photometric import scene_moments

        return self.evaluate_view(scene_moments(moments, self.name), plane)


# -- building blocks shared by all sets (compiled kernels on jets) ---------------------------


@inline_kernel
def finite_rows(out: np.ndarray) -> tuple[np.ndarray, bool]:
    """``(out, True)`` when every value and derivative is finite, else ``(out, False)``."""
    for v in out.ravel():
        if not math.isfinite(v):
            return out, False
    return out, True


@inline_kernel
def six_rows(
    ws: Workspace | None,
    f0: np.ndarray,
    f1: np.ndarray,
    f2: np.ndarray,
    f3: np.ndarray,
    f4: np.ndarray,
    f5: np.ndarray,
) -> tuple[np.ndarray, bool]:
    """:func:`finite_rows` of the six feature jets stacked ``(6, k)`` (into ``ws``'s rows)."""
    out = new_rows(ws, 6, f0)
    out[0], out[1], out[2], out[3], out[4], out[5] = f0, f1, f2, f3, f4, f5
    return finite_rows(out)


@inline_kernel
def area(mj: np.ndarray, mu: np.ndarray, dense: bool, ws: Workspace | None = None) -> np.ndarray:
    """The "area" ``a``: ``m00`` for regions, ``mu20 + mu02`` (centred ``mu``) for point sets."""
    out = new_jet(ws, mu[0, 0])
    if dense:
        out[:] = mj[0, 0]
        return out
    return lincomb(1.0, mu[2, 0], 1.0, mu[0, 2], out)


@inline_kernel
def centroid(mj: np.ndarray, ws: Workspace | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Centre of gravity ``(xg, yg) = (m10 / m00, m01 / m00)``."""
    m00 = mj[0, 0]
    return div(mj[1, 0], m00, new_jet(ws, m00)), div(mj[0, 1], m00, new_jet(ws, m00))


@kernel
def centred(mj: np.ndarray) -> np.ndarray:
    """Centred moments ``mu_pq`` (about the centroid)."""
    xg, yg = centroid(mj)
    return about(mj, xg, yg)


@inline_kernel
def normalized_position(
    xg: np.ndarray,
    yg: np.ndarray,
    a: np.ndarray,
    a_star: float,
    z_star: float,
    ws: Workspace | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(xn, yn, an)`` of Tahri & Chaumette 2005: ``an = Z* sqrt(a*/a)``, ``xn = an xg``.

    At a parallel pose ``an`` equals the depth ``Z``, so these three features behave like a 3-D
    point and control the translations. ``(xg, yg)``: :func:`centroid`; ``a``: :func:`area`.
    """
    an = rdiv(a_star, a, new_jet(ws, a))
    sqrt(an, an)  # in place, as below: one array for Z* sqrt(a*/a)
    an *= z_star
    return mul(an, xg, new_jet(ws, a)), mul(an, yg, new_jet(ws, a)), an


@inline_kernel
def position_features(
    m: np.ndarray,
    dense: bool,
    plane: np.ndarray,
    a_star: float,
    z_star: float,
    order: int = -1,
    ws: Workspace | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """How every set's kernel starts: ``(mj, mu, xn, yn, an)``.

    ``mj``: the moment jet of order ``order`` (the highest the set's formulas read, ``>= 2``,
    below the raw table's; by default one below it) seeded from the raw table and the plane
    (:func:`~legvs.features.moment_jet.seed`); ``mu``: the centred moments; ``xn, yn, an``:
    :func:`normalized_position`, the three features all sets share. ``ws``: an optional
    :func:`~legvs.core.jet.workspace` every temporary is taken from.
    """
    mj = seed(m, dense, plane, order, ws)
    xg, yg = centroid(mj, ws)
    mu = about(mj, xg, yg, ws)  # centred(mj), keeping the centroid for xn, yn
    a = area(mj, mu, dense, ws)
    xn, yn, an = normalized_position(xg, yg, a, a_star, z_star, ws)
    return mj, mu, xn, yn, an


@inline_kernel
def relative_angle(
    y: np.ndarray, x: np.ndarray, ref: float, fold: int, ws: Workspace | None = None
) -> np.ndarray:
    """``atan2(y, x) / fold`` taken on the branch centred on ``ref`` [rad].

    Rotating ``(x, y)`` by ``-fold * ref`` first puts the atan2 cut half a period away from the
    reference, so the feature is continuous around the goal.
    """
    c, s = np.cos(fold * ref), np.sin(fold * ref)
    out = lincomb(c, y, -s, x, new_jet(ws, y))
    atan2(out, lincomb(c, x, s, y, new_jet(ws, y)), out)  # in place (fewer temporary jets)
    out /= fold  # offset(out / fold, ref)
    out[0] += ref
    return out


@inline_kernel
def orientation_alpha(mu: np.ndarray, ref: float = 0.0, ws: Workspace | None = None) -> np.ndarray:
    """``alpha = 1/2 atan2(2 mu11, mu20 - mu02)``: principal-axis angle [rad] (eq. 2).

    Taken on the branch centred on ``ref`` (:func:`relative_angle`); ``mu``: centred moments.
    """
    y = scale(2.0, mu[1, 1], new_jet(ws, mu[1, 1]))
    x = lincomb(1.0, mu[2, 0], -1.0, mu[0, 2], new_jet(ws, mu[2, 0]))
    return relative_angle(y, x, ref, 2, ws)


@kernel
def anisotropy(mu: np.ndarray) -> float:
    """Relative anisotropy ``|mu20 - mu02 + 2i mu11| / (mu20 + mu02)`` of the second-order
    tensor (values of the centred moments): 0 when ``alpha`` is undefined (square, disc)."""
    v20, v02, v11 = mu[2, 0, 0], mu[0, 2, 0], mu[1, 1, 0]
    return math.hypot(v20 - v02, 2.0 * v11) / abs(v20 + v02)
