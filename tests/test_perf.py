"""bmi.perf.tune_allocator: large blocks come from the heap and are kept, not re-mapped."""

from __future__ import annotations

import platform
import subprocess
import sys

import pytest

_PROBE = """
import sys
import numpy as np
from bmi.perf import tune_allocator
if sys.argv[1] == "tuned":
    assert tune_allocator() is True
x = np.ones(256 * 2**20 // 8)  # a 256 MiB block
big_maps = heap = 0
for line in open("/proc/self/maps"):
    fields = line.split()
    lo, hi = (int(v, 16) for v in fields[0].split("-"))
    if len(fields) > 5 and fields[5] == "[heap]":
        heap += hi - lo
    elif len(fields) == 5 and hi - lo >= 256 * 2**20:
        big_maps += 1
print(heap >= 256 * 2**20, big_maps > 0, float(x.sum()) == x.size)
"""


def _probe(mode: str) -> str:
    run = subprocess.run([sys.executable, "-c", _PROBE, mode], capture_output=True, text=True,
                         timeout=60)
    assert run.returncode == 0, run.stderr
    return run.stdout.strip()


@pytest.mark.skipif(platform.system() != "Linux" or platform.libc_ver()[0] != "glibc",
                    reason="mallopt and /proc/self/maps: Linux with glibc")
def test_large_blocks_move_from_own_mappings_to_the_heap() -> None:
    # glibc's default: a 256 MiB block gets an anonymous mapping of its own (unmapped and
    # faulted in again on every free / allocate); tuned: it is carved from the heap
    assert _probe("plain") == "False True True"
    assert _probe("tuned") == "True False True"
