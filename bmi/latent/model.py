"""The periodic autoencoder of FLD, which SCAE shares (paper appendix, architecture table).

A window of H normalised latent states ``x (B, d, H)`` is encoded by three same-padded
convolutions (kernel H, BN + ELU after each) to ``z (B, c, H)``. An FFT of each channel
gives frequency ``f``, amplitude ``a`` and offset ``b``; a per-channel Linear(H, 2) + BN
and atan2 give the phase ``phi`` (in periods). The sinusoid
``z_hat = a sin(2 pi (f T + phi)) + b`` over the window's time stamps T is decoded by
three convolutions (BN + ELU after the first two) back to ``(B, d, H)``.

Conventions: ``f`` is in Hz (FFT bin k of an H-sample window at step dt is k / (H dt));
FLD uses the bin index k itself, which makes its phase advance f dt per step about 2 %
off for H = 51. The last decoder layer has no BN or ELU, as in FLD's code (the paper's
table lists them, but an ELU there would bound every normalised state below by -1).

Every convolution is computed in the frequency domain as matrix products
(``bmi.latent.dft_conv``): the same function as ``nn.Conv1d``, several times faster on
a CPU. Internally activations are time-major, ``(H, B, C)``; the public methods take and
return the channels-first shapes of ``nn.Conv1d``. ``decode_target`` decodes only the
window's target frame (``target_frame``), which is all the tracking environment uses.

Target frame. The paper takes the last state of a decoded window as the reference
state. With same-padded kernel-51 convolutions the last frame sees only half a window
of context and is the worst-reconstructed frame of the window (on the trained cpu
model: leg-joint amplitude 0.64x the data's on jump at the last frame, 0.88x at the
middle one); ``target_frame`` chooses the frame, the last (the paper's) by default.
"""

from __future__ import annotations

import hashlib
import itertools
import math
from typing import NamedTuple

import torch
import torch.nn.functional as F
from torch import nn

from bmi.latent.dft_conv import (
    conv1d_at,
    conv1d_taps,
    dft_conv1d,
    dft_conv1d_inference,
    kernel_spectrum,
)


class LatentParams(NamedTuple):
    """Latent parameters per channel. Each shape: ``(B, c)``."""

    phase: torch.Tensor
    frequency: torch.Tensor
    amplitude: torch.Tensor
    offset: torch.Tensor


class ForwardResult(NamedTuple):
    """Output of ``PeriodicAutoencoder.forward`` with ``horizon`` N (or K offsets)."""

    prediction: torch.Tensor  # (N + 1, B, d, H) decoded windows t .. t + N
    latent: torch.Tensor  # (B, c, H) encoder output z_t
    signal: torch.Tensor  # (N + 1, B, c, H) sinusoids z_hat'_{t+i} that were decoded
    params: LatentParams  # at t


def _conv(c_in: int, c_out: int, window: int) -> nn.Conv1d:
    return nn.Conv1d(c_in, c_out, window, padding=(window - 1) // 2)


class PeriodicAutoencoder(nn.Module):
    """FLD/SCAE autoencoder with frequency-domain convolutions.

    Args:
        state_dim: d, the state size (27).
        window: H, the window length (odd; 51).
        latent_channels: c (8).
        encoder_channels: hidden sizes of the encoder ([64, 64]).
        decoder_channels: hidden sizes of the decoder ([64, 64]).
        dt: time step between frames in seconds (0.02).
        target_frame: the window frame that is the reference state (default: the last).
    """

    def __init__(self, state_dim: int, window: int, latent_channels: int,
                 encoder_channels: list[int] | tuple[int, ...],
                 decoder_channels: list[int] | tuple[int, ...], dt: float,
                 target_frame: int | None = None) -> None:
        super().__init__()
        self.state_dim, self.window, self.latent_channels, self.dt = (
            state_dim, window, latent_channels, dt)
        self.target_frame = window - 1 if target_frame is None else target_frame
        if not 0 <= self.target_frame < window:
            raise ValueError(f"target frame {target_frame} is outside a window of {window}")
        enc = [state_dim, *encoder_channels, latent_channels]
        dec = [latent_channels, *decoder_channels, state_dim]
        self.encoder_convs = nn.ModuleList(_conv(i, o, window) for i, o in itertools.pairwise(enc))
        self.encoder_norms = nn.ModuleList(nn.BatchNorm1d(o) for o in enc[1:])
        self.phase_weight = nn.Parameter(torch.empty(latent_channels, 2, window))
        self.phase_bias = nn.Parameter(torch.empty(latent_channels, 2))
        self.phase_norm = nn.BatchNorm1d(2 * latent_channels)
        self.decoder_convs = nn.ModuleList(_conv(i, o, window) for i, o in itertools.pairwise(dec))
        self.decoder_norms = nn.ModuleList(nn.BatchNorm1d(o) for o in dec[1:-1])
        bound = 1.0 / math.sqrt(window)  # nn.Linear's default initialisation
        nn.init.uniform_(self.phase_weight, -bound, bound)
        nn.init.uniform_(self.phase_bias, -bound, bound)
        half = (window - 1) / 2
        self.register_buffer("time", torch.linspace(-half * dt, half * dt, window),
                             persistent=False)
        self.register_buffer("freqs", torch.fft.rfftfreq(window, d=dt)[1:], persistent=False)
        self._decode_cache: tuple[tuple[int, ...], list] | None = None

    # ------------------------------------------------------------------ time-major core
    def _encode(self, x: torch.Tensor, update_stats: bool = True) -> torch.Tensor:
        """Shape: ``(H, B, d) -> (H, B, c)``."""
        h = x
        for conv, norm in zip(self.encoder_convs, self.encoder_norms, strict=True):
            h = F.elu(_norm(norm, dft_conv1d(h, conv.weight, conv.bias), update_stats))
        return h

    def _params(self, z: torch.Tensor, update_stats: bool = True) -> LatentParams:
        """Shape: ``(H, B, c) -> 4 x (B, c)``."""
        spectrum = torch.fft.rfft(z, dim=0)
        power = spectrum[1:].abs().square()
        total = power.sum(0)
        frequency = (power * self.freqs[:, None, None]).sum(0) / total.clamp_min(1e-12)
        amplitude = 2.0 * total.sqrt() / self.window
        offset = spectrum.real[0] / self.window
        shift = torch.einsum("hbc,ckh->bck", z, self.phase_weight) + self.phase_bias
        shift = _batch_norm(self.phase_norm, shift.flatten(1), update_stats).view_as(shift)
        phase = torch.atan2(shift[..., 1], shift[..., 0]) / (2.0 * math.pi)
        return LatentParams(phase, frequency, amplitude, offset)

    def _signal(self, phase: torch.Tensor, frequency: torch.Tensor, amplitude: torch.Tensor,
                offset: torch.Tensor) -> torch.Tensor:
        """Shape: ``4 x (..., c) -> (H, ..., c)``."""
        time = self.time.view(-1, *([1] * phase.dim()))
        return amplitude * torch.sin(2.0 * math.pi * (frequency * time + phase)) + offset

    def _decode(self, z: torch.Tensor) -> torch.Tensor:
        """Shape: ``(H, B, c) -> (H, B, d)``."""
        h = z
        for conv, norm in zip(self.decoder_convs[:-1], self.decoder_norms, strict=True):
            h = F.elu(_norm(norm, dft_conv1d(h, conv.weight, conv.bias), True))
        last = self.decoder_convs[-1]
        return dft_conv1d(h, last.weight, last.bias)

    # ------------------------------------------------------------------ public API
    def encode(self, x: torch.Tensor, update_stats: bool = True) -> torch.Tensor:
        """Conv encoder. Shape: ``(B, d, H) -> (B, c, H)``.

        ``update_stats=False`` normalises with batch statistics in training mode without
        updating the running averages (used when re-encoding decoded windows).
        """
        return self._encode(x.permute(2, 0, 1), update_stats).permute(1, 2, 0)

    def latent_params(self, z: torch.Tensor, update_stats: bool = True) -> LatentParams:
        """FFT parameters and phase of each channel. Shape: ``(B, c, H) -> 4 x (B, c)``."""
        return self._params(z.permute(2, 0, 1), update_stats)

    def signal(self, phase: torch.Tensor, frequency: torch.Tensor, amplitude: torch.Tensor,
               offset: torch.Tensor) -> torch.Tensor:
        """Sinusoidal latent reconstruction. Shape: ``4 x (..., c) -> (..., c, H)``."""
        return self._signal(phase, frequency, amplitude, offset).movedim(0, -1)

    def decode(self, z: torch.Tensor) -> torch.Tensor:
        """Conv decoder. Shape: ``(B, c, H) -> (B, d, H)``."""
        return self._decode(z.permute(2, 0, 1)).permute(1, 2, 0)

    def decode_target(self, phase: torch.Tensor, frequency: torch.Tensor,
                      amplitude: torch.Tensor, offset: torch.Tensor) -> torch.Tensor:
        """Target frame of each decoded window, normalised. Shape: ``4 x (B, c) -> (B, d)``.

        ``decode_frames`` at the target frame alone.
        """
        return self.decode_frames(phase, frequency, amplitude, offset,
                                  (self.target_frame,))[:, 0]

    def decode_frames(self, phase: torch.Tensor, frequency: torch.Tensor,
                      amplitude: torch.Tensor, offset: torch.Tensor,
                      frames: tuple[int, ...]) -> torch.Tensor:
        """Frames ``frames`` (window indexes) of each decoded window, normalised.
        Shape: ``4 x (B, c) -> (B, len(frames), d)``.

        In eval mode the decoder's batch norms are folded into the convolutions and the
        last layer computes the asked frames only; without autograd the folded kernel
        spectra and the target frame's taps are cached until a parameter changes, and the
        convolutions are ``dft_conv1d_inference``. In training mode this is
        ``decode(...)[..., frames]``.
        """
        z = self._signal(phase, frequency, amplitude, offset)  # (H, B, c)
        if self.training:
            return self._decode(z)[list(frames)].transpose(0, 1)
        layers = self._folded_decoder()
        conv = dft_conv1d if torch.is_grad_enabled() else dft_conv1d_inference
        h = z
        for weight, bias, spectrum in layers[:-1]:
            h = F.elu(conv(h, weight, bias, spectrum), inplace=True)
        weight, bias, taps = layers[-1]
        return torch.stack([conv1d_at(h, weight, bias, frame,
                                      taps if frame == self.target_frame else None)
                            for frame in frames], dim=1)

    def _folded_decoder(self) -> list:
        cacheable = not torch.is_grad_enabled()
        tensors = (*self.decoder_convs.parameters(), *self.decoder_norms.parameters(),
                   *self.decoder_norms.buffers())
        key = (*(t._version for t in tensors), *(id(t) for t in tensors))
        if cacheable and self._decode_cache is not None and self._decode_cache[0] == key:
            return self._decode_cache[1]
        layers = []
        for conv, norm in zip(self.decoder_convs[:-1], self.decoder_norms, strict=True):
            scale = norm.weight / torch.sqrt(norm.running_var + norm.eps)
            weight = conv.weight * scale[:, None, None]
            bias = (conv.bias - norm.running_mean) * scale + norm.bias
            layers.append((weight, bias, kernel_spectrum(weight, self.window)))
        last = self.decoder_convs[-1]
        layers.append((last.weight, last.bias,
                       conv1d_taps(last.weight, self.window, self.target_frame)))
        if cacheable:
            self._decode_cache = (key, layers)
        return layers

    def encoder_digest(self) -> str:
        """SHA-256 of the encoder's parameters and statistics (everything but the decoder).

        Latent parameters are a function of these alone, so a latent buffer is valid for
        any model with the same digest, a fine-tuned decoder included.
        """
        digest = hashlib.sha256()
        for name, value in sorted(self.state_dict().items()):
            if not name.startswith("decoder_"):
                digest.update(name.encode())
                digest.update(value.detach().cpu().contiguous().numpy().tobytes())
        return digest.hexdigest()

    def forward(self, x: torch.Tensor, horizon: int | torch.Tensor = 0) -> ForwardResult:
        """Encode window t and decode the predicted windows t + i, i = 0 .. horizon.

        ``horizon`` may instead be a 1-D tensor of the offsets i to decode. The phase of
        window t + i is ``phi + i f dt``; f, a, b are held (FLD's multi-step prediction).
        Shape: ``x (B, d, H)``; see ``ForwardResult`` (whose tensors are views of
        time-major results; their first dimension follows the offsets).
        """
        batch = x.shape[0]
        offsets = (torch.arange(horizon + 1, device=x.device) if isinstance(horizon, int)
                   else horizon.to(x.device))
        z = self._encode(x.permute(2, 0, 1))
        params = self._params(z)
        steps = offsets.to(x.dtype).view(-1, 1, 1)
        phases = params.phase + params.frequency * self.dt * steps  # (K, B, c)
        signal = self._signal(phases, params.frequency, params.amplitude, params.offset)
        k = len(offsets)
        pred = self._decode(signal.reshape(self.window, k * batch, -1))
        pred = pred.view(self.window, k, batch, self.state_dim)
        return ForwardResult(pred.permute(1, 2, 3, 0), z.permute(1, 2, 0),
                             signal.permute(1, 2, 3, 0), params)

    def reencode(self, prediction: torch.Tensor) -> torch.Tensor:
        """z_hat_bar: decoded windows encoded again and rebuilt as sinusoids.

        Batch-norm running statistics are not updated by this pass.
        Shape: ``(N + 1, B, d, H) -> (N + 1, B, c, H)``.
        """
        steps, batch = prediction.shape[:2]
        windows = prediction.permute(3, 0, 1, 2).reshape(self.window, steps * batch, -1)
        z = self._encode(windows, update_stats=False)
        rebuilt = self._signal(*self._params(z, update_stats=False))  # (H, N+1 * B, c)
        return rebuilt.view(self.window, steps, batch, -1).permute(1, 2, 3, 0)


def _norm(norm: nn.BatchNorm1d, h: torch.Tensor, update_stats: bool) -> torch.Tensor:
    """Batch norm of a time-major activation ``(H, B, C)`` (statistics over H and B)."""
    return _batch_norm(norm, h.reshape(-1, h.shape[-1]), update_stats).view_as(h)


def _batch_norm(norm: nn.BatchNorm1d, x: torch.Tensor, update_stats: bool) -> torch.Tensor:
    if update_stats or not norm.training:
        return norm(x)
    return F.batch_norm(x, None, None, norm.weight, norm.bias, True, 0.0, norm.eps)
