"""Angles inside compiled kernels: the arctangent of a small angle without ``arctan2``.

A compiled scalar ``arctan2`` costs ~50 ns on this project's machines (numpy's array arctan2 is
SIMD, but a kernel cannot use it per element). The angles the kernels need are mostly small
deviations (a bearing residual near the fix, a lock-in phase against its noise-free value), for
which the arctangent's series is exact to double precision at a fifth of the cost.
"""

from __future__ import annotations

import numpy as np

from .jit import inline_kernel

#: the series is used for |num / den| <= this (den > 0): its first left-out term, z^18 / 19
#: relative to z, stays below 3e-18
SERIES_LIMIT = 0.125


@inline_kernel
def atan2_near_zero(num, den):
    """atan2(num, den) in (-pi, pi]: for den > 0 and |num| <= den / 8 by the arctangent's
    alternating series in z = num / den to z^17 (~10 ns), else ``arctan2``."""
    if den > 0.0 and abs(num) <= SERIES_LIMIT * den:
        z = num / den
        z2 = z * z
        series = 1.0 / 15.0 - z2 / 17.0
        for k in (13.0, 11.0, 9.0, 7.0, 5.0, 3.0, 1.0):  # 1/k - z2 (1/(k+2) - z2 (...))
            series = 1.0 / k - z2 * series
        return z * series
    return np.arctan2(num, den)
