"""Helpers for the stages' containers: dataclasses holding one array per field, one row per link
or pair (structure of arrays)."""

from __future__ import annotations

import dataclasses

import numpy as np


def take_rows(container, idx):
    """A copy of a dataclass of per-row arrays keeping rows ``idx`` (scalar fields as they are)."""
    return type(container)(
        **{
            f.name: (v[idx] if np.ndim(v) else v)
            for f in dataclasses.fields(container)
            for v in [getattr(container, f.name)]
        }
    )


def row_sum(a: np.ndarray) -> np.ndarray:
    """Sum over a short last axis (2-4 entries), written out: numpy's reduction over such an
    axis costs several times the additions themselves."""
    out = a[..., 0] + a[..., 1]
    for k in range(2, a.shape[-1]):
        out += a[..., k]
    return out
