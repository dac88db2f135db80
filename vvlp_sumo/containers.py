"""Helpers for the stages' containers: dataclasses holding one array per field, one row per link
or pair (structure of arrays)."""

from __future__ import annotations

import dataclasses

import numpy as np


def take_rows(container, idx):
    """A copy of a dataclass of per-row arrays keeping rows ``idx`` (scalar fields as they are;
    a slice keeps views)."""
    return type(container)(
        **{
            f.name: (rows(v, idx) if np.ndim(v) else v)
            for f in dataclasses.fields(container)
            for v in [getattr(container, f.name)]
        }
    )


def rows(a: np.ndarray, idx) -> np.ndarray:
    """``a[idx]`` along the first axis; for a C-contiguous array integer indices by ``np.take``
    (numpy's fancy indexing of an (n, 2, 2) array costs ~5x a take of the same rows), a mask by
    ``np.compress`` (on a non-contiguous view, e.g. reversed, ``take`` first copies the whole
    array: fancy indexing there)."""
    if isinstance(idx, np.ndarray) and a.ndim > 1 and a.flags.c_contiguous:
        if idx.dtype == bool:
            return np.compress(idx, a, axis=0)
        return np.take(a, idx, axis=0)
    return a[idx]
