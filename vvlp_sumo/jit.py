"""Compiled kernels over rows: numba's ``njit`` with the project's settings.

Used where a numpy formulation spends its time on temporaries rather than arithmetic: iterative
per-row solvers (fused Gauss-Newton), ragged candidate loops (occlusion), per-element Newton
inverses (QRX) and the per-link and per-row passes of the pair stage (budgets, measurements,
closed forms, bounds). A kernel is the implementation, not a second copy of a numpy one; its
inputs and outputs are plain arrays with the same units and frames as the surrounding module
says. Transcendental functions of whole arrays stay numpy operations where numpy's are SIMD
(arctan2, log10: 4-8 ns per value here against 25-50 ns for a compiled scalar call).

Settings: ``cache=True`` (compiled once per machine, then loaded from ``__pycache__``, or numba's
user-wide cache where the package folder is read-only); no ``fastmath``, so NaN and infinity keep
IEEE semantics, which the reason codes rely on; numpy's error model (a division by zero gives
an infinity or NaN, as numpy's arrays do, instead of raising).

numba invalidates a cached kernel when its own source file changes, not when a helper it
inlined from another module does; :func:`refresh_kernel_cache` therefore drops the package's
cached kernels whenever any of its source files changed (run on import, before any kernel is
compiled or loaded).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

PACKAGE_ROOT = Path(__file__).resolve().parent
#: the digest of the package's sources the cached kernels were compiled from
STAMP_NAME = "kernels.sha256"


def refresh_kernel_cache(root: Path = PACKAGE_ROOT) -> bool:
    """Delete numba's cache files (``__pycache__/*.nbi``, ``*.nbc``) under ``root`` when the
    digest of its ``.py`` sources differs from the one recorded beside them; record the new one.
    Returns whether the cache was dropped. A read-only tree is left as it is."""
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    stamp = root / "__pycache__" / STAMP_NAME
    try:
        if stamp.read_text() == digest.hexdigest():
            return False
    except OSError:
        pass
    try:
        for pattern in ("*.nbi", "*.nbc"):
            for cached in root.rglob(f"__pycache__/{pattern}"):
                cached.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        partial = stamp.with_name(f"{STAMP_NAME}.{os.getpid()}")
        partial.write_text(digest.hexdigest())
        partial.replace(stamp)  # atomic: concurrent importers see an old or a new digest
    except OSError:
        return False
    return True


refresh_kernel_cache()


def kernel(fn):
    """Compile ``fn`` in nopython mode with the project's settings (see module docstring)."""
    return numba.njit(cache=True, nogil=True, error_model="numpy")(fn)


def inline_kernel(fn):
    """:func:`kernel` for a small per-element helper that other kernels call: inlined into each
    caller (a compiled call passes its arrays with reference counting, ~60 ns per call)."""
    return numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")(fn)
