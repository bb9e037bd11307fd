"""'Same' 1-D convolution as matrix products in the frequency domain, equal to ``nn.Conv1d``.

The autoencoder's convolutions have kernel size K equal to the window length L (51)
and zero padding P = (K - 1) / 2, so every output sees almost the whole window: a direct
convolution costs C_out * C_in * L * K multiply-adds. In the frequency domain of a DFT of
size M >= L + P (76 for L = K = 51) the circular convolution equals the linear one on
every output position, and the channel mixing is one complex C_in x C_out product per
frequency bin: about 4 * C_out * C_in * (M / 2 + 1) multiply-adds, 17x fewer for L = 51.

Activations are kept **time-major**, ``(L, B, C)``. Then the forward DFT of every
channel of every window is a matrix product ``D (F, L) @ x (L, B * C)`` (real and
imaginary parts), the
mixing is four batched products over the F bins, and the inverse DFT (cropped to the L
outputs) is two more matrix products. Everything is a GEMM: no FFT calls, no layout
copies, and autograd's backward of a GEMM is GEMMs again. On a 2-core CPU this trains
about 4x and decodes about 6x faster than ``nn.Conv1d`` (``benchmarks/latent.py``).

Without autograd (the environment's decode) ``dft_conv1d_inference`` computes the same in
fewer, larger products: the real and imaginary DFT matrices stacked, so each DFT is one
GEMM, and the frequency-domain products written into one preallocated buffer.
"""

from __future__ import annotations

import functools
import math

import torch


def dft_size(length: int, kernel: int) -> int:
    """Smallest DFT size at which the circular convolution does not alias: L + P.

    The DFTs are matrix products, so any size is as fast as any other.
    """
    return length + (kernel - 1) // 2


@functools.lru_cache(maxsize=32)
def _matrices(length: int, kernel: int, dtype: torch.dtype, device: str
              ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """Forward DFT ``D_r, D_i (F, L)`` and cropped inverse ``E_r, E_i (L, F)``."""
    # normal tensors even when first asked for under inference mode: the cache is shared
    # with training, and autograd refuses inference tensors
    with torch.inference_mode(False):
        m, pad = dft_size(length, kernel), (kernel - 1) // 2
        bins = m // 2 + 1
        f = torch.arange(bins, dtype=torch.float64)
        angle = 2 * math.pi * f[:, None] * torch.arange(length, dtype=torch.float64) / m
        fwd_r, fwd_i = torch.cos(angle), -torch.sin(angle)
        weight = torch.full((bins,), 2.0, dtype=torch.float64)  # Hermitian symmetry
        weight[0] = 1.0
        if m % 2 == 0:
            weight[-1] = 1.0
        angle = 2 * math.pi * (torch.arange(length, dtype=torch.float64)[:, None] + pad) * f / m
        inv_r, inv_i = weight * torch.cos(angle) / m, -weight * torch.sin(angle) / m
        return tuple(t.to(dtype=dtype, device=device).contiguous()  # type: ignore[return-value]
                     for t in (fwd_r, fwd_i, inv_r, inv_i))


@functools.lru_cache(maxsize=32)
def _stacked_matrices(length: int, kernel: int, dtype: torch.dtype, device: str
                      ) -> tuple[torch.Tensor, torch.Tensor]:
    """Forward ``[D_r; D_i] (2F, L)`` and cropped inverse ``[E_r, E_i] (L, 2F)``."""
    with torch.inference_mode(False):
        fwd_r, fwd_i, inv_r, inv_i = _matrices(length, kernel, dtype, device)
        return torch.cat([fwd_r, fwd_i]).contiguous(), torch.cat([inv_r, inv_i], 1).contiguous()


def kernel_spectrum(weight: torch.Tensor, length: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Real and imaginary spectra of a Conv1d weight for windows of ``length``.

    Shape: ``(C_out, C_in, K) -> 2 x (F, C_in, C_out)``. Differentiable.
    """
    m = dft_size(length, weight.shape[-1])
    spec = torch.fft.rfft(weight.flip(-1), n=m).permute(2, 1, 0)
    return spec.real.contiguous(), spec.imag.contiguous()


def dft_conv1d(x: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor | None,
               spectrum: tuple[torch.Tensor, torch.Tensor] | None = None) -> torch.Tensor:
    """``F.conv1d(x, weight, bias, padding=(K - 1) // 2)`` in time-major layout.

    Shape: ``x (L, B, C_in)``, ``weight (C_out, C_in, K)`` (odd K) -> ``(L, B, C_out)``.
    ``spectrum`` may pass a precomputed ``kernel_spectrum(weight, L)``.
    """
    length, batch, c_in = x.shape
    kernel, c_out = weight.shape[-1], weight.shape[0]
    if kernel % 2 != 1:
        raise ValueError("dft_conv1d needs an odd kernel size")
    fwd_r, fwd_i, inv_r, inv_i = _matrices(length, kernel, x.dtype, str(x.device))
    s_r, s_i = spectrum if spectrum is not None else kernel_spectrum(weight, length)
    bins = s_r.shape[0]
    flat = x.reshape(length, batch * c_in)
    x_r = (fwd_r @ flat).view(bins, batch, c_in)  # two products, not one split in two:
    x_i = (fwd_i @ flat).view(bins, batch, c_in)  # the split's backward zero-fills and copies
    # accumulated in place: an out-of-place baddbmm / addmm first copies its summand into
    # a new tensor, a full pass over the activations; the products' backward needs their
    # inputs only, so autograd allows it
    y_r = torch.bmm(x_r, s_r).baddbmm_(x_i, s_i, alpha=-1.0)  # Re(X S)
    y_i = torch.bmm(x_r, s_i).baddbmm_(x_i, s_r)  # Im(X S)
    if bias is not None:  # a constant lives in the DC bin alone: B * C adds, not L * B * C
        y_r[0] += bias * (length + (kernel - 1) // 2)
    y = (inv_r @ y_r.view(bins, batch * c_out)).addmm_(inv_i, y_i.view(bins, batch * c_out))
    return y.view(length, batch, c_out)


def dft_conv1d_inference(x: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor | None,
                         spectrum: tuple[torch.Tensor, torch.Tensor] | None = None
                         ) -> torch.Tensor:
    """``dft_conv1d`` without autograd: the same function in fewer, larger products.

    Each DFT is one product with the stacked real and imaginary matrices (a GEMM of
    inner size 2F instead of two of F, and no second pass of the inverse over its
    output); the frequency-domain products go into one preallocated ``(2, F, B, C_out)``
    buffer. Arguments and shapes as ``dft_conv1d``'s. Refuses tensors that need
    gradients (it writes in place).
    """
    length, batch, c_in = x.shape
    kernel = weight.shape[-1]
    if kernel % 2 != 1:
        raise ValueError("dft_conv1d_inference needs an odd kernel size")
    s_r, s_i = spectrum if spectrum is not None else kernel_spectrum(weight, length)
    if torch.is_grad_enabled() and (x.requires_grad or s_r.requires_grad):
        raise RuntimeError("dft_conv1d_inference has no backward: use dft_conv1d")
    bins, c_out = s_r.shape[0], s_r.shape[2]
    fwd, inv = _stacked_matrices(length, kernel, x.dtype, str(x.device))
    spec = (fwd @ x.reshape(length, batch * c_in)).view(2, bins, batch, c_in)
    y = torch.empty(2, bins, batch, c_out, dtype=x.dtype, device=x.device)
    torch.bmm(spec[0], s_r, out=y[0]).baddbmm_(spec[1], s_i, alpha=-1.0)  # Re(X S)
    torch.bmm(spec[0], s_i, out=y[1]).baddbmm_(spec[1], s_r)  # Im(X S)
    if bias is not None:
        y[0, 0] += bias * dft_size(length, kernel)
    return (inv @ y.view(2 * bins, batch * c_out)).view(length, batch, c_out)


def conv1d_taps(weight: torch.Tensor, length: int, index: int) -> torch.Tensor:
    """The kernel taps that output position ``index`` of a window of ``length`` applies.

    Output t sees inputs t - P .. t + P that lie in the window, through kernel taps
    k = P - t + (input index). Shape: ``weight (C_out, C_in, K)`` -> ``(T, C_in, C_out)``,
    one ``C_in x C_out`` matrix per input position in the window's range, contiguous.
    """
    pad = (weight.shape[-1] - 1) // 2
    if not 0 <= index < length:
        raise ValueError(f"output position {index} is outside a window of {length}")
    lo, hi = max(0, index - pad), min(length, index + pad + 1)
    return weight[..., lo - index + pad: hi - index + pad].permute(2, 1, 0).contiguous()


def conv1d_at(x: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor | None,
              index: int, taps: torch.Tensor | None = None) -> torch.Tensor:
    """One output position ``index`` of the same-padded convolution, time-major input.

    Shape: ``x (L, B, C_in)``, ``weight (C_out, C_in, K)`` -> ``(B, C_out)``. ``taps``
    may pass a precomputed ``conv1d_taps(weight, L, index)``.
    """
    length, pad = x.shape[0], (weight.shape[-1] - 1) // 2
    if taps is None:
        taps = conv1d_taps(weight, length, index)
    lo = max(0, index - pad)
    # one product per input position, summed: no batch-major copy of the whole input
    y = torch.bmm(x[lo:lo + len(taps)], taps).sum(0)
    return y if bias is None else y + bias
