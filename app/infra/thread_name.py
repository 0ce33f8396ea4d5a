"""Name the calling thread in the kernel (Linux: /proc/PID/task/TID/comm), so `top -H`,
`ps -L` and a test reading /proc can tell dualhoist's threads apart: Python 3.11 keeps a
thread's name to itself."""

from __future__ import annotations

import ctypes
import ctypes.util
import sys

PR_SET_NAME = 15  # linux/prctl.h
COMM_MAX = 15  # the kernel keeps 15 bytes of a thread's name


def name_this_thread(name: str) -> None:
    """Best effort: elsewhere than Linux, or without libc, nothing happens."""
    if not sys.platform.startswith("linux"):
        return
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        libc.prctl(PR_SET_NAME, name.encode()[:COMM_MAX], 0, 0, 0)
    except (OSError, AttributeError):
        pass
