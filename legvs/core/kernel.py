"""How legvs compiles its numeric kernels (the one place that says so).

The hot numeric code (moment sums, the moments' interaction matrices, the moment transforms
and every feature formula on jets) is plain Python written in the subset that numba
compiles: loops and small arrays, no Python objects. :func:`kernel` compiles it to machine
code on first use (about 15 s for the whole package) and caches the result on disk, so a
servo iteration costs microseconds instead of hundreds of small numpy calls.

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

``NUMBA_DISABLE_JIT=1`` runs the same functions as ordinary Python, e.g. to step through a
feature formula with a debugger (slowly).
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TypeVar

import numba
from numba.core import caching, event

F = TypeVar("F", bound=Callable[..., object])


def kernel_modules(root: Path | None = None) -> list[Path]:
    """The package's modules that define compiled kernels (those that import this module),
    this module, and the package's exceptions (which kernels raise).

    Args:
        root: The package folder (default: legvs).
    """
    root = Path(__file__).resolve().parents[1] if root is None else root
    always = {Path(__file__).resolve(), (root / "errors.py").resolve()}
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


def kernel(fn: F) -> F:
    """Compile ``fn`` with numba (nopython mode, on-disk cache).

    ``error_model="numpy"``: a division by zero gives ``inf``/``nan`` as in numpy instead of
    raising, so degenerate moments surface as non-finite features, reported by the caller.
    """
    return numba.njit(cache=True, error_model="numpy")(fn)  # type: ignore[return-value]


def inline_kernel(fn: F) -> F:
    """:func:`kernel`, and written into each compiled caller instead of called.

    For the small rules that the feature formulas chain by the dozen (the jet rules of
    :mod:`legvs.core.jet`): a call between two compiled kernels costs about 30 ns (the
    arguments, the status check, the reference counts of the arrays passed and returned),
    more than the few flops of such a rule; inlined (numba's ``inline="always"``), the
    caller's reference counting and its optimizer see through it. Called from Python it
    is an ordinary kernel.
    """
    return numba.njit(cache=True, error_model="numpy", inline="always")(fn)  # type: ignore[return-value]


@dataclass
class CompileLog:
    """What was compiled while :func:`compiling` was active.

    Attributes:
        kernels: Names of the kernels compiled (each specialization counted once).
        seconds: Wall-clock time spent compiling [s] (nested compilations counted once).
    """

    kernels: list[str] = field(default_factory=list)
    seconds: float = 0.0


class _CompileListener(event.Listener):
    def __init__(self, log: CompileLog) -> None:
        self.log, self._depth, self._t0 = log, 0, 0.0

    def on_start(self, ev: event.Event) -> None:
        if self._depth == 0:
            self._t0 = event.timer()
        self._depth += 1
        name = getattr(ev.data.get("dispatcher"), "__name__", None) if ev.data else None
        if name:
            self.log.kernels.append(name)

    def on_end(self, ev: event.Event) -> None:
        self._depth -= 1
        if self._depth == 0:
            self.log.seconds += event.timer() - self._t0


@contextlib.contextmanager
def compiling() -> Iterator[CompileLog]:
    """Record the kernels compiled in the block and the time it took (numba's compile
    events): what a first run can report instead of a guess."""
    log = CompileLog()
    with event.install_listener("numba:compile", _CompileListener(log)):
        yield log
