"""The platoon leader's speed over time (Plexe's evaluation cases, CLOSED_LOOP.md), named in the
scenario's route file (the leader's ``control.leader`` parameter) or on the command line:

``sine:mean=M,amplitude=A,frequency=F,start=T0``
    v = M + A sin(2 pi F (t - T0)) from T0 on, M before [m/s, m/s, Hz, s];
``brake:mean=M,decel=D,start=T0,to=V``
    M until T0, then braking at D [m/s^2] down to V [m/s];
``constant:mean=M``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import VvlpError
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
