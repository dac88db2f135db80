"""Error metrics (paper Eq. 1 and Section II-B; PHYSICS.md 5).

* Eq. (1): e = |p_hat - p| for TX 1, against the truth interpolated at any instant.
* The paper's error of an estimate: the maximum of e while the estimate is the latest one, i.e.
  over the following estimation period (it carries the mobility-induced error):
  :func:`vvlp_sumo.pair_stage.errors_m`, for every source. Also its value at the estimate instant.
* cm-level: mean(e) + std(e) < 10 cm over the noise (:func:`is_cm_level`).
* The survey's plotted metric: per-axis std (or mean) over Monte-Carlo iterations, combined as
  sqrt(s_x^2 + s_y^2) (:func:`survey_metric`).
"""

from __future__ import annotations

import warnings

import numpy as np

#: "cm-level accuracy": one standard deviation above the mean below 10 cm (paper Section II-B).
CM_LEVEL_M = 0.10


def euclidean_error_m(x, y, truth_x, truth_y) -> np.ndarray:
    """Eq. (1)."""
    return np.hypot(np.asarray(x) - truth_x, np.asarray(y) - truth_y)


def nan_quiet(fn, *args, **kw):
    """fn(*args, **kw) without the RuntimeWarnings of all-NaN slices (they give NaN)."""
    with warnings.catch_warnings():  # all-NaN columns (no fix at that estimate) give NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        return fn(*args, **kw)


def is_cm_level(errors_m: np.ndarray, axis: int = 0) -> np.ndarray:
    """mean(e) + std(e) < 10 cm over the noise (iterations along ``axis``); NaN-aware."""
    mean = nan_quiet(np.nanmean, errors_m, axis=axis)
    std = nan_quiet(np.nanstd, errors_m, axis=axis, ddof=1)
    return mean + std < CM_LEVEL_M


def survey_metric(ex: np.ndarray, ey: np.ndarray, axis: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(std, mean) of the per-axis errors over iterations, each combined as sqrt(a_x^2 + a_y^2)."""
    std = np.hypot(nan_quiet(np.nanstd, ex, axis=axis, ddof=1), nan_quiet(np.nanstd, ey, axis=axis, ddof=1))
    mean = np.hypot(nan_quiet(np.nanmean, ex, axis=axis), nan_quiet(np.nanmean, ey, axis=axis))
    return std, mean


class IterationMoments:
    """NaN-aware mean and std (ddof 1) over iterations (axis 0), fed in chunks of iterations so
    that memory stays bounded (Chan et al.'s pairwise update of count, mean and squared
    deviations). One chunk gives exactly ``np.nanmean`` / ``np.nanstd(ddof=1)`` (the same
    operations in the same order)."""

    def __init__(self):
        self.count = self.mean = self.m2 = None

    def add(self, values: np.ndarray) -> None:
        values = np.asarray(values, float)
        mask = np.isnan(values)
        arr = np.where(mask, 0.0, values)
        cnt = np.sum(~mask, axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            avg = np.sum(arr, axis=0) / cnt
        dev = np.where(mask, 0.0, arr - avg)
        m2 = np.sum(dev * dev, axis=0)
        if self.count is None:
            self.count, self.mean, self.m2 = cnt, avg, m2
            return
        n = self.count + cnt
        mean_a, mean_b = np.where(self.count > 0, self.mean, 0.0), np.where(cnt > 0, avg, 0.0)
        delta, n1 = mean_b - mean_a, np.maximum(n, 1)  # (an empty side adds nothing)
        mean = np.where(n > 0, mean_a + delta * (cnt / n1), np.nan)
        m2 = self.m2 + m2 + delta**2 * (self.count * cnt / n1)
        self.count, self.mean, self.m2 = n, mean, m2

    def std(self) -> np.ndarray:
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.count > 1, np.sqrt(self.m2 / np.maximum(self.count - 1, 1)), np.nan)


class SurveyStats:
    """The survey's metric (:func:`survey_metric`), the cm-level test (:func:`is_cm_level`) and
    the valid share over iterations, accumulated chunk by chunk (:class:`IterationMoments`)."""

    def __init__(self):
        self.x, self.y, self.norm = IterationMoments(), IterationMoments(), IterationMoments()
        self.iterations = 0

    def add(self, ex: np.ndarray, ey: np.ndarray) -> None:
        self.x.add(ex)
        self.y.add(ey)
        self.norm.add(np.hypot(ex, ey))
        self.iterations += np.shape(ex)[0]

    def std_mean(self) -> tuple[np.ndarray, np.ndarray]:
        return np.hypot(self.x.std(), self.y.std()), np.hypot(self.x.mean, self.y.mean)

    def cm_level(self) -> np.ndarray:
        return self.norm.mean + self.norm.std() < CM_LEVEL_M

    def valid_share(self) -> np.ndarray:
        return self.x.count / self.iterations
