"""The VLP instants of a SUMO run: every VLP period k * T (the survey's 100 Hz by default),
independent of SUMO's step length; each instant ends a window of length T_w."""

from __future__ import annotations

import math

from ..config import Config
from ..errors import VvlpError


class VlpClock:
    """Hands out the VLP instants [s] inside each SUMO step, in order, once each."""

    def __init__(self, cfg: Config):
        self.period_s = cfg.timing.period_s()
        self.window_s = cfg.timing.window_length_s()
        m = cfg.measure
        #: the bound fidelity sampling availability: one instant per SUMO step (its last)
        self.last_only = m.fidelity == "bound" and m.bound_instants == "sampled"
        #: and only in the steps reaching a multiple of this interval [s] (0: every step)
        self.sample_interval_s = m.bound_sample_interval_s if self.last_only else 0.0
        self._next_k = 0
        self._sampled_slot = None  # the multiple of the interval last sampled

    def check_step(self, step_s: float) -> None:
        """One-line error for a sample interval that is not a multiple of SUMO's step."""
        every = self.sample_interval_s
        if every > 0 and abs(every / step_s - round(every / step_s)) > 1e-6:
            raise VvlpError(
                f"measure.bound_sample_interval_s = {every:g}: expected a multiple of SUMO's step length {step_s:g} s"
            )

    def start(self, t_s: float) -> None:
        """VLP starts at ``t_s``: the first instant is the next period after it."""
        self._next_k = int(math.floor(t_s / self.period_s + 1e-9)) + 1
        if self.sample_interval_s > 0:  # the first sample at the first multiple after the start
            self._sampled_slot = math.floor(t_s / self.sample_interval_s + 1e-9)

    def instants(self, t_s: float, first_pose_s: float) -> list[float]:
        """The instants up to SUMO's time ``t_s`` not handed out yet whose windows start at or
        after ``first_pose_s`` (the history's first pose; an earlier window is skipped)."""
        times = []
        while self._next_k * self.period_s <= t_s + 1e-9:
            t_k = self._next_k * self.period_s
            self._next_k += 1
            if t_k - self.window_s >= first_pose_s - 1e-9:
                times.append(t_k)
        if not self.last_only:
            return times
        if self.sample_interval_s > 0 and times:
            slot = math.floor(times[-1] / self.sample_interval_s + 1e-9)
            if slot == self._sampled_slot:
                return []  # this step reaches no new multiple of the interval
            self._sampled_slot = slot
        return times[-1:]
