"""Compiled kernels over rows: numba's ``njit`` with the project's settings.

Used where a numpy formulation spends its time on temporaries rather than arithmetic: iterative
per-row solvers (fused Gauss-Newton), ragged candidate loops (occlusion) and per-element Newton
inverses (QRX). A kernel is the implementation, not a second copy of a numpy one; its inputs and
outputs are plain arrays with the same units and frames as the surrounding module says.

Settings: ``cache=True`` (compiled once per machine, then loaded from ``__pycache__``, or numba's
user-wide cache where the package folder is read-only); no ``fastmath``, so NaN and infinity keep
IEEE semantics, which the reason codes rely on; numpy's error model (a division by zero gives
an infinity or NaN, as numpy's arrays do, instead of raising).
"""

from __future__ import annotations

import numba


def kernel(fn):
    """Compile ``fn`` in nopython mode with the project's settings (see module docstring)."""
    return numba.njit(cache=True, nogil=True, error_model="numpy")(fn)


def inline_kernel(fn):
    """:func:`kernel` for a small per-element helper that other kernels call: inlined into each
    caller (a compiled call passes its arrays with reference counting, ~60 ns per call)."""
    return numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")(fn)
