"""The controllers by name, with their parameters from the command line: ``acc[:h=1.2]``,
``ploeg[:h=0.5,kp=0.2,kd=0.7]``, ``path[:c1=0.5,omega=0.2,spacing=5]``."""

from __future__ import annotations

from ..errors import VvlpError
from .acc import Acc
from .path_cacc import PathCacc
from .ploeg import Ploeg
from .sources import parse_params

#: name -> (class, {parameter: field})
CONTROLLERS = {
    "acc": (Acc, {"h": "h_s", "lambda": "lambda_per_s"}),
    "ploeg": (Ploeg, {"h": "h_s", "kp": "kp_per_s2", "kd": "kd_per_s"}),
    "path": (PathCacc, {"c1": "c1", "omega": "omega_n_per_s", "spacing": "spacing_m_"}),
}


def parse_controller(text: str):
    """A controller from its name and parameters; one-line errors for an unknown name or
    parameter and a time gap h <= 0."""
    name, _, rest = text.partition(":")
    name = name.strip().lower()
    if name not in CONTROLLERS:
        raise VvlpError(f"--control {text!r}: unknown controller {name!r}; expected one of {', '.join(CONTROLLERS)}")
    cls, keys = CONTROLLERS[name]
    values = parse_params(rest, keys, f"--control {text!r}")
    if values.get("h_s", 1.0) <= 0:
        raise VvlpError(f"--control {text!r}: the time gap h must be positive (seconds)")
    if values.get("omega_n_per_s", 1.0) <= 0:
        raise VvlpError(f"--control {text!r}: omega must be positive")
    return cls(**values)
