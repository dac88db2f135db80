"""Keep freed memory in the process for reuse (glibc's malloc), instead of handing it back to
the operating system and faulting it in again.

A SUMO step allocates and frees the pair stage's arrays again and again (~36 MB for the link
signals alone at 1000 vehicles). glibc serves arrays above its mmap threshold (128 kB at first,
raised dynamically up to 32 MB) by ``mmap`` and returns them with ``munmap`` when freed, and
trims the heap's free top above 128 kB; every new array then costs a page fault per 4 kB page
on first touch (~3 us each on the project's machine: the link signals' pass took 28 ms with
fresh pages and 8 ms with reused ones). :func:`keep_freed_memory` raises both thresholds so
freed arrays are reused by the next step. Peak RSS is the run's largest working set either
way (docs/performance.md, "Memory"); memory stays with the process until it exits.

Set the environment variable ``VVLP_SUMO_MALLOC=default`` to leave the allocator alone. Other
C libraries (macOS, musl) are left alone too.
"""

from __future__ import annotations

import ctypes
import os
import platform

#: glibc's mallopt parameters (malloc.h)
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
#: Arrays larger than this still come from mmap and go back to the system when freed [bytes]
#: (larger than any per-step array of a 3000-vehicle run; a whole-run array stays mmapped).
MMAP_THRESHOLD_BYTES = 256 << 20
#: Free memory at the heap's top kept for reuse before it is trimmed [bytes] (twice the mmap
#: threshold, as glibc's own dynamic rule keeps it).
TRIM_THRESHOLD_BYTES = 2 * MMAP_THRESHOLD_BYTES

_applied = False


def keep_freed_memory() -> bool:
    """Raise glibc's mmap and trim thresholds for this process (once); True if they are set
    (now or before), False where the C library is not glibc or ``VVLP_SUMO_MALLOC=default``."""
    global _applied
    if _applied:
        return True
    if os.environ.get("VVLP_SUMO_MALLOC", "").lower() == "default" or platform.libc_ver()[0] != "glibc":
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    _applied = bool(mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)) and bool(
        mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES)
    )
    return _applied
