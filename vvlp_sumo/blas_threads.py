"""One BLAS thread per process for the package's own programs (the ``vvlp-sumo`` command and a
study's worker processes), set before numpy is imported.

vvlp-sumo's arrays are per-row work (no matrix product it does is large enough to share out),
and a study runs one simulation per core. OpenBLAS (in numpy's and scipy's wheels from PyPI)
otherwise starts a thread per core when it loads, whose spin costs ~0.25 CPU-s per process that
imports numpy and scipy (0.73-0.79 against 0.45-0.58 CPU-s for the import alone on the
project's 2-core machine). A value the user set is kept; a program that imports vvlp-sumo as a
library is left alone.
"""

from __future__ import annotations

import os

#: the environment variable OpenBLAS reads for its number of threads
VARIABLE = "OPENBLAS_NUM_THREADS"


def one_blas_thread() -> None:
    """Ask BLAS libraries loaded after this call for one thread, unless the user said otherwise."""
    os.environ.setdefault(VARIABLE, "1")
