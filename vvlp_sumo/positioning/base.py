"""Inputs and outputs shared by the position estimators.

Frame: the receiver-face frame of the ego's face (PHYSICS.md 1): origin at RX 1, x toward RX 2
(at (L, 0)), y along the face normal. The estimated quantity is the position of target TX 1
(x_1, y_1) in that frame (Eq. 1). Index order of the (2, 2) link arrays is [rx, tx].
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..jit import inline_kernel, kernel
from ..reasons import Reason


@dataclass(frozen=True)
class PairMeasurements:
    """Measurements of n (ego face, target face) pairs at one estimate instant each."""

    bearing_rad: np.ndarray  # (n, 2, 2) [rx, tx]; NaN where missing
    bearing_std_rad: np.ndarray  # (n, 2, 2) predicted
    range_m: np.ndarray  # (n, 2, 2)
    range_std_m: np.ndarray  # (n, 2, 2)
    rx_separation_m: np.ndarray  # (n,) L, known to the ego
    #: The previous estimate's measurements (running fixes); NaN where there is none.
    prev_bearing_rad: np.ndarray  # (n, 2, 2)
    prev_range_m: np.ndarray  # (n, 2, 2)
    #: TX 1 displacement relative to the receiver between the previous and the current
    #: measurement, as the target reports it over VLC: length d_v [m] and angle alpha_v [rad]
    #: counter-clockwise from the face frame's +x axis (see config positioning.*).
    displacement_m: np.ndarray  # (n,)
    displacement_angle_rad: np.ndarray  # (n,)
    #: std of the reported d_v [m]; a displacement below 3 of it leaves the running fix without
    #: a baseline (DEGENERATE_GEOMETRY). 0 disables the test.
    displacement_std_m: float = 0.0
    #: running range fix's root (config positioning.running_range_root)
    running_range_root: str = "larger_y"

    @cached_property
    def bearing_tan(self) -> np.ndarray:
        """(n, 2, 2) tan of the bearings, once per set of measurements (the direct-bearing and
        hybrid fixes and the fused estimator's start all triangulate)."""
        return np.tan(np.asarray(self.bearing_rad, float))

    @cached_property
    def bearing_sin_cos(self) -> np.ndarray:
        """(n, 2, 2, 2) sin and cos of the bearings [rx, tx, (sin, cos)], once per set of
        measurements (the fused estimate and its bound both take them)."""
        bearing = np.asarray(self.bearing_rad, float)
        return np.stack([np.sin(bearing), np.cos(bearing)], -1)

    @cached_property
    def displacement_xy_m(self) -> tuple[np.ndarray, np.ndarray]:
        """The reported displacement as (dx, dy) [m] in the face frame: d_v (cos alpha_v, sin
        alpha_v), once per set of measurements (both running fixes and their bounds use it)."""
        return self.displacement_m * np.cos(self.displacement_angle_rad), self.displacement_m * np.sin(
            self.displacement_angle_rad
        )


@dataclass(frozen=True)
class Fix:
    """Estimated TX 1 position (NaN plus reason where there is no fix), arrays over n pairs."""

    x_m: np.ndarray
    y_m: np.ndarray
    reason: np.ndarray

    @classmethod
    def from_xy(cls, x: np.ndarray, y: np.ndarray, missing: np.ndarray, degenerate: np.ndarray) -> "Fix":
        """NaN with NO_SECOND_LINK where inputs are missing, DEGENERATE_GEOMETRY where the
        formula has no solution (non-finite, or behind the face: y <= 0)."""
        x, y = np.asarray(x, float), np.asarray(y, float)
        n = x.shape[0]
        out_x, out_y, reason = np.empty(n), np.empty(n), np.empty(n, np.int8)
        flags = lambda a: np.broadcast_to(np.asarray(a, bool), (n,))
        _from_xy(x, y, flags(missing), flags(degenerate), out_x, out_y, reason)
        return cls(out_x, out_y, reason)


_NO_SECOND_LINK, _DEGENERATE = int(Reason.NO_SECOND_LINK), int(Reason.DEGENERATE_GEOMETRY)


@inline_kernel
def fix_reason_at(x, y, missing, degenerate):
    """:meth:`Fix.from_xy`'s reason of one row: NO_SECOND_LINK where inputs are missing,
    DEGENERATE_GEOMETRY where the formula has no solution (non-finite, or y <= 0), else OK."""
    if missing:
        return _NO_SECOND_LINK
    if degenerate or not np.isfinite(x) or not (np.isfinite(y) and y > 0):
        return _DEGENERATE
    return 0


@kernel
def _from_xy(x, y, missing, degenerate, out_x, out_y, reason):
    """:meth:`Fix.from_xy` row by row."""
    for i in range(x.size):
        reason[i] = fix_reason_at(x[i], y[i], missing[i], degenerate[i])
        ok = reason[i] == 0
        out_x[i] = x[i] if ok else np.nan
        out_y[i] = y[i] if ok else np.nan


class Estimator:
    """A positioning method: ``estimate(measurements) -> Fix``; ``crlb_xy_m2`` gives the
    Cramer-Rao bound on the variances of x_1 and y_1 (arrays (n,), (n,)) at the true position."""

    name: str = ""
    reference: str = ""
    needs: str = ""

    def estimate(self, m: PairMeasurements) -> Fix:  # pragma: no cover - interface
        raise NotImplementedError(f"{type(self).__name__}.estimate")

    def crlb_xy_m2(
        self, tx1_xy: np.ndarray, m: PairMeasurements, tx2_xy: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - interface
        """(var x, var y) [m^2] of the Cramer-Rao bound of TX 1 at the true positions ``tx1_xy``
        (n, 2) (and ``tx2_xy`` of TX 2, for methods that use it) with the predicted measurement
        stds of ``m``; build it from :mod:`vvlp_sumo.positioning.jacobians`."""
        raise NotImplementedError(f"{type(self).__name__}.crlb_xy_m2")
