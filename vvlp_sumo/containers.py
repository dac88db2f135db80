"""Helpers for the stages' containers: dataclasses holding one array per field, one row per link
or pair (structure of arrays)."""

from __future__ import annotations

import dataclasses

import numpy as np


def take_rows(container, idx):
    """A copy of a dataclass of per-row arrays keeping rows ``idx`` (scalar fields as they are)."""
    return type(container)(**{f.name: (v[idx] if np.ndim(v) else v)
                              for f in dataclasses.fields(container) for v in [getattr(container, f.name)]})
