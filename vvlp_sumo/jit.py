"""Compiled kernels over rows: numba's ``njit`` with the project's settings.

Used where a numpy formulation spends its time on temporaries rather than arithmetic: iterative
per-row solvers (fused Gauss-Newton), ragged candidate loops (occlusion) and per-element Newton
inverses (QRX). A kernel is the implementation, not a second copy of a numpy one; its inputs and
outputs are plain arrays with the same units and frames as the surrounding module says.

Settings: ``cache=True`` (compiled once per machine, then loaded from ``__pycache__``, or numba's
user-wide cache where the package folder is read-only); no ``fastmath``, so NaN and infinity keep
IEEE semantics, which the reason codes rely on.
"""

from __future__ import annotations

import numba


def kernel(fn):
    """Compile ``fn`` in nopython mode with the project's settings (see module docstring)."""
    return numba.njit(cache=True, nogil=True)(fn)
