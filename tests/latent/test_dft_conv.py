from __future__ import annotations

import pytest
import torch
import torch.nn.functional as F

from bmi.latent.dft_conv import (
    conv1d_at,
    conv1d_taps,
    dft_conv1d,
    dft_conv1d_inference,
    dft_size,
    kernel_spectrum,
)


def tm(x: torch.Tensor) -> torch.Tensor:
    return x.permute(2, 0, 1)


@pytest.mark.parametrize(("c_in", "c_out", "length"), [(3, 5, 11), (8, 16, 51), (27, 4, 7)])
def test_equals_conv1d_forward_and_backward(c_in: int, c_out: int, length: int) -> None:
    torch.manual_seed(0)
    x = torch.randn(4, c_in, length, dtype=torch.float64, requires_grad=True)
    w = torch.randn(c_out, c_in, length, dtype=torch.float64, requires_grad=True)
    b = torch.randn(c_out, dtype=torch.float64, requires_grad=True)
    fast = dft_conv1d(tm(x), w, b).permute(1, 2, 0)
    ref = F.conv1d(x, w, b, padding=(length - 1) // 2)
    assert torch.allclose(fast, ref, atol=1e-10)
    g = torch.randn_like(ref)
    grads = torch.autograd.grad(fast, (x, w, b), g), torch.autograd.grad(ref, (x, w, b), g)
    for a, r in zip(*grads, strict=True):
        assert torch.allclose(a, r, atol=1e-9)


def test_gradcheck() -> None:
    torch.manual_seed(1)
    args = (torch.randn(9, 2, 3, dtype=torch.float64, requires_grad=True),
            torch.randn(4, 3, 9, dtype=torch.float64, requires_grad=True),
            torch.randn(4, dtype=torch.float64, requires_grad=True))
    assert torch.autograd.gradcheck(dft_conv1d, args)


def test_dft_size_avoids_aliasing() -> None:
    assert dft_size(51, 51) == 76
    assert dft_size(9, 9) == 13


@pytest.mark.parametrize("n_fft", [70, 75])
def test_a_smaller_dft_would_alias(n_fft: int, monkeypatch) -> None:
    """The size bound is tight: below L + P the circular convolution wraps around."""
    from bmi.latent import dft_conv

    monkeypatch.setattr(dft_conv, "dft_size", lambda length, kernel: n_fft)
    dft_conv._matrices.cache_clear()
    torch.manual_seed(3)
    x, w = torch.randn(2, 3, 51, dtype=torch.float64), torch.randn(4, 3, 51, dtype=torch.float64)
    try:
        fast = dft_conv.dft_conv1d(tm(x), w, None).permute(1, 2, 0)
        assert not torch.allclose(fast, F.conv1d(x, w, padding=25), atol=1e-6)
    finally:
        dft_conv._matrices.cache_clear()


@pytest.mark.parametrize("index", [0, 7, 25, 40, 50])
def test_conv1d_at_is_that_column(index: int) -> None:
    torch.manual_seed(2)
    x, w, b = torch.randn(5, 6, 51), torch.randn(7, 6, 51), torch.randn(7)
    full = F.conv1d(x, w, b, padding=25)
    assert torch.allclose(conv1d_at(tm(x), w, b, index), full[..., index], atol=1e-4)
    with pytest.raises(ValueError, match="outside a window of 51"):
        conv1d_at(tm(x), w, b, 51)


@pytest.mark.parametrize(("c_in", "c_out", "length", "bias"),
                         [(3, 5, 11, True), (8, 16, 51, True), (27, 4, 7, False)])
def test_inference_path_equals_conv1d(c_in: int, c_out: int, length: int, bias: bool) -> None:
    torch.manual_seed(4)
    x = torch.randn(4, c_in, length, dtype=torch.float64)
    w = torch.randn(c_out, c_in, length, dtype=torch.float64)
    b = torch.randn(c_out, dtype=torch.float64) if bias else None
    with torch.no_grad():
        fast = dft_conv1d_inference(tm(x), w, b, kernel_spectrum(w, length))
        unspecified = dft_conv1d_inference(tm(x), w, b)  # the spectrum computed inside
    ref = F.conv1d(x, w, b, padding=(length - 1) // 2)
    assert fast.shape == (length, 4, c_out)
    assert torch.allclose(fast.permute(1, 2, 0), ref, atol=1e-10)
    assert torch.equal(unspecified, fast)


def test_inference_path_refuses_tensors_that_need_gradients() -> None:
    x = torch.randn(7, 2, 3, requires_grad=True)
    w = torch.randn(4, 3, 7)
    with pytest.raises(RuntimeError, match="no backward: use dft_conv1d"):
        dft_conv1d_inference(x, w, None, kernel_spectrum(w, 7))
    with torch.no_grad(), pytest.raises(ValueError, match="odd kernel size"):
        dft_conv1d_inference(x, torch.randn(4, 3, 6), None)


@pytest.mark.parametrize(("index", "taps"), [(0, 26), (25, 51), (50, 26), (40, 36)])
def test_conv1d_taps_are_the_positions_in_range(index: int, taps: int) -> None:
    torch.manual_seed(5)
    x, w, b = torch.randn(5, 6, 51), torch.randn(7, 6, 51), torch.randn(7)
    t = conv1d_taps(w, 51, index)
    assert t.shape == (taps, 6, 7) and t.is_contiguous()
    assert torch.equal(conv1d_at(tm(x), w, b, index, t), conv1d_at(tm(x), w, b, index))
    with pytest.raises(ValueError, match="outside a window of 51"):
        conv1d_taps(w, 51, -1)


def test_even_kernel_is_refused() -> None:
    with pytest.raises(ValueError, match="odd kernel"):
        dft_conv1d(torch.randn(4, 1, 1), torch.randn(1, 1, 4), None)
