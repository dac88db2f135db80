"""Suite-wide checks: every run folder a test writes under pytest's temporary folders is
scanned after the test for the invariant of tests/table_checks.py (reason OK means finite
truth, estimate, error and bound); a violation fails the test that wrote or changed it."""

from pathlib import Path

import pytest
from table_checks import check_run_folder

_seen: dict[Path, float] = {}  # run folder -> manifest mtime when it was last checked


@pytest.fixture(autouse=True)
def written_tables_hold_the_invariant(tmp_path_factory):
    yield
    bad = {}
    for manifest in tmp_path_factory.getbasetemp().rglob("manifest.json"):
        run_dir = manifest.parent
        try:
            stamp = manifest.stat().st_mtime
        except OSError:
            continue
        if _seen.get(run_dir) == stamp:
            continue
        _seen[run_dir] = stamp
        found = check_run_folder(run_dir)
        if found:
            bad[str(run_dir)] = found
    assert not bad, f"rows with reason OK but a non-finite value (column: count): {bad}"
