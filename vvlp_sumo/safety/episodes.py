"""Warning episodes and how an estimate-based warning compares with the true one
(../shared/design/CLOSED_LOOP.md's definition, which makes missed and false warnings countable):

* an episode is a maximal run of consecutive sampled instants of one (ego, target) pair at
  which a measure is beyond its threshold (TTC < 3 s, DRAC > 3 m/s^2, ...);
* missed: a true episode that no estimate-based episode of the pair overlaps within
  [onset - EARLY_S, end];
* false: an estimate-based episode that overlaps no true episode of the pair within
  [onset - EARLY_S, end] (an early warning of a threat is its warning, not a false one);
* lead-time error: the estimate-based onset minus the true onset, for each true episode with an
  estimate-based one in that span (the earliest of them); negative: the warning came early.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..errors import VvlpError
from .measures import MEASURES

#: how much earlier than the true onset an estimate-based episode may begin and still count as
#: the warning of that threat [s] (CLOSED_LOOP.md)
EARLY_S = 0.5

#: SSM's default thresholds (TTC 3.0 s, DRAC 3.0 m/s^2, TGAP 0.5 s; MDRAC 3.4 m/s^2 as SSM's
#: default too) and NHTSA's forward-collision-warning TTC (2.1 s)
DEFAULT_THRESHOLDS = "ttc<3.0,ttc<2.1,drac>3.0,tgap<0.5"

#: what an episode keeps of its onset instant besides the gap, where the rows have it
ONSET_COLUMNS = ("relation", "weather", "daylight")


@dataclass(frozen=True)
class Threshold:
    """A warning condition: ``measure`` (one of MEASURES) below (``<``) or above (``>``) ``value``."""

    measure: str
    below: bool
    value: float

    @property
    def name(self) -> str:
        return f"{self.measure}{'<' if self.below else '>'}{self.value:g}"

    def beyond(self, values: np.ndarray) -> np.ndarray:
        """Where ``values`` meet the condition (NaN never does; +inf is above any value)."""
        values = np.asarray(values, float)
        with np.errstate(invalid="ignore"):
            return values < self.value if self.below else values > self.value


def parse_thresholds(text: str, where: str = "--thresholds") -> list[Threshold]:
    """``"ttc<3,drac>3.0"`` as thresholds; one-line errors for an unknown measure, a missing
    ``<``/``>``, or a threshold that is not a positive number."""
    found = []
    for item in (t.strip() for t in text.split(",")):
        op = "<" if "<" in item else ">" if ">" in item else None
        if op is None:
            raise VvlpError(f"{where} {item!r}: expected MEASURE<VALUE or MEASURE>VALUE (e.g. ttc<3.0)")
        measure, _, value = (s.strip() for s in item.partition(op))
        measure = measure.lower()
        if measure not in MEASURES:
            raise VvlpError(f"{where} {item!r}: unknown measure {measure!r}; expected one of {', '.join(MEASURES)}")
        try:
            number = float(value)
        except ValueError:
            number = float("nan")
        if not (number > 0 and np.isfinite(number)):
            raise VvlpError(f"{where} {item!r}: expected a positive threshold in {MEASURES[measure]}")
        found.append(Threshold(measure, op == "<", number))
    return found


def episodes(frame: pd.DataFrame, threshold: Threshold, step_s: float) -> pd.DataFrame:
    """The episodes of ``frame`` (rows: time_s, ego, target, source, gap_m and the measure's
    column; each source's instants of a pair ``step_s`` apart): columns source, ego, target,
    onset_s, end_s (the first and last instants beyond the threshold), onset_gap_m (the
    source's gap at the onset), and the frame's ONSET_COLUMNS at the onset where it has them
    (the relation and the conditions: a pair's episode may go on across a change of relation,
    e.g. a cut-in from the adjacent lane)."""
    keys = ["source", "ego", "target"]
    onset = [c for c in ONSET_COLUMNS if c in frame]
    f = frame.loc[threshold.beyond(frame[threshold.measure].to_numpy()), keys + ["time_s", "gap_m", *onset]]
    if f.empty:
        empty = {"onset_s": [], "end_s": [], "onset_gap_m": []}
        return pd.DataFrame({k: pd.Series(dtype=object) for k in keys + onset} | empty)
    f = f.sort_values(keys + ["time_s"], kind="stable")
    t = f["time_s"].to_numpy()
    same = np.ones(len(f), bool)
    for k in keys:
        col = f[k].astype(str).to_numpy()
        same[1:] &= col[1:] == col[:-1]
    same[0] = False
    # a new episode where the pair or source changes or an instant in between was not beyond
    new = ~same
    new[1:] |= (t[1:] - t[:-1]) > 1.5 * step_s
    first, last = np.flatnonzero(new), np.r_[np.flatnonzero(new)[1:] - 1, len(f) - 1]
    out = f.iloc[first][keys].reset_index(drop=True).astype(str)
    out["onset_s"], out["end_s"], out["onset_gap_m"] = t[first], t[last], f["gap_m"].to_numpy()[first]
    for c in onset:
        out[c] = f[c].astype(str).to_numpy()[first]
    return out


def compare(
    true_eps: pd.DataFrame, est_eps: pd.DataFrame, early_s: float = EARLY_S
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(the true episodes with ``detected`` and ``lead_time_s``, the estimate-based ones with
    ``false``) for one source's estimate-based episodes ``est_eps``."""
    truth = true_eps.copy()
    truth["detected"], truth["lead_time_s"] = False, np.nan
    est = est_eps.copy()
    est["false"] = True
    by_pair = {k: g for k, g in est.groupby(["ego", "target"], sort=False)}
    for i, row in truth.iterrows():
        g = by_pair.get((row["ego"], row["target"]))
        if g is None:
            continue
        # overlapping the true episode's span, widened by early_s before its onset
        warns = g[(g["onset_s"] <= row["end_s"] + 1e-9) & (g["end_s"] >= row["onset_s"] - early_s - 1e-9)]
        if len(warns):
            truth.loc[i, "detected"] = True
            truth.loc[i, "lead_time_s"] = float(warns["onset_s"].min() - row["onset_s"])
        est.loc[warns.index, "false"] = False
    return truth, est
