"""numba's ``inline="always"`` without its redundant copies of the inlined code.

The feature formulas chain dozens of small jet rules that numba writes into each caller
(:func:`legvs.core.kernel.inline_kernel`). At every call site numba's inliner builds the
callee's IR afresh (it runs the callee's untyped passes), then deep-copies that IR twice
before it splices it in: once to mutate it and once to keep an unmutated copy, which the
untyped inliner throws away. Each block is copied with its own memo, so every block
drags a copy of the whole function scope (every variable of the callee and of everything
already inlined into it) with it: the cost grows with blocks x variables at every site, a
large share of a feature set's compile (numba-cuda removes the same two copies).

The IR built for one call site belongs to that call site alone, so nothing needs a copy:
:class:`Compiler` is numba's compiler with its ``InlineInlinables`` pass replaced by
:class:`InlineFreshInlinables`, whose inliner hands numba the freshly built IR's own
blocks where it asks for copies. Everything else (which calls are inlined, how, the IR
that comes out) is numba's: the machine code is the same (``tests/core/test_inlining.py``
compares a kernel compiled both ways to the last bit). Only legvs's kernels use it (the
dispatchers of :mod:`legvs.core.kernel`); numba's own pipeline is left as it is.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator

from numba.core import compiler, inline_closurecall
from numba.core.compiler_machinery import PassManager, register_pass
from numba.core.untyped_passes import InlineInlinables


def _same_block(block: object) -> Callable[[dict[int, object]], object]:
    # copy.deepcopy looks ``__deepcopy__`` up on the instance: this one returns the block
    return lambda memo: block


class _FreshIRInliner(inline_closurecall.InlineWorker):
    """numba's inliner, told that the callee IR it builds per call site is its own."""

    def __init__(self, *args: object, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)
        # the callee's own inlinable calls are inlined the same way
        self._compiler_pipeline = untyped_pipeline

    def inline_function(
        self,
        caller_ir: object,
        block: object,
        i: int,
        function: Callable[..., object],
        arg_typs: object = None,
    ) -> tuple[object, ...]:
        callee_ir = self.run_untyped_passes(function)  # built for this call site only
        blocks = list(callee_ir.blocks.values())
        for b in blocks:
            b.__deepcopy__ = _same_block(b)
        try:
            return self.inline_ir(
                caller_ir, block, i, callee_ir, function.__code__.co_freevars, arg_typs=arg_typs
            )
        finally:
            # the blocks now live in the caller, whose later copies must be real ones
            for b in blocks:
                b.__dict__.pop("__deepcopy__", None)


@contextlib.contextmanager
def _fresh_ir_inliner() -> Iterator[None]:
    # numba's pass builds its inliner from this module attribute at each run; passes run
    # under numba's global compiler lock, so no other compilation sees the swap
    default = inline_closurecall.InlineWorker
    inline_closurecall.InlineWorker = _FreshIRInliner
    try:
        yield
    finally:
        inline_closurecall.InlineWorker = default


@register_pass(mutates_CFG=True, analysis_only=False)
class InlineFreshInlinables(InlineInlinables):
    """numba's ``InlineInlinables`` pass with :class:`_FreshIRInliner` (no IR copies)."""

    _name = "legvs_inline_fresh_inlinables"

    def run_pass(self, state: object) -> bool:
        with _fresh_ir_inliner():
            return super().run_pass(state)


def _replace_inliner(pm: PassManager) -> PassManager:
    pm.passes = [
        (InlineFreshInlinables, text) if pss is InlineInlinables else (pss, text)
        for pss, text in pm.passes
    ]
    pm.finalize()
    return pm


def untyped_pipeline(state: object, name: str = "untyped") -> PassManager:
    """numba's untyped pipeline with :class:`InlineFreshInlinables` (for inlined callees)."""
    return _replace_inliner(compiler.DefaultPassBuilder.define_untyped_pipeline(state, name))


class Compiler(compiler.Compiler):
    """numba's default compiler with :class:`InlineFreshInlinables` in its nopython
    pipeline (the ``pipeline_class`` of legvs's dispatchers)."""

    def define_pipelines(self) -> list[PassManager]:
        return [_replace_inliner(pm) for pm in super().define_pipelines()]
