"""The platoon leader's speed over time (Plexe's evaluation cases, CLOSED_LOOP.md), named in the
scenario's route file (the leader's ``control.leader`` parameter) or on the command line:

``sine:mean=M,amplitude=A,frequency=F,start=T0``
    v = M + A sin(2 pi F (t - T0)) from T0 on, M before [m/s, m/s, Hz, s];
``brake:mean=M,decel=D,start=T0,to=V``
    M until T0, then braking at D [m/s^2] down to V [m/s];
``constant:mean=M``.

The leader drives its profile through the followers' drivetrain (:class:`Leader`), as Plexe's
leaders do (their cruise control or a fixed acceleration passes the same engine lag): the
profile is what the leader is asked for, its speed what it achieves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import VvlpError
from .acc import CRUISE_KP_PER_S
from .engine import FirstOrderLag
from .sources import parse_params


@dataclass(frozen=True)
class Profile:
    kind: str
    mean_m_s: float
    amplitude_m_s: float = 0.0
    frequency_hz: float = 0.0
    start_s: float = 0.0
    decel_m_s2: float = 0.0
    to_m_s: float = 0.0
    text: str = ""

    def speed_m_s(self, t_s: float) -> float:
        dt = t_s - self.start_s
        if self.kind == "sine" and dt >= 0:
            return self.mean_m_s + self.amplitude_m_s * np.sin(2 * np.pi * self.frequency_hz * dt)
        if self.kind == "brake" and dt >= 0:
            return max(self.to_m_s, self.mean_m_s - self.decel_m_s2 * dt)
        return self.mean_m_s

    def accel_m_s2(self, t_s: float) -> float:
        """The profile's acceleration at ``t_s`` [m/s^2] (its speed's derivative)."""
        dt = t_s - self.start_s
        if self.kind == "sine" and dt >= 0:
            w = 2 * np.pi * self.frequency_hz
            return self.amplitude_m_s * w * np.cos(w * dt)
        if self.kind == "brake" and dt >= 0 and self.mean_m_s - self.decel_m_s2 * dt > self.to_m_s:
            return -self.decel_m_s2
        return 0.0


@dataclass(frozen=True)
class Leader:
    """The leader's command: its profile's acceleration plus a cruise control's correction
    toward the profile's speed, u = a_p(t + dt) + K (v_p(t + dt) - v) with K the ACC's cruise
    gain (1/s, Plexe's; acc.CRUISE_KP_PER_S), through the engine lag and the vType's limits
    (``engine``). With the lag's tau = 0.5 s the speed loop is damped at zeta = 1 / (2 sqrt(K
    tau)) = 0.71; the speed follows a 0.2 Hz sinusoid with a phase lag (a braking profile
    reaches its deceleration over the lag), as Plexe's leader does."""

    profile: Profile
    engine: FirstOrderLag  # the leader's, with its vType's limits

    def next_speed(self, t_s: float, v_m_s: float, a_m_s2: float, dt_s: float) -> tuple[float, float]:
        """(the speed after the step [m/s], the command [m/s^2]) from the speed and acceleration
        now."""
        t1 = t_s + dt_s
        u = self.profile.accel_m_s2(t1) + CRUISE_KP_PER_S * (self.profile.speed_m_s(t1) - v_m_s)
        v_next, _ = self.engine.next_speed(np.array([v_m_s]), np.array([a_m_s2]), np.array([u]), dt_s)
        return float(v_next[0]), float(u)


_KEYS = {
    "sine": {"mean": "mean_m_s", "amplitude": "amplitude_m_s", "frequency": "frequency_hz", "start": "start_s"},
    "brake": {"mean": "mean_m_s", "decel": "decel_m_s2", "start": "start_s", "to": "to_m_s"},
    "constant": {"mean": "mean_m_s"},
}


def parse_profile(text: str, where: str) -> Profile:
    kind, _, rest = text.partition(":")
    kind = kind.strip().lower()
    if kind not in _KEYS:
        raise VvlpError(f"{where} {text!r}: unknown leader profile {kind!r}; expected one of {', '.join(_KEYS)}")
    values = parse_params(rest, _KEYS[kind], f"{where} {text!r}")
    if "mean_m_s" not in values:
        raise VvlpError(f"{where} {text!r}: expected mean=SPEED [m/s]")
    return Profile(kind, text=text.strip(), **values)
