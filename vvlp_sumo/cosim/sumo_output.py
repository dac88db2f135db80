"""SUMO's own output: its C++ core writes to file descriptors 1 and 2 directly, past Python's
``sys.stdout`` and ``sys.stderr``, so catching it means moving those descriptors."""

from __future__ import annotations

import contextlib
import os
import sys


@contextlib.contextmanager
def redirected(fds: tuple[int, ...], target):
    """Send what this process writes to the file descriptors ``fds`` (1, 2) into the open binary
    file ``target`` while inside; restored afterwards, Python's buffers flushed on both sides."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(fd) for fd in fds]
    for fd in fds:
        os.dup2(target.fileno(), fd)
    try:
        yield
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        for fd, copy in zip(fds, saved):
            os.dup2(copy, fd)
            os.close(copy)
