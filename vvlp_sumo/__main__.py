"""The ``vvlp-sumo`` command (``python -m vvlp_sumo``, and the console script): one BLAS thread
per process (:mod:`.blas_threads`), then :func:`vvlp_sumo.cli.main`."""

import sys

from .blas_threads import one_blas_thread

one_blas_thread()  # (before cli imports numpy)
from .cli import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
