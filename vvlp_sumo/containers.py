"""Helpers for the stages' containers: dataclasses holding one array per field, one row per link
or pair (structure of arrays)."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np


@functools.cache
def _field_names(kind: type) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(kind))


def take_rows(container, idx):
    """A copy of a dataclass of per-row arrays keeping rows ``idx`` (scalar fields as they are,
    None fields None; a slice keeps views)."""
    kind = type(container)
    out = {}
    for name in _field_names(kind):
        v = getattr(container, name)
        out[name] = rows(v, idx) if (v.ndim if isinstance(v, np.ndarray) else np.ndim(v)) else v
    return kind(**out)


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
