"""One BLAS thread in the package's own programs (vvlp_sumo.blas_threads): the command and a
study's forkserver set it before numpy loads; a user's own setting wins; a library import
leaves the environment alone."""

import os
import subprocess
import sys

import pytest

PROBE = """
import os, sys
import {module}
print(os.environ.get("OPENBLAS_NUM_THREADS"), "numpy" in sys.modules)
"""


def threads_seen(module: str, **env) -> list[str]:
    base = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    r = subprocess.run(
        [sys.executable, "-c", PROBE.format(module=module)],
        capture_output=True,
        text=True,
        check=True,
        env={**base, **env},
    )
    return r.stdout.split()


@pytest.mark.parametrize("module", ["vvlp_sumo.__main__", "vvlp_sumo.study.worker_preload"])
def test_the_command_and_the_study_workers_ask_for_one_blas_thread(module):
    assert threads_seen(module) == ["1", "True"]  # (numpy among what it loads)
    assert threads_seen(module, OPENBLAS_NUM_THREADS="4") == ["4", "True"]


def test_importing_the_package_as_a_library_leaves_the_setting_alone():
    assert threads_seen("vvlp_sumo.study.driver") == ["None", "True"]
