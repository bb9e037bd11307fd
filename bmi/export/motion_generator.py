"""The motion generator of a BMI policy as one module: latent parameters -> target.

A policy's observation needs the reference it tracks: the latent phase dynamics
(``phase += f dt``, wrapped to [-0.5, 0.5)) and the decoded target state. This module is
that half of the controller, built from a latent checkpoint, for ONNX export.
"""

from __future__ import annotations

import copy
import math

import torch
import torch.nn.functional as F
from torch import nn

from bmi.latent.checkpoint import LatentCheckpoint
from bmi.latent.dft_conv import conv1d_at, dft_conv1d


class MotionGenerator(nn.Module):
    """The decoded target of latent parameters, and the phase one policy step later.

    Inputs, each ``(B, c)`` float32: ``phase``, ``frequency`` (Hz), ``amplitude``,
    ``offset``. Outputs: ``target (B, 27)``, the de-normalised target state at ``phase``
    (the environment's ``LatentReferences.decode``), and ``next_phase (B, c)``, the phase
    after one policy step of ``dt`` s (``LatentReferences.advance``; ``y - floor(y)``
    with ``y = phase + f dt + 0.5`` is ``torch.remainder(y, 1)`` to the bit); with frames
    ``after_target`` (the policy's observed reference frames), ``reference (B, F, 27)``,
    those frames of the same window (``bmi.latent.sequence.decode_frames``).
    """

    input_names = ("phase", "frequency", "amplitude", "offset")

    def __init__(self, checkpoint: LatentCheckpoint, dt: float,
                 after_target: tuple[int, ...] = ()) -> None:
        super().__init__()
        self.after_target = tuple(after_target)
        self.output_names = ("target", "next_phase") + (("reference",) if after_target
                                                        else ())
        model = copy.deepcopy(checkpoint.model).cpu().eval()
        self.register_buffer("time", model.time.detach().clone())  # (H,) the window's, s
        self.register_buffer("mean", checkpoint.mean.detach().cpu().clone())
        self.register_buffer("std", checkpoint.std.detach().cpu().clone())
        self.dt, self.target_frame = dt, model.target_frame
        self.channels = model.latent_channels
        with torch.no_grad():  # the decoder with its batch norms folded, as buffers
            layers = model._folded_decoder()
        self._hidden = len(layers) - 1
        for k, (weight, bias, spectrum) in enumerate(layers[:-1]):
            self.register_buffer(f"weight{k}", weight.detach().clone())
            self.register_buffer(f"bias{k}", bias.detach().clone())
            self.register_buffer(f"spectrum{k}_re", spectrum[0].detach().clone())
            self.register_buffer(f"spectrum{k}_im", spectrum[1].detach().clone())
        weight, bias, _ = layers[-1]  # the last layer computes the target frame only
        self.register_buffer(f"weight{self._hidden}", weight.detach().clone())
        self.register_buffer(f"bias{self._hidden}", bias.detach().clone())
        self.eval()

    def forward(self, phase: torch.Tensor, frequency: torch.Tensor, amplitude: torch.Tensor,
                offset: torch.Tensor) -> tuple[torch.Tensor, ...]:
        """``PeriodicAutoencoder.decode_frames`` in eval mode, de-normalised, and the
        phase advance."""
        time = self.time.view(-1, 1, 1)  # the latent curves over the window, (H, B, c)
        h = amplitude * torch.sin(2.0 * math.pi * (frequency * time + phase)) + offset
        for k in range(self._hidden):
            spectrum = (getattr(self, f"spectrum{k}_re"), getattr(self, f"spectrum{k}_im"))
            h = F.elu(dft_conv1d(h, getattr(self, f"weight{k}"), getattr(self, f"bias{k}"),
                                 spectrum))
        k = self._hidden
        weight, bias = getattr(self, f"weight{k}"), getattr(self, f"bias{k}")
        target = conv1d_at(h, weight, bias, self.target_frame)
        y = phase + frequency * self.dt + 0.5
        out = (target * self.std + self.mean, y - torch.floor(y) - 0.5)
        if not self.after_target:
            return out
        frames = torch.stack([conv1d_at(h, weight, bias, self.target_frame + j)
                              for j in self.after_target], dim=1)
        return (*out, frames * self.std + self.mean)

    def dummy_inputs(self) -> tuple[torch.Tensor, ...]:
        """One robot's inputs (export is for one robot: batch 1)."""
        c = self.channels
        return (torch.zeros(1, c), torch.ones(1, c), torch.ones(1, c), torch.zeros(1, c))
