"""Measurements from the received VLC signals (survey Section III-A, Table II).

* :mod:`.signals` - per-link tone amplitude, delay and noise over the window.
* :mod:`.lockin` - coherent amplitude estimates at two fidelities (``waveform``, ``analytic``).
* :mod:`.techniques` - QRX direct bearing, DFT direct and differential range, differential
  bearing, with predicted standard deviations.
* :mod:`.autodigital` - Bechadergue's auto-digital direct range (heterodyne, comparator, XOR,
  counter).
"""

from .signals import LinkSignals, link_signals
from .techniques import (
    DifferentialMeasurement,
    LinkMeasurements,
    differential_bearing,
    differential_range,
    measure_links,
    predicted_stds,
)

__all__ = [
    "LinkSignals",
    "link_signals",
    "LinkMeasurements",
    "DifferentialMeasurement",
    "measure_links",
    "predicted_stds",
    "differential_range",
    "differential_bearing",
]
