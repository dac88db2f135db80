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
    n_flags = flags.shape[0]
    # a group's counts side by side, each flag added as 0 or 1: no branch on the flag (a fix's
    # flag is set about half the time, where a branch mispredicts: 74 ms against 10 ms for 8
    # flags of 1.6 million rows)
    out = np.zeros((n_groups, n_flags), np.int64)
    for j in range(group.size):
        g, r = group[j], rows[j]
        for k in range(n_flags):
            out[g, k] += flags[k, r]
    return out.T.copy()


def flag_counts(group: np.ndarray, rows: np.ndarray, flags: np.ndarray, n_groups: int) -> np.ndarray:
    """(k, n_groups) int64: for each of the ``flags`` rows ((k, N) bool, e.g. one per method),
    how many of the relation-instants ``rows`` (positions into the N columns) in each group
    (``group``: each row's group, 0 ... n_groups - 1) have the flag set."""
    flags = np.ascontiguousarray(flags, dtype=np.bool_)
    return _counts(group.astype(np.int64, copy=False), rows.astype(np.int64, copy=False), flags, int(n_groups))
