"""legvs's compiler inlines as numba's does, without copying the inlined code: the same
results to the last bit, every inlinable call inlined, and no block left sharing itself."""

from __future__ import annotations

import copy

import numba
import numpy as np
from numba.core.compiler_machinery import AnalysisPass, register_pass

from legvs.core import inlining, jet
from legvs.core.kernel import inline_kernel


@inline_kernel
def _ratio_rule(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    # an inlined rule that inlines rules (and has branches and loops: several blocks)
    return jet.sqrt(jet.div(jet.mul(a, a), jet.offset(b, 2.0)))


def _formula(a: np.ndarray, b: np.ndarray, turns: int) -> np.ndarray:
    r = _ratio_rule(a, b)
    for _ in range(turns):
        r = jet.atan2(jet.lincomb(1.0, r, -0.5, b), jet.offset(_ratio_rule(r, a), 1.0))
    if r[0] > 0.3:
        r = jet.power(r, 1.5)
    return jet.scale(2.0, r)


@register_pass(mutates_CFG=False, analysis_only=True)
class _KeepBlocks(AnalysisPass):
    """Keeps the block objects (not copies) that the inliner left in the metadata."""

    _name = "legvs_test_keep_blocks"

    def __init__(self) -> None:
        AnalysisPass.__init__(self)

    def run_pass(self, state: object) -> bool:
        state.metadata["blocks"] = list(state.func_ir.blocks.values())
        return False


class _Keeping(inlining.Compiler):
    def define_pipelines(self):
        pms = super().define_pipelines()
        for pm in pms:
            pm.add_pass_after(_KeepBlocks, inlining.InlineFreshInlinables)
            pm.finalize()
        return pms


def test_the_same_machine_results_as_numbas_own_inliner():
    ours = numba.njit(pipeline_class=_Keeping)(_formula)
    numbas = numba.njit(_formula)
    rng = np.random.default_rng(3)
    for turns in (0, 1, 4):
        for _ in range(50):
            a, b = rng.normal(size=7), rng.normal(size=7)
            assert np.array_equal(ours(a, b, turns), numbas(a, b, turns), equal_nan=True)
    (sig,) = ours.signatures
    for disp in (ours, numbas):  # every rule written into the caller, none called
        calls = [line for line in disp.inspect_llvm(sig).splitlines() if " call " in line]
        assert calls and not [c for c in calls if "_ratio_rule" in c or "jet" in c]
    blocks = ours.overloads[sig].metadata["blocks"]
    assert len(blocks) > 10
    for block in blocks:  # the caller's blocks copy as blocks do again
        assert "__deepcopy__" not in vars(block)
        assert copy.deepcopy(block) is not block


def test_every_legvs_kernel_compiles_with_it():
    assert jet.mul._compiler.pipeline_class is inlining.Compiler
