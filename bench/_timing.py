"""Shared timing helper of the benchmarks (CPU time, best of several runs)."""

import time

import numpy as np


def cpu_seconds(fn, repeat: int = 3) -> float:
    """Best CPU time of ``repeat`` calls of fn() [s] (process time: both cores' work counts)."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best
