"""Reference motions from latent parameters (paper sec. 4.2).

At reset an environment is assigned one buffer row's (f, a, b) and an initial phase per
channel (``bmi.env.sampling`` draws them). Each policy step advances the phase by
``f * dt`` (wrapped to [-0.5, 0.5), FLD's convention; ``bmi.latent.sequence``); the
window ``a sin(2 pi (f t + phase)) + b`` is decoded with the trained decoder,
de-normalised, and its last state is the target.
"""

from __future__ import annotations

import torch

from bmi.errors import BmiError
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import LatentCheckpoint
from bmi.latent.model import LatentParams
from bmi.latent.sequence import advance_phase, decode_frames, decode_targets, wrap_phase


class LatentReferences:
    """Latent parameters of ``num_envs`` environments. Param shapes ``(N, c)``.

    Args:
        checkpoint: the latent model whose decoder makes the references (eval mode).
        buffer: latent parameters encoded by that model's encoder.
        num_envs: N.
        dt: policy step, s.
        normalization: the buffer whose (f, a, b) statistics standardise the observed
            parameters (default ``buffer``): the one the policy was trained on, when
            ``buffer`` holds other motions (unseen ones, encoded by the same encoder).
    """

    def __init__(self, checkpoint: LatentCheckpoint, buffer: LatentBuffer, num_envs: int,
                 dt: float, device: str = "cpu",
                 normalization: LatentBuffer | None = None) -> None:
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
        self._theta = buffer.theta().to(device)
        if normalization is not None and normalization.encoder_digest != buffer.encoder_digest:
            raise BmiError("the normalisation buffer was encoded by another model than the "
                           "references' buffer")
        theta = (normalization or buffer).theta().to(device)
        self.theta_mean = theta.mean(0)
        self.theta_std = theta.std(0).clamp_min(1e-6)
        self.phase = torch.zeros(num_envs, c, device=device)
        self.frequency = torch.zeros(num_envs, c, device=device)
        self.amplitude = torch.zeros(num_envs, c, device=device)
        self.offset = torch.zeros(num_envs, c, device=device)
        self.row = torch.zeros(num_envs, dtype=torch.long, device=device)

    def assign(self, env_ids: torch.Tensor, rows: torch.Tensor, phase: torch.Tensor) -> None:
        """Set ``env_ids`` to buffer ``rows``' (f, a, b) and ``phase (n, c)`` (wrapped)."""
        c = self.channels
        rows = rows.to(self.device)
        theta = self._theta[rows]
        self.row[env_ids] = rows
        self.frequency[env_ids] = theta[:, :c]
        self.amplitude[env_ids] = theta[:, c:2 * c]
        self.offset[env_ids] = theta[:, 2 * c:]
        self.phase[env_ids] = wrap_phase(phase.to(self.device))

    def advance(self) -> None:
        """phase += f dt, wrapped to [-0.5, 0.5)."""
        self.phase = advance_phase(self.phase, self.frequency, self.dt)

    def decode(self) -> torch.Tensor:
        """The target states at the current phases, de-normalised. Shape ``(N, 27)``."""
        return decode_targets(self.checkpoint, LatentParams(self.phase, self.frequency,
                                                            self.amplitude, self.offset))

    def decode_frames(self, after_target: tuple[int, ...]) -> torch.Tensor:
        """The target and the frames ``after_target`` of the decoded windows, de-normalised
        (``bmi.latent.sequence.decode_frames``). Shape ``(N, 1 + len(after_target), 27)``."""
        return decode_frames(self.checkpoint, self._params(), after_target)

    def _params(self) -> LatentParams:
        return LatentParams(self.phase, self.frequency, self.amplitude, self.offset)

    def normalized_theta(self) -> torch.Tensor:
        """(f, a, b) standardised with the normalisation buffer's statistics. Shape ``(N, 3c)``."""
        theta = torch.cat([self.frequency, self.amplitude, self.offset], dim=1)
        return (theta - self.theta_mean) / self.theta_std
