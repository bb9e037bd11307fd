import platform

import torch

from bmi.perf import tune_allocator


def test_tune_allocator_is_idempotent_and_harmless() -> None:
    first = tune_allocator()
    assert tune_allocator() is first
    if platform.system() == "Linux" and platform.libc_ver()[0] == "glibc":
        assert first is True
    x = torch.randn(64, 1024, 1024)  # a 256 MiB block is still allocated and freed fine
    assert float(x.square().mean()) > 0
    del x
