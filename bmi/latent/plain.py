"""A plain ``nn.Conv1d`` version of the autoencoder, laid out like FLD's code.

It is the yardstick for ``PeriodicAutoencoder``: the benchmark (``benchmarks/latent.py``)
times both, and the tests check that they compute the same function with the same
weights (``PlainPeriodicAutoencoder.from_fast``). Nothing in the pipeline uses it.
"""

from __future__ import annotations

import itertools
import math

import torch
import torch.nn.functional as F
from torch import nn

from bmi.latent.model import ForwardResult, LatentParams, PeriodicAutoencoder


def _seq(channels: list[int], window: int, final_act: bool) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i, (c_in, c_out) in enumerate(itertools.pairwise(channels)):
        layers.append(nn.Conv1d(c_in, c_out, window, padding=(window - 1) // 2))
        if final_act or i < len(channels) - 2:
            layers += [nn.BatchNorm1d(c_out), nn.ELU()]
    return nn.Sequential(*layers)


def _no_stats(seq: nn.Sequential, x: torch.Tensor) -> torch.Tensor:
    """Run ``seq``; in training mode its batch norms use batch statistics, unrecorded."""
    for module in seq:
        if isinstance(module, nn.BatchNorm1d) and module.training:
            x = F.batch_norm(x, None, None, module.weight, module.bias, True, 0.0, module.eps)
        else:
            x = module(x)
    return x


class PlainPeriodicAutoencoder(nn.Module):
    """Same architecture and function as ``PeriodicAutoencoder``, with ``nn.Conv1d``."""

    def __init__(self, state_dim: int, window: int, latent_channels: int,
                 encoder_channels: list[int], decoder_channels: list[int], dt: float,
                 target_frame: int | None = None) -> None:
        super().__init__()
        self.window, self.latent_channels, self.dt = window, latent_channels, dt
        self.target_frame = window - 1 if target_frame is None else target_frame
        self.encoder = _seq([state_dim, *encoder_channels, latent_channels], window, True)
        self.phase_encoder = nn.ModuleList(
            nn.Sequential(nn.Linear(window, 2), nn.BatchNorm1d(2)) for _ in range(latent_channels)
        )
        self.decoder = _seq([latent_channels, *decoder_channels, state_dim], window, False)
        half = (window - 1) / 2
        self.register_buffer("time", torch.linspace(-half * dt, half * dt, window))
        self.register_buffer("freqs", torch.fft.rfftfreq(window, d=dt)[1:])

    def _params(self, z: torch.Tensor, update_stats: bool) -> LatentParams:
        """FFT parameters and phase of the latent curves ``z (B, c, H)``."""
        rfft = torch.fft.rfft(z, dim=2)
        power = torch.square(rfft.abs()[:, :, 1:])
        frequency = torch.sum(self.freqs * power, dim=2) / torch.sum(power, dim=2).clamp_min(1e-12)
        amplitude = 2 * torch.sqrt(torch.sum(power, dim=2)) / self.window
        offset = rfft.real[:, :, 0] / self.window
        run = (lambda enc, v: enc(v)) if update_stats else _no_stats
        phase = torch.stack([
            torch.atan2(s[:, 1], s[:, 0]) / (2 * math.pi)
            for s in (run(enc, z[:, i, :]) for i, enc in enumerate(self.phase_encoder))
        ], dim=1)
        return LatentParams(phase, frequency, amplitude, offset)

    def _signal(self, phase: torch.Tensor, frequency: torch.Tensor, amplitude: torch.Tensor,
                offset: torch.Tensor) -> torch.Tensor:
        """Shape: ``4 x (..., c) -> (..., c, H)``."""
        arg = frequency[..., None] * self.time + phase[..., None]
        return amplitude[..., None] * torch.sin(2 * math.pi * arg) + offset[..., None]

    def forward(self, x: torch.Tensor, horizon: int | torch.Tensor = 0) -> ForwardResult:
        """As ``PeriodicAutoencoder.forward``: ``horizon`` is N (windows 0 .. N) or a 1-D
        tensor of the offsets to decode. Shape: ``x (B, d, H)`` -> prediction
        ``(K, B, d, H)``."""
        offsets = (torch.arange(horizon + 1, device=x.device) if isinstance(horizon, int)
                   else horizon.to(x.device))
        z = self.encoder(x)
        p = self._params(z, update_stats=True)
        steps = offsets.to(x.dtype).view(-1, 1, 1)
        phases = p.phase.unsqueeze(0) + p.frequency.unsqueeze(0) * self.dt * steps
        signal = self._signal(phases, p.frequency, p.amplitude, p.offset)
        pred = self.decoder(signal.flatten(0, 1)).view(len(offsets), *x.shape)
        return ForwardResult(pred, z, signal, p)

    def decode_target(self, phase: torch.Tensor, frequency: torch.Tensor,
                      amplitude: torch.Tensor, offset: torch.Tensor) -> torch.Tensor:
        """Decode whole windows and keep the target frame. Shape: ``4 x (B, c) -> (B, d)``."""
        signal = self._signal(phase, frequency, amplitude, offset)
        return self.decoder(signal)[..., self.target_frame]

    def reencode(self, prediction: torch.Tensor) -> torch.Tensor:
        """Decoded windows encoded again and rebuilt as sinusoids, without updating BN stats.

        Shape: ``(N + 1, B, d, H) -> (N + 1, B, c, H)``.
        """
        steps, batch = prediction.shape[:2]
        z = _no_stats(self.encoder, prediction.flatten(0, 1))
        signal = self._signal(*self._params(z, update_stats=False))
        return signal.view(steps, batch, *signal.shape[1:])

    @staticmethod
    def from_fast(fast: PeriodicAutoencoder) -> PlainPeriodicAutoencoder:
        """A plain model holding exact copies of ``fast``'s weights and BN statistics."""
        enc = [c.out_channels for c in fast.encoder_convs]
        dec = [c.out_channels for c in fast.decoder_convs]
        plain = PlainPeriodicAutoencoder(fast.state_dim, fast.window, fast.latent_channels,
                                         enc[:-1], dec[:-1], fast.dt, fast.target_frame)
        convs = [m for m in plain.encoder if isinstance(m, nn.Conv1d)]
        norms = [m for m in plain.encoder if isinstance(m, nn.BatchNorm1d)]
        for dst, src in zip(convs + norms, [*fast.encoder_convs, *fast.encoder_norms], strict=True):
            dst.load_state_dict(src.state_dict())
        convs = [m for m in plain.decoder if isinstance(m, nn.Conv1d)]
        norms = [m for m in plain.decoder if isinstance(m, nn.BatchNorm1d)]
        for dst, src in zip(convs + norms, [*fast.decoder_convs, *fast.decoder_norms], strict=True):
            dst.load_state_dict(src.state_dict())
        with torch.no_grad():
            for c, seq in enumerate(plain.phase_encoder):
                linear, norm = seq[0], seq[1]
                linear.weight.copy_(fast.phase_weight[c])
                linear.bias.copy_(fast.phase_bias[c])
                sl = slice(2 * c, 2 * c + 2)
                norm.weight.copy_(fast.phase_norm.weight[sl])
                norm.bias.copy_(fast.phase_norm.bias[sl])
                norm.running_mean.copy_(fast.phase_norm.running_mean[sl])
                norm.running_var.copy_(fast.phase_norm.running_var[sl])
                norm.num_batches_tracked.copy_(fast.phase_norm.num_batches_tracked)
        plain.train(fast.training)
        return plain
