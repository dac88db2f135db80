"""Per group and method, how many of a run's relation-instants have a flag set (a link in
view, a fix, a cm-level fix): the counts behind a study run's share tables
(:func:`vvlp_sumo.study.run_tables.count_tables`), in one compiled pass over the rows.

A kernel of its own module, loaded by the run tables only when they are counted: the study's
driver reads the tables' names from :mod:`.run_tables` without loading numba.
"""

from __future__ import annotations

import numpy as np

from ..jit import kernel


@kernel
def _counts(group: np.ndarray, rows: np.ndarray, flags: np.ndarray, n_groups: int) -> np.ndarray:
    out = np.zeros((flags.shape[0], n_groups), np.int64)
    for j in range(group.size):
        g, r = group[j], rows[j]
        for k in range(flags.shape[0]):
            if flags[k, r]:
                out[k, g] += 1
    return out


def flag_counts(group: np.ndarray, rows: np.ndarray, flags: np.ndarray, n_groups: int) -> np.ndarray:
    """(k, n_groups) int64: for each of the ``flags`` rows ((k, N) bool, e.g. one per method),
    how many of the relation-instants ``rows`` (positions into the N columns) in each group
    (``group``: each row's group, 0 ... n_groups - 1) have the flag set."""
    flags = np.ascontiguousarray(flags, dtype=np.bool_)
    return _counts(group.astype(np.int64, copy=False), rows.astype(np.int64, copy=False), flags, int(n_groups))
