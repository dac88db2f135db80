"""The VLP instants of a SUMO run: every VLP period k * T (the survey's 100 Hz by default),
independent of SUMO's step length; each instant ends a window of length T_w."""

from __future__ import annotations

import math

from ..config import Config


class VlpClock:
    """Hands out the VLP instants [s] inside each SUMO step, in order, once each."""

    def __init__(self, cfg: Config):
        self.period_s = cfg.timing.period_s()
        self.window_s = cfg.timing.window_length_s()
        m = cfg.measure
        #: the bound fidelity sampling availability: one instant per SUMO step (its last)
        self.last_only = m.fidelity == "bound" and m.bound_instants == "sampled"
        self._next_k = 0

    def start(self, t_s: float) -> None:
        """VLP starts at ``t_s``: the first instant is the next period after it."""
        self._next_k = int(math.floor(t_s / self.period_s + 1e-9)) + 1

    def instants(self, t_s: float, first_pose_s: float) -> list[float]:
        """The instants up to SUMO's time ``t_s`` not handed out yet whose windows start at or
        after ``first_pose_s`` (the history's first pose; an earlier window is skipped)."""
        times = []
        while self._next_k * self.period_s <= t_s + 1e-9:
            t_k = self._next_k * self.period_s
            self._next_k += 1
            if t_k - self.window_s >= first_pose_s - 1e-9:
                times.append(t_k)
        return times[-1:] if self.last_only else times
