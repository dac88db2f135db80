"""What a study's forkserver loads before it forks the local workers (:mod:`.executors`): one BLAS
thread (:mod:`vvlp_sumo.blas_threads`, before numpy loads), the modules a run imports (libsumo
and the package's run path) and numba's compiler tables, so that no worker pays them again.

numba fills its tables of typing and lowering rules once per process, at the first kernel it
compiles or loads from its cache: ~0.3 CPU-s that every worker paid at its first step. Filling
them here (``refresh`` of the CPU target's context, what that first load calls) runs no SUMO
simulation and starts no thread, so a fork of this process is as clean as before.
"""

from vvlp_sumo.blas_threads import one_blas_thread

one_blas_thread()

import libsumo  # noqa: E402, F401
from numba.core.registry import cpu_target  # noqa: E402

import vvlp_sumo.cosim.runner  # noqa: E402
import vvlp_sumo.cosim.warm_start  # noqa: E402
import vvlp_sumo.positioning  # noqa: E402
import vvlp_sumo.study.execute  # noqa: E402, F401

cpu_target.target_context.refresh()
