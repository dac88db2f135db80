"""Collision warnings of a relative-trajectory replay (the paper's recorded collision threat,
ES5): the truth's TTC along the recording and, per Monte-Carlo iteration, each method's, with
the episode comparison of :mod:`.episodes` per iteration.

The ego's receivers and the target's lights sit on the two bumpers, so TX 1's along-axis
coordinate in the ego's front receiver frame is the space gap (truth: ``truth_xy_m``; a method:
its fix). The closing speed is the difference of successive estimates over their spacing, for
the truth as for every untracked method (without a fix at either instant: none); a tracked
method closes in at its track's velocity."""

from __future__ import annotations

import numpy as np
import pandas as pd

from . import episodes as ep
from .measures import all_measures
from .run_safety import TRUTH


def _frame(source: str, t_s: np.ndarray, gap_m: np.ndarray, track_vy_m_s: np.ndarray | None = None) -> pd.DataFrame:
    """Rows of one source: ``gap_m`` (n_iter, n_est), one pair per iteration (target = its
    index), measures from the gap and its successive differences (a tracked method: its
    track's along-axis velocity ``track_vy_m_s`` instead)."""
    n_iter, n_est = gap_m.shape
    closing = np.full_like(gap_m, np.nan)
    closing[:, 1:] = -np.diff(gap_m, axis=1) / np.diff(t_s)
    if track_vy_m_s is not None:
        closing = -np.asarray(track_vy_m_s, float)
    m = all_measures(gap_m.ravel(), closing.ravel(), np.full(gap_m.size, np.nan))
    return pd.DataFrame(
        {
            "time_s": np.tile(t_s, n_iter),
            "ego": "ego",
            "target": np.repeat(np.arange(n_iter).astype(str), n_est),
            "source": source,
            "gap_m": gap_m.ravel(),
            "closing_m_s": closing.ravel(),
            **m,
        }
    )


def replay_warnings(result, threshold: ep.Threshold) -> dict[str, dict]:
    """Per method of a :class:`vvlp_sumo.relative.ReplayResult`: the counts over its
    iterations (true_episodes, detected, false_warnings, iterations), the lead-time errors [s]
    of the detected episodes, and per estimate the share of iterations beyond the threshold
    (``warning``); ``truth``: the truth's measure per estimate."""
    t = np.asarray(result.t_estimate_s, float)
    step_s = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    n_iter = next(iter(result.fixes.values()))[0].shape[0]
    truth = _frame(TRUTH, t, np.tile(result.truth_xy_m[:, 1], (n_iter, 1)))
    true_eps = ep.episodes(truth, threshold, step_s)
    out = {"truth": truth[threshold.measure].to_numpy()[: t.size]}
    for name, (_, y, _) in result.fixes.items():
        vy = result.velocity_xy_m_s.get(name, (None, None))[1]
        mine = _frame(name, t, y, vy)
        detected, est = ep.compare(true_eps, ep.episodes(mine, threshold, step_s))
        values = mine[threshold.measure].to_numpy().reshape(n_iter, t.size)
        out[name] = {
            "true_episodes": len(detected),
            "detected": int(detected["detected"].sum()),
            "false_warnings": int(est["false"].sum()),
            "iterations": n_iter,
            "lead_times_s": detected["lead_time_s"].dropna().to_numpy(),
            "warning": threshold.beyond(values).mean(axis=0),
        }
    return out


class ReplayWarnings:
    """:func:`replay_warnings` summed over the chunks of one replay (the experiments draw their
    iterations in chunks)."""

    def __init__(self, threshold: ep.Threshold):
        self.threshold = threshold
        self.truth: np.ndarray | None = None
        #: method -> its :func:`replay_warnings` of each chunk
        self.chunks: dict[str, list[dict]] = {}

    def add(self, result) -> None:
        for name, w in replay_warnings(result, self.threshold).items():
            if name == "truth":
                self.truth = w
            else:
                self.chunks.setdefault(name, []).append(w)

    def columns(self, method: str) -> dict:
        """The replay table's warning columns of ``method`` (docs/warnings.md)."""
        chunks = self.chunks[method]
        total = {k: sum(w[k] for w in chunks) for k in ("iterations", "true_episodes", "detected", "false_warnings")}
        n = max(total["iterations"], 1)
        lead = np.concatenate([w["lead_times_s"] for w in chunks])
        return {
            "ttc_true_s" if self.threshold.measure == "ttc" else f"{self.threshold.measure}_true": self.truth,
            "warning_share": sum(w["warning"] * w["iterations"] for w in chunks) / n,
            "threat_detected_share": total["detected"] / total["true_episodes"] if total["true_episodes"] else np.nan,
            "false_warnings_per_iteration": total["false_warnings"] / n,
            "lead_time_median_s": float(np.median(lead)) if lead.size else np.nan,
        }
