"""How legvs compiles its numeric kernels (the one place that says so).

The hot numeric code (moment sums, the moments' interaction matrices, the moment transforms
and every feature formula on jets) is plain Python written in the subset that numba
compiles: loops and small arrays, no Python objects. :func:`kernel` makes such a function a
:class:`TieredDispatcher`, which compiles it to machine code where compiling pays and caches
the result on disk, so a servo iteration of a long study costs microseconds instead of a
millisecond:

* a loop over data (points, pixels: ``@kernel(loop=True)``) compiles at its first call on
  a large input (more than :data:`SMALL_INPUT` array elements: a frame's pixels, a dense
  contour); on a small one (the four points of a dot target) it runs as Python until it has
  spent :data:`LOOP_SECONDS` (0.25) so in the process, about what compiling it costs, so a
  single run on a few points compiles nothing;
* the batched loop (``@kernel(eager=True)``) compiles at its first call;
* a feature formula runs as Python until it has spent ``LEGVS_JIT_AFTER`` seconds so in the
  process (:data:`HOT_SECONDS`, 10), then compiles: compiling one costs seconds to tens of
  seconds, running it as Python about a millisecond a call, so a single run of a few hundred
  iterations never pays that price, and a study pays at most about twice what the better
  choice would have cost;
* machine code already in the disk cache is always used, and a compiled caller (the batched
  loop) compiles what it calls.

The seconds are CPU seconds of the calling thread, so a machine busy with other work does
not spend a kernel's budget; ``LEGVS_JIT_METER=calls`` counts :data:`CALL_SECONDS` a call
instead, so that what compiles follows from the calls alone (the tests of this policy).
``LEGVS_JIT=eager`` compiles every kernel at its first call instead (the test suite and the
benchmarks do), ``LEGVS_JIT=python`` never from Python; :func:`set_jit` does the same from
code. ``legvs run``, ``compare``, ``sweep`` and ``basin`` say what they compiled and how
long it took (:func:`compiling`).

The cache lives in ``$XDG_CACHE_HOME/legvs/numba-<digest>`` (``~/.cache`` by default),
where the digest covers every *kernel module* of the package (a module that imports this
one: :func:`kernel_modules`): numba invalidates a cached kernel when its own file changes,
but not when a kernel it calls (in another file) does, so a cache keyed on all the kernel
modules together can never serve stale machine code. A kernel reads only its own module,
other kernel modules, ``numpy`` and ``math`` (``tests/core/test_kernel.py`` checks it), so
editing any other module (the command line, the scenario schema, the simulators) keeps
the compiled kernels. Setting
``NUMBA_CACHE_DIR`` overrides the location (and that protection). The location is given
to numba by a cache locator that serves the files of this package only (inserted in
numba's list of locators), so the cache of your own kernels is not moved and
``numba.config.CACHE_DIR`` is left as it was.

``NUMBA_DISABLE_JIT=1`` makes every kernel the plain Python function (no dispatcher at all),
e.g. to step through a feature formula with a debugger.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import math
import os
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TypeVar

import numba
import numpy as np
from numba.core import caching, event, types
from numba.core.compiler_lock import global_compiler_lock
from numba.core.dispatcher import OmittedArg
from numba.core.registry import CPUDispatcher

from legvs.core import inlining

F = TypeVar("F", bound=Callable[..., object])


def kernel_modules(root: Path | None = None) -> list[Path]:
    """The package's modules that define compiled kernels (those that import this module),
    this module, the compiler it gives them (:mod:`legvs.core.inlining`), and the
    package's exceptions (which kernels raise).

    Args:
        root: The package folder (default: legvs).
    """
    root = Path(__file__).resolve().parents[1] if root is None else root
    always = {
        Path(__file__).resolve(),
        Path(inlining.__file__).resolve(),
        (root / "errors.py").resolve(),
    }
    return [
        path
        for path in sorted(root.rglob("*.py"))
        if path.resolve() in always or _KERNEL_IMPORT in path.read_text(encoding="utf-8")
    ]


_KERNEL_IMPORT = "from legvs.core.kernel import"


def cache_dir(root: Path | None = None) -> Path:
    """Kernel cache folder for these exact kernel modules (see the module docstring).

    Args:
        root: The package folder whose kernel modules the digest covers (default: legvs).
    """
    root = Path(__file__).resolve().parents[1] if root is None else root
    digest = hashlib.sha256(numba.__version__.encode())
    for path in kernel_modules(root):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "legvs" / f"numba-{digest.hexdigest()[:16]}"


_PACKAGE = Path(__file__).resolve().parents[1]


class _PackageCacheLocator(caching.UserProvidedCacheLocator):
    """numba cache locator for the kernels of this package: :func:`cache_dir`."""

    def __init__(self, py_func: Callable[..., object], py_file: str) -> None:
        super().__init__(py_func, py_file)
        self._cache_path = os.path.join(
            str(_package_cache()), self.get_suitable_cache_subpath(py_file)
        )

    @classmethod
    def from_function(cls, py_func: Callable[..., object], py_file: str) -> object:
        if not Path(py_file).resolve().is_relative_to(_PACKAGE):
            return None  # not a legvs kernel: numba's own locators decide
        return super(caching.UserProvidedCacheLocator, cls).from_function(py_func, py_file)


@functools.lru_cache(maxsize=1)
def _package_cache() -> Path:
    return cache_dir()


# After numba's NUMBA_CACHE_DIR locator (which keeps priority), before the in-tree one.
_locators = caching.CacheImpl._locator_classes
if _PackageCacheLocator not in _locators:
    _locators.insert(1, _PackageCacheLocator)


#: How Python calls reach the kernels (``LEGVS_JIT``, or :func:`set_jit`): ``auto`` (the
#: default: :class:`TieredDispatcher`), ``eager`` (compile at the first call, whatever it
#: costs) or ``python`` (never compile from Python; compiled callers still compile).
JIT_MODES: tuple[str, ...] = ("auto", "eager", "python")

#: Seconds a formula kernel may spend running as Python, in one process, before it is
#: compiled (``LEGVS_JIT_AFTER``): about what compiling one costs, so that a workload pays
#: at most twice what the better of the two choices would have cost (the ski-rental rule).
HOT_SECONDS = 10.0

#: Seconds a loop over data (``@kernel(loop=True)``) may spend running as Python, in one
#: process, before it is compiled: about what compiling one costs.
LOOP_SECONDS = 0.25

#: Array elements (all array arguments together) above which a loop over data compiles at
#: its first call: as Python such a call alone would cost more than compiling it.
SMALL_INPUT = 1024

#: How the seconds a kernel spends as Python are counted (``LEGVS_JIT_METER``, or
#: :func:`set_jit`): ``cpu`` (the default: the calling thread's CPU time, so that a busy
#: machine, whose other processes take the cores, does not spend the budget) or ``calls``
#: (each call as Python counts :data:`CALL_SECONDS`: what compiles then follows from the
#: calls alone, the same on every machine under any load; the tests of the policy use it).
JIT_METERS: tuple[str, ...] = ("cpu", "calls")

#: Seconds one call as Python counts under the ``calls`` meter: about what a loop over four
#: points costs as Python, so that :data:`LOOP_SECONDS` is 2,500 calls and
#: :data:`HOT_SECONDS` 100,000.
CALL_SECONDS = 1e-4


def _env_jit() -> tuple[str, float, str]:
    mode = os.environ.get("LEGVS_JIT") or "auto"
    try:
        after = float(os.environ.get("LEGVS_JIT_AFTER") or HOT_SECONDS)
    except ValueError:
        after = HOT_SECONDS
    meter = os.environ.get("LEGVS_JIT_METER") or "cpu"
    return (
        (mode if mode in JIT_MODES else "auto"),
        max(0.0, after) if math.isfinite(after) else HOT_SECONDS,
        meter if meter in JIT_METERS else "cpu",
    )


_JIT: list = list(_env_jit())


def set_jit(
    mode: str, after: float | None = None, meter: str | None = None
) -> tuple[str, float, str]:
    """Set how Python calls reach the kernels (see :data:`JIT_MODES`); returns the previous
    ``(mode, after, meter)``.

    Args:
        mode: ``auto`` | ``eager`` | ``python``.
        after: :data:`HOT_SECONDS` for ``auto`` (default: unchanged).
        meter: How the time as Python is counted, one of :data:`JIT_METERS` (default:
            unchanged).
    """
    if mode not in JIT_MODES:
        raise ValueError(f"jit mode: expected one of {JIT_MODES}, got {mode!r}")
    if meter is not None and meter not in JIT_METERS:
        raise ValueError(f"jit meter: expected one of {JIT_METERS}, got {meter!r}")
    previous = (str(_JIT[0]), float(_JIT[1]), str(_JIT[2]))
    _JIT[0] = mode
    if after is not None:
        _JIT[1] = max(0.0, float(after))
    if meter is not None:
        _JIT[2] = meter
    return previous


class _Interpreting(threading.local):
    depth = 0


_interpreting = _Interpreting()


class TieredDispatcher(CPUDispatcher):
    """A numba dispatcher that compiles a kernel where compiling pays.

    Compiling the feature formulas costs seconds to tens of seconds (they chain dozens of
    jet rules), running one as Python about a millisecond: a single servo run of a few
    hundred iterations is over before compiling would have paid. So a call from Python
    runs the kernel's machine code when it is at hand (compiled in this process, or in the
    disk cache for these argument types) and otherwise runs the kernel as the Python
    function it is, until it has spent ``after`` seconds so (:data:`HOT_SECONDS`, counted
    by the meter of :data:`JIT_METERS`: CPU time, or calls); the next call compiles it. A
    call from compiled code always compiles the callee (numba's rule).
    A *loop* kernel (over points or pixels: compiled in a fraction of a second, slow as
    Python on many elements) compiles at its first call on more than :data:`SMALL_INPUT`
    array elements, and otherwise after :data:`LOOP_SECONDS` as Python; an *eager* one
    (the batched loop) compiles at its first call. Kernels called by a kernel running as
    Python run as Python too (but for a loop on a large input). Both forms compute the
    same thing (``tests/core/test_kernel.py`` compares them).
    """

    _legvs_eager = False
    _legvs_loop = False
    _legvs_spent = 0.0
    _legvs_calls = 0

    def _compile_for_args(self, *args: object, **kws: object) -> object:
        mode, after = _JIT[0], _JIT[1]
        if self._legvs_eager or mode == "eager":
            return super()._compile_for_args(*args, **kws)
        if self._legvs_loop and mode == "auto" and _elements(args) > SMALL_INPUT:
            return super()._compile_for_args(*args, **kws)
        if _interpreting.depth:
            return self._legvs_nested
        argtypes = tuple(
            types.Omitted(a.value) if isinstance(a, OmittedArg) else self.typeof_pyval(a)
            for a in args
        )
        missing = self.__dict__.setdefault("_legvs_missing", set())
        if argtypes not in missing:
            entry = self._legvs_load(argtypes)
            if entry is not None:
                return entry
            missing.add(argtypes)
        budget = min(after, LOOP_SECONDS) if self._legvs_loop else after
        if mode == "auto" and self._legvs_spent >= budget * (1 - 1e-9):  # sums of CALL_SECONDS
            return super()._compile_for_args(*args, **kws)
        return self._legvs_python

    def _legvs_load(self, argtypes: tuple[object, ...]) -> object | None:
        """The machine code for ``argtypes`` from the disk cache, or None (nothing compiled)."""
        self._compilation_chain_init_hook()
        with global_compiler_lock:
            existing = self.overloads.get(argtypes)
            if existing is not None:
                return existing.entry_point
            cres = self._cache.load_overload(argtypes, self.targetctx)
            if cres is None:
                return None
            self._cache_hits[argtypes] += 1
            self.targetctx.insert_user_function(cres.entry_point, cres.fndesc, [cres.library])
            self.add_overload(cres)
            return cres.entry_point

    def _legvs_python(self, *args: object) -> object:
        if _JIT[2] == "calls":
            try:
                return self._legvs_nested(*args)
            finally:
                self._legvs_calls += 1
                self._legvs_spent = self._legvs_calls * CALL_SECONDS
        t0 = time.thread_time()  # CPU time: the other processes of a busy machine do not count
        try:
            return self._legvs_nested(*args)
        finally:
            self._legvs_spent += time.thread_time() - t0

    def _legvs_nested(self, *args: object) -> object:
        _interpreting.depth += 1
        try:
            return self.py_func(*(a.value if isinstance(a, OmittedArg) else a for a in args))
        finally:
            _interpreting.depth -= 1


def _elements(args: tuple[object, ...]) -> int:
    return sum(a.size for a in args if isinstance(a, np.ndarray))


def _dispatcher(fn: F, eager: bool, inline: str, loop: bool = False) -> F:
    if numba.config.DISABLE_JIT:
        return fn
    disp = TieredDispatcher(
        py_func=fn,
        locals={},
        pipeline_class=inlining.Compiler,  # numba's, without its copies of inlined code
        targetoptions={
            "nopython": True,
            "boundscheck": None,
            "error_model": "numpy",
            "inline": inline,
        },
    )
    disp._legvs_eager = eager
    disp._legvs_loop = loop
    disp.enable_caching()
    return disp  # type: ignore[return-value]


def kernel(fn: F | None = None, *, eager: bool = False, loop: bool = False) -> F:
    """Compile ``fn`` with numba (nopython mode, on-disk cache) where compiling pays.

    ``error_model="numpy"``: a division by zero gives ``inf``/``nan`` as in numpy instead of
    raising, so degenerate moments surface as non-finite features, reported by the caller.
    ``loop=True`` for a loop over data (points, pixels): compiled at its first call on a
    large input, after :data:`LOOP_SECONDS` as Python on small ones; ``eager=True``:
    compiled at its first call even from Python (see :class:`TieredDispatcher`).
    """
    if fn is None:
        return functools.partial(kernel, eager=eager, loop=loop)  # type: ignore[return-value]
    return _dispatcher(fn, eager, "never", loop)


def inline_kernel(fn: F) -> F:
    """:func:`kernel`, and written into each compiled caller instead of called.

    For the small rules that the feature formulas chain by the dozen (the jet rules of
    :mod:`legvs.core.jet`): a call between two compiled kernels costs about 30 ns (the
    arguments, the status check, the reference counts of the arrays passed and returned),
    more than the few flops of such a rule; inlined (numba's ``inline="always"``), the
    caller's reference counting and its optimizer see through it. Called from Python it
    is an ordinary kernel. Inline small rules only: a kernel that chains many of them is
    better called (``legendre_core``: compiled once for every set that uses it).
    """
    return _dispatcher(fn, False, "always")


@dataclass
class CompileLog:
    """What was compiled while :func:`compiling` was active.

    Attributes:
        kernels: Names of the kernels compiled (each specialization counted once), callees
            included.
        outer: Names of the kernels whose compilation was asked for from Python (each
            compiles its callees with it), in order.
        seconds: Wall-clock time spent compiling [s] (nested compilations counted once).
    """

    kernels: list[str] = field(default_factory=list)
    outer: list[str] = field(default_factory=list)
    seconds: float = 0.0


class _CompileListener(event.Listener):
    def __init__(self, log: CompileLog, announce: Callable[[str], None] | None) -> None:
        self.log, self._depth, self._t0, self._announce = log, 0, 0.0, announce

    def on_start(self, ev: event.Event) -> None:
        name = getattr(ev.data.get("dispatcher"), "__name__", None) if ev.data else None
        if self._depth == 0:
            self._t0 = event.timer()
            if name:
                if self._announce is not None and not self.log.outer:
                    self._announce(name)
                self.log.outer.append(name)
        self._depth += 1
        if name:
            self.log.kernels.append(name)

    def on_end(self, ev: event.Event) -> None:
        self._depth -= 1
        if self._depth == 0:
            self.log.seconds += event.timer() - self._t0


@contextlib.contextmanager
def compiling(announce: Callable[[str], None] | None = None) -> Iterator[CompileLog]:
    """Record the kernels compiled in the block and the time it took (numba's compile
    events): what a command can report instead of a guess.

    Args:
        announce: Called with the kernel's name when the block's first compilation starts.
    """
    log = CompileLog()
    with event.install_listener("numba:compile", _CompileListener(log, announce)):
        yield log
