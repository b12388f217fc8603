"""What compiles follows from the calls made and the CPU they cost, never from how busy
the machine is: the meters of the compile policy (``legvs.core.kernel.JIT_METERS``)."""

from __future__ import annotations

import types

import numpy as np
import pytest


def _meter_loop(x: np.ndarray) -> float:
    s = 0.0
    for v in x:
        s += 5.0 * v
    return s


def _meter_formula(a: float) -> float:
    return 7.0 * a + 1.0


def test_the_calls_meter_compiles_a_loop_after_a_fixed_number_of_calls(tmp_path, monkeypatch):
    import numba

    from legvs.core import kernel as k

    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    previous = k.set_jit("auto", after=1e9, meter="calls")
    try:
        loop = k.kernel(loop=True)(_meter_loop)
        calls = round(k.LOOP_SECONDS / k.CALL_SECONDS)
        few = np.ones(4)
        with k.compiling() as log:
            for _ in range(calls):
                assert loop(few) == 20.0
        assert log.kernels == [] and not loop.overloads
        assert loop._legvs_spent == pytest.approx(k.LOOP_SECONDS)
        with k.compiling() as log:
            assert loop(few) == 20.0  # the call after the budget compiles
        assert log.outer == ["_meter_loop"] and len(loop.overloads) == 1
    finally:
        k.set_jit(*previous)


def test_the_cpu_meter_counts_the_threads_cpu_time_not_the_wall_clock(tmp_path, monkeypatch):
    """A descheduled process (a loaded machine) sees its wall clock run while its thread's CPU
    clock stands still: only the latter is spent."""
    import numba

    from legvs.core import kernel as k

    wall = iter(range(0, 10**9, 1000))  # 1,000 s of wall clock between any two reads
    cpu = iter(np.arange(0.0, 10.0, 0.001))  # 1 ms of CPU a read
    fake = types.SimpleNamespace(
        perf_counter=lambda: float(next(wall)), thread_time=lambda: float(next(cpu))
    )
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(k, "time", fake)
    previous = k.set_jit("auto", after=0.0095, meter="cpu")
    try:
        formula = k.kernel(_meter_formula)
        for _ in range(10):
            assert formula(1.0) == 8.0
        assert formula._legvs_spent == pytest.approx(0.01) and not formula.overloads  # 10 x 1 ms
        with k.compiling() as log:
            assert formula(1.0) == 8.0
        assert log.outer == ["_meter_formula"]
    finally:
        k.set_jit(*previous)


def test_set_jit_refuses_an_unknown_meter():
    from legvs.core.kernel import set_jit

    with pytest.raises(ValueError, match="calls"):
        set_jit("auto", meter="wall")
