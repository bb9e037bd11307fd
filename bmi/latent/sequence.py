"""Reference sequences from latent parameters: the latent dynamics of paper sec. 4.2.

A reference holds (f, a, b) fixed and advances its phase by ``f dt`` per policy step,
wrapped to [-0.5, 0.5) (FLD's convention); its target state at a step is the target
frame (``PeriodicAutoencoder.target_frame``) of the window decoded at the current
phase. The tracking environment steps its references with these functions, and
evaluation decodes whole sequences with them, so both see the same targets.
"""

from __future__ import annotations

import torch

from bmi.latent.checkpoint import LatentCheckpoint
from bmi.latent.model import LatentParams


def advance_phase(phase: torch.Tensor, frequency: torch.Tensor, dt: float) -> torch.Tensor:
    """``phase + f dt``, wrapped to [-0.5, 0.5). Shapes ``(..., c)``."""
    return torch.remainder(phase + frequency * dt + 0.5, 1.0) - 0.5


def wrap_phase(phase: torch.Tensor) -> torch.Tensor:
    """``phase`` wrapped to [-0.5, 0.5)."""
    return torch.remainder(phase + 0.5, 1.0) - 0.5


@torch.inference_mode()
def decode_targets(checkpoint: LatentCheckpoint, params: LatentParams) -> torch.Tensor:
    """Target states (de-normalised) of latent parameters ``4 x (B, c)``. Shape ``(B, d)``."""
    out = checkpoint.model.decode_target(params.phase, params.frequency, params.amplitude,
                                         params.offset)
    return checkpoint.denormalize(out)


@torch.inference_mode()
def decode_frames(checkpoint: LatentCheckpoint, params: LatentParams,
                  after_target: tuple[int, ...]) -> torch.Tensor:
    """The target frame and the frames ``after_target`` (offsets from it) of each decoded
    window, de-normalised. Shape ``4 x (B, c) -> (B, 1 + len(after_target), d)``; frame 0
    is ``decode_targets``' target, to the bit.

    Frame ``k`` after the target approximates the reference ``k`` policy steps ahead
    (``phase + k f dt`` shifts the window's sinusoids by ``k`` frames and the decoder is a
    convolution, but its padding's edges differ): on the cpu profile's trained SCAE model,
    over 512 buffer windows, frames 1, 2, 3 after the target lay a mean 0.016, 0.025,
    0.031 rad per joint from the targets decoded 1, 2, 3 steps ahead, which lay 0.057,
    0.113, 0.167 rad from the target. It costs one more output position of the last
    layer, where decoding ahead costs a whole decode.
    """
    model = checkpoint.model
    frames = (model.target_frame, *(model.target_frame + k for k in after_target))
    if max(frames) >= model.window or min(frames) < 0:
        raise ValueError(f"frames {after_target} after the target frame {model.target_frame} "
                         f"leave a window of {model.window}")
    out = model.decode_frames(params.phase, params.frequency, params.amplitude,
                              params.offset, frames)
    return checkpoint.denormalize(out)


def phase_sequence(phase: torch.Tensor, frequency: torch.Tensor, steps: int,
                   dt: float) -> torch.Tensor:
    """The phases of ``steps`` consecutive steps from ``phase``. ``(E, c) -> (E, T, c)``.

    Advanced one step at a time with ``advance_phase``, exactly as the environment does.
    """
    out = [wrap_phase(phase)]
    for _ in range(steps - 1):
        out.append(advance_phase(out[-1], frequency, dt))
    return torch.stack(out, dim=1)


def decode_sequences(checkpoint: LatentCheckpoint, start: LatentParams, steps: int, dt: float,
                     chunk: int = 8192) -> torch.Tensor:
    """The target states of ``steps`` steps of each reference. ``4 x (E, c) -> (E, T, d)``.

    Step t's target is decoded at the phase reached after t advances, the target an
    environment restarted on ``start`` shows at its step t.
    """
    start = LatentParams(*(x.to(checkpoint.device) for x in start))  # the decoder's device
    phases = phase_sequence(start.phase, start.frequency, steps, dt)  # (E, T, c)
    e, t, c = phases.shape

    def expand(x: torch.Tensor) -> torch.Tensor:
        return x[:, None].expand(e, t, c).reshape(-1, c)

    flat = LatentParams(phases.reshape(-1, c), expand(start.frequency),
                        expand(start.amplitude), expand(start.offset))
    out = [decode_targets(checkpoint, LatentParams(*(x[i:i + chunk] for x in flat)))
           for i in range(0, e * t, chunk)]
    return torch.cat(out).view(e, t, -1)
