"""Process-wide performance settings, applied explicitly by the programs that need them.

``tune_allocator``: glibc serves every allocation above 32 MiB with a fresh ``mmap`` and
unmaps it on free, so each training step of the latent model page-faults and zeroes
hundreds of megabytes of activations anew. Keeping large blocks in the heap
(``M_MMAP_MAX = 0``) and not trimming it (``M_TRIM_THRESHOLD``) lets them be reused:
measured here at batch 256, N = 50, training went from about 20 to 35 windows/s. The
cost is that the process keeps its peak memory until it exits. No-op without glibc.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools

_M_TRIM_THRESHOLD = -1
_M_MMAP_MAX = -4


@functools.cache
def tune_allocator() -> bool:
    """Keep freed large blocks for reuse; return whether the setting took effect."""
    name = ctypes.util.find_library("c")
    if name is None:
        return False
    try:
        libc = ctypes.CDLL(name)
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    ok_mmap = mallopt(_M_MMAP_MAX, 0) == 1
    ok_trim = mallopt(_M_TRIM_THRESHOLD, 2**31 - 1) == 1
    return ok_mmap and ok_trim
