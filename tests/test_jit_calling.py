"""Kernels that call other kernels through function pointers (vacfix._jit.jit_calling), as the search's main loop does."""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import pytest

from vacfix import _jit
from vacfix._jit import jit, jit_calling

needs_numba = pytest.mark.skipif(not _jit.AVAILABLE, reason="function pointers are numba's; without it the loop is plain Python")


class Data(NamedTuple):
    a: np.ndarray
    b: np.ndarray


@jit
def _times(d: Data, out: np.ndarray, i: int) -> float:
    out[0] += 1.0
    return d.a[i] * d.b[i]


@jit
def _plus(d: Data, out: np.ndarray, i: int) -> float:
    out[0] += 1.0
    return d.a[i] + d.b[i]


@jit
def _unused(d: Data, out: np.ndarray, i: int) -> float:
    return -1.0


def _total(d: Data, out: np.ndarray, scale: float, f: Any) -> float:
    t = 0.0
    for i in range(d.a.shape[0]):
        t += scale * f(d, out, i)
    return t


def _signature(types: Any, d: Any, out: Any, scale: Any) -> Any:
    return types.float64(d, out, scale, types.FunctionType(types.float64(d, out, types.int64)))


total = jit_calling(_total, _signature)


def _data() -> Data:
    return Data(np.arange(1.0, 5.0), np.full(4, 2.0))


def test_the_loop_calls_the_kernel_it_is_given():
    """The called kernel is an argument, not linked in: the same compiled loop runs whichever it is given."""
    d, out = _data(), np.zeros(1)
    assert total(d, out, 1.0, _times) == pytest.approx(_total(d, np.zeros(1), 1.0, _times.py_func if _jit.AVAILABLE else _times))
    assert total(d, out, 1.0, _times) == pytest.approx(2.0 * (1 + 2 + 3 + 4))
    assert total(d, out, 0.5, _plus) == pytest.approx(0.5 * (3 + 4 + 5 + 6))
    assert out[0] == 12.0  # the kernels really ran, writing into the caller's array
    if _jit.AVAILABLE:
        assert len(total._compiled) == 1  # one compiled loop for both kernels


@needs_numba
def test_prepare_compiles_the_loop_alone_and_a_call_loads_callees_by_argument_types():
    """``prepare`` compiles the loop before the kernels it calls exist (the warm-up child may still be
    compiling them). A call then compiles each under its argument types, as a call from Python does: the
    disk cache key the warm-up child fills. Under the pointer's full signature (with the return type)
    numba would compile it a second time, under a key of its own."""
    d, out = _data(), np.zeros(1)
    total.prepare(d, out, 1.0, _unused)
    assert _unused.signatures == []
    assert total(d, out, 1.0, _unused) == pytest.approx(-4.0)
    (sig,) = _unused.signatures
    keys = list(_unused.stats.cache_hits) + list(_unused.stats.cache_misses)
    assert keys and all(isinstance(k, tuple) for k in keys), keys  # argument types only, no "-> float64"
    assert tuple(sig) == keys[0]


@_jit.jit_internal
def _inner_sum(d: Data, i: int) -> float:
    return d.a[i] + 2.0 * d.b[i]


@jit
def _outer_sum(d: Data) -> float:
    t = 0.0
    for i in range(d.a.shape[0]):
        t += _inner_sum(d, i)
    return t


def test_a_kernel_without_wrappers_is_called_from_kernels_and_compiled_from_python():
    """jit_internal: other kernels call it as any kernel; Python compiles it (compile_for) but cannot call it
    (no Python wrapper: a clear TypeError, not numba's crash); without numba it is the plain function."""
    d = Data(np.arange(4.0), np.ones(4))
    assert _outer_sum(d) == pytest.approx(6.0 + 8.0)
    _jit.compile_for(_inner_sum, d, 1)
    if _jit.AVAILABLE:
        assert len(_inner_sum.signatures) == 1
        with pytest.raises(TypeError, match="only other kernels call"):
            _inner_sum(d, 1)
    else:
        assert _inner_sum(d, 1) == pytest.approx(3.0)
