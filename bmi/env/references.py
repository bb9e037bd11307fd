"""Reference motions from latent parameters (paper sec. 4.2).

At reset an environment draws one buffer row's (f, a, b) and an initial phase uniform in
[-0.5, 0.5) per channel. Each policy step advances the phase by ``f * dt`` (wrapped to
[-0.5, 0.5), FLD's convention); the window ``a sin(2 pi (f t + phase)) + b`` is decoded
with the trained decoder, de-normalised, and its last state is the target.
"""

from __future__ import annotations

import torch

from bmi.errors import BmiError
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import LatentCheckpoint


class LatentReferences:
    """Latent parameters of ``num_envs`` environments. Param shapes ``(N, c)``.

    Args:
        checkpoint: the latent model whose decoder makes the references (eval mode).
        buffer: latent parameters encoded by that model's encoder.
        num_envs: N.
        dt: policy step, s.
    """

    def __init__(self, checkpoint: LatentCheckpoint, buffer: LatentBuffer, num_envs: int,
                 dt: float, device: str = "cpu") -> None:
        model = checkpoint.model
        if buffer.encoder_digest != model.encoder_digest():
            raise BmiError("the latent buffer was encoded by another model (encoder digests "
                           f"{buffer.encoder_digest[:12]} and {model.encoder_digest()[:12]} "
                           "differ): pass the buffer built from this checkpoint")
        c = model.latent_channels
        if buffer.params.frequency.shape[1:] != (c,):
            raise BmiError(f"the latent buffer has {buffer.params.frequency.shape[1]} channels, "
                           f"the model {c}")
        self.checkpoint, self.buffer = checkpoint, buffer
        self.num_envs, self.dt, self.device = num_envs, dt, device
        self.channels = c
        theta = buffer.theta().to(device)
        self._theta = theta
        self.theta_mean = theta.mean(0)
        self.theta_std = theta.std(0).clamp_min(1e-6)
        self.row_pool = torch.arange(len(theta), device=device)
        self.phase = torch.zeros(num_envs, c, device=device)
        self.frequency = torch.zeros(num_envs, c, device=device)
        self.amplitude = torch.zeros(num_envs, c, device=device)
        self.offset = torch.zeros(num_envs, c, device=device)
        self.row = torch.zeros(num_envs, dtype=torch.long, device=device)

    def restrict(self, rows: torch.Tensor | None) -> None:
        """Draw future samples from these buffer rows only (None: all rows)."""
        if rows is None:
            self.row_pool = torch.arange(len(self._theta), device=self.device)
        elif len(rows) == 0:
            raise BmiError("cannot restrict the references to an empty set of buffer rows")
        else:
            self.row_pool = rows.to(self.device)

    def sample(self, env_ids: torch.Tensor, generator: torch.Generator) -> None:
        """New (f, a, b) from random buffer rows and uniform phases for ``env_ids``."""
        n = len(env_ids)
        if n == 0:
            return
        pick = torch.randint(len(self.row_pool), (n,), generator=generator, device=self.device)
        rows = self.row_pool[pick]
        c = self.channels
        theta = self._theta[rows]
        self.row[env_ids] = rows
        self.frequency[env_ids] = theta[:, :c]
        self.amplitude[env_ids] = theta[:, c:2 * c]
        self.offset[env_ids] = theta[:, 2 * c:]
        self.phase[env_ids] = torch.rand(n, c, generator=generator, device=self.device) - 0.5

    def assign(self, env_ids: torch.Tensor, rows: torch.Tensor, phase: torch.Tensor) -> None:
        """Set ``env_ids`` to buffer ``rows``' (f, a, b) and ``phase (n, c)`` (wrapped)."""
        c = self.channels
        rows = rows.to(self.device)
        theta = self._theta[rows]
        self.row[env_ids] = rows
        self.frequency[env_ids] = theta[:, :c]
        self.amplitude[env_ids] = theta[:, c:2 * c]
        self.offset[env_ids] = theta[:, 2 * c:]
        self.phase[env_ids] = torch.remainder(phase.to(self.device) + 0.5, 1.0) - 0.5

    def advance(self) -> None:
        """phase += f dt, wrapped to [-0.5, 0.5)."""
        self.phase = torch.remainder(self.phase + self.frequency * self.dt + 0.5, 1.0) - 0.5

    @torch.inference_mode()
    def decode(self) -> torch.Tensor:
        """The target states at the current phases, de-normalised. Shape ``(N, 27)``."""
        model = self.checkpoint.model
        out = model.decode_last(self.phase, self.frequency, self.amplitude, self.offset)
        return self.checkpoint.denormalize(out)

    def normalized_theta(self) -> torch.Tensor:
        """(f, a, b) standardised with the buffer's statistics. Shape ``(N, 3c)``."""
        theta = torch.cat([self.frequency, self.amplitude, self.offset], dim=1)
        return (theta - self.theta_mean) / self.theta_std
