"""Standard normal draws by a compiled loop: the values of ``Generator.standard_normal`` at a
fraction of its cost.

numba compiles ``Generator.standard_normal()`` inside a kernel to the same 256-step ziggurat
numpy uses, calling the generator's own bit generator, so a kernel that fills an array in order
draws exactly the values ``rng.standard_normal(shape)`` would and leaves ``rng`` in the same
state (checked per bit generator in tests/test_kernels.py). It draws a value in 3-5 ns against
11-15 ns from numpy's array call on this project's machines (PCG64, docs/performance.md). The
hot user: the noise of the analytic lock-in estimates, eight normals per link.
"""

from __future__ import annotations

import numpy as np

from .jit import kernel

#: below this many values numpy's own call is the cheaper one: a kernel call costs ~12 us to
#: enter (the generator is unboxed each time), numpy's dispatch ~1 us, and each value 3 ns
#: against 11 ns (best of 200, PCG64): they break even at ~1100 values
MIN_COMPILED_VALUES = 2048


@kernel
def _fill(rng, out):
    """out[i] = the next standard normal of ``rng``, in index order (``out`` one-dimensional)."""
    for i in range(out.size):
        out[i] = rng.standard_normal()


def standard_normals(rng: np.random.Generator, shape: int | tuple[int, ...]) -> np.ndarray:
    """``rng.standard_normal(shape)`` (float64, C order): the same values, ``rng`` advanced the
    same way. Fewer than :data:`MIN_COMPILED_VALUES` values, or anything but a
    :class:`numpy.random.Generator` (a legacy ``RandomState``), come from ``rng``'s own call."""
    if not isinstance(rng, np.random.Generator) or np.prod(shape) < MIN_COMPILED_VALUES:
        return rng.standard_normal(shape)
    out = np.empty(shape)
    _fill(rng, out.reshape(-1))
    return out
