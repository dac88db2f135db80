"""vvlp_sumo.allocator: freed arrays reused instead of faulted in afresh (glibc only)."""

import os
import platform
import subprocess
import sys

import pytest

CHILD = """
import resource, sys
import numpy as np
from vvlp_sumo.allocator import keep_freed_memory
applied = keep_freed_memory()
def cycle():  # a 40 MB array (above glibc's largest dynamic mmap threshold, 32 MB), touched, freed
    a = np.empty(5_000_000)
    a[:] = 1.0
    del a
cycle()
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(10):
    cycle()
print(applied, resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""


def run_child(**env) -> tuple[bool, int]:
    out = subprocess.run(
        [sys.executable, "-c", CHILD], capture_output=True, text=True, check=True, env={**os.environ, **env}
    ).stdout.split()
    return out[0] == "True", int(out[1])


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="the setting is glibc's")
def test_freed_arrays_are_reused_without_page_faults():
    applied, faults = run_child()
    default_applied, default_faults = run_child(VVLP_SUMO_MALLOC="default")
    assert applied and not default_applied
    # the default allocator maps each cycle's array afresh: at least one fault per page, even
    # where numpy asks for 2 MB transparent huge pages
    fresh = 10 * 40e6 / 2**21
    assert default_faults >= fresh
    assert faults < 0.1 * fresh  # kept: the same pages every cycle
