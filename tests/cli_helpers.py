"""Running the CLI as a user does (a subprocess) and checking its one-line errors."""

import subprocess
import sys
import time


def cli(*args, **kw):
    """``python -m vvlp_sumo ARGS`` with its output captured."""
    return subprocess.run([sys.executable, "-m", "vvlp_sumo", *args], capture_output=True, text=True, **kw)


def one_line_error(r, needle):
    """Exit code 2 and one line on stderr that holds ``needle``, no traceback."""
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in r.stderr, r.stderr


def spawn(*args, **kw):
    """``python -m vvlp_sumo ARGS`` started in the background (to be signalled), output discarded
    unless ``stdout`` / ``stderr`` are given."""
    kw.setdefault("stdout", subprocess.DEVNULL)
    kw.setdefault("stderr", subprocess.DEVNULL)
    return subprocess.Popen([sys.executable, "-m", "vvlp_sumo", *args], **kw)


def wait_for_parts(out, n: int = 2, timeout_s: float = 120.0, poll_s: float = 0.1, table: str = "estimates") -> None:
    """Wait until a running run in ``out`` has written ``n`` parts of ``table`` (or the timeout)."""
    deadline = time.time() + timeout_s
    while time.time() < deadline and len(list((out / table).glob("part-*.parquet"))) < n:
        time.sleep(poll_s)
