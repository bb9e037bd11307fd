"""'Same' 1-D convolution through the FFT, numerically equal to ``nn.Conv1d``.

The autoencoder's convolutions have kernel size K equal to the window length L (51)
and zero padding P = (K - 1) / 2, so every output sees almost the whole window: a direct
convolution costs C_out * C_in * L * K multiply-adds. In the frequency domain the same
layer is one small complex matrix product per frequency bin: with an FFT of size
M >= L + P (80 for L = K = 51) the circular convolution equals the linear one on every
output position, and the layer costs about 4 * C_out * C_in * (M / 2 + 1) real
multiply-adds: 16x fewer for L = 51, before the (cheap) transforms.

The backward pass is written out (``_FFTConv1d``) so that it is FFT products too:
the input gradient is the same-padded convolution of the output gradient with the
transposed kernel, ``W[o, i, k] -> W[i, o, K - 1 - k]``, and the weight gradient is the
cross-correlation ``sum_b sum_t gy[b, o, t] x[b, i, t + k - P]``, both alias-free at
the same FFT size. Autograd through complex FFTs would instead copy and zero-fill large
complex tensors.
"""

from __future__ import annotations

import torch

_FAST_SIZES = sorted(
    2**a * 3**b * 5**c for a in range(12) for b in range(7) for c in range(5)
    if 2**a * 3**b * 5**c <= 1 << 14
)


def fft_size(length: int, kernel: int) -> int:
    """Smallest 5-smooth FFT size at which the circular convolution does not alias."""
    need = length + (kernel - 1) // 2
    return next(n for n in _FAST_SIZES if n >= need)


def weight_spectrum(weight: torch.Tensor, n_fft: int) -> torch.Tensor:
    """Spectrum of a Conv1d weight, laid out for ``fft_conv1d``.

    Shape: ``(C_out, C_in, K) -> (n_fft // 2 + 1, C_in, C_out)``, complex.
    """
    return torch.fft.rfft(weight.flip(-1), n=n_fft).permute(2, 1, 0).contiguous()


def _spectrum_of(x: torch.Tensor, n_fft: int) -> torch.Tensor:
    """Shape: ``(B, C, L) -> (n_fft // 2 + 1, B, C)``, complex, contiguous."""
    return torch.fft.rfft(x, n=n_fft).permute(2, 0, 1).contiguous()


def _signal_of(y_f: torch.Tensor, n_fft: int, start: int, length: int) -> torch.Tensor:
    """Inverse of ``_spectrum_of``, cropped. Shape: ``(F, B, C) -> (B, C, length)``."""
    return torch.fft.irfft(y_f.permute(1, 2, 0).contiguous(), n=n_fft)[..., start:start + length]


class _FFTConv1d(torch.autograd.Function):
    @staticmethod
    def forward(ctx, x: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor | None,
                spectrum: torch.Tensor | None) -> torch.Tensor:
        length, kernel = x.shape[-1], weight.shape[-1]
        pad, n_fft = (kernel - 1) // 2, fft_size(x.shape[-1], kernel)
        if spectrum is None:
            spectrum = weight_spectrum(weight, n_fft)
        x_f = _spectrum_of(x, n_fft)  # (F, B, C_in)
        y_f = torch.bmm(x_f, spectrum)  # (F, B, C_out)
        if bias is not None:  # a constant offset lives in the DC bin alone
            y_f[0] += bias.to(y_f.dtype) * n_fft
        ctx.save_for_backward(x_f, weight)
        ctx.meta = (length, pad, n_fft, bias is not None)
        return _signal_of(y_f, n_fft, pad, length)

    @staticmethod
    def backward(ctx, grad_y: torch.Tensor):  # type: ignore[override]
        x_f, weight = ctx.saved_tensors
        length, pad, n_fft, has_bias = ctx.meta
        gy_f = _spectrum_of(grad_y, n_fft)  # (F, B, C_out)
        grad_x = grad_w = grad_b = None
        if ctx.needs_input_grad[0]:
            # conv with W[i, o, K-1-k]; its weight_spectrum is rfft(W) laid out (F, C_out, C_in)
            s_t = torch.fft.rfft(weight, n=n_fft).permute(2, 0, 1).contiguous()
            grad_x = _signal_of(torch.bmm(gy_f, s_t), n_fft, pad, length)
        if ctx.needs_input_grad[1]:
            corr_f = torch.bmm(gy_f.transpose(1, 2).conj().resolve_conj(), x_f)  # (F, O, I)
            corr = torch.fft.irfft(corr_f.permute(1, 2, 0).contiguous(), n=n_fft)  # lags mod M
            grad_w = torch.cat([corr[..., n_fft - pad:], corr[..., : pad + 1]], dim=-1)
        if has_bias and ctx.needs_input_grad[2]:
            grad_b = grad_y.sum(dim=(0, 2))
        return grad_x, grad_w, grad_b, None


def fft_conv1d(x: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor | None,
               spectrum: torch.Tensor | None = None) -> torch.Tensor:
    """``F.conv1d(x, weight, bias, padding=(K - 1) // 2)`` for odd K, through the FFT.

    Shape: ``x (B, C_in, L)``, ``weight (C_out, C_in, K)`` -> ``(B, C_out, L)``.
    ``spectrum`` may pass a precomputed ``weight_spectrum(weight, fft_size(L, K))``; it is
    then treated as a constant (no gradient reaches ``weight`` through it).
    """
    if weight.shape[-1] % 2 != 1:
        raise ValueError("fft_conv1d needs an odd kernel size")
    if spectrum is not None and torch.is_grad_enabled() and weight.requires_grad:
        raise ValueError("a precomputed spectrum is only for inference")
    return _FFTConv1d.apply(x, weight, bias, spectrum)


def conv1d_last(x: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor | None) -> torch.Tensor:
    """Only the last output position of the same-padded convolution.

    Output t = L - 1 sees inputs L - 1 - P .. L - 1 through kernel taps 0 .. P.
    Shape: ``x (B, C_in, L)``, ``weight (C_out, C_in, K)`` -> ``(B, C_out)``.
    """
    pad = (weight.shape[-1] - 1) // 2
    tail = x[..., x.shape[-1] - 1 - pad:]  # (B, C_in, P + 1)
    taps = weight[..., : pad + 1]  # (C_out, C_in, P + 1)
    y = tail.flatten(1) @ taps.flatten(1).T
    return y if bias is None else y + bias
