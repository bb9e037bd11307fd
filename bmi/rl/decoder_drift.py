"""How far fine-tuning moves what the references ask for: the decoded kick and jump.

``DecoderDrift`` measures, on a fixed set of kick and jump references (the evaluation's
rows of the latent buffer), the decoded references' kick time, kick height, kicking-foot
peak and jump time (``bmi.latent.fidelity.decoded_metrics``, the numbers of Table 1's
``decoded_*`` rows), and the decodings' distance from the original decoder on fixed
latent samples (``decoding_distance``). The fine-tuning loop calls it every
``finetune.drift_interval`` outer iterations.
"""

from __future__ import annotations

import copy

import torch

from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import LatentCheckpoint
from bmi.latent.fidelity import decoded_metrics
from bmi.rl.bmi_decoder import decoding_distance
from bmi.robot.kinematics import load_model

DRIFT_FIGURES = {"kick": ("kick_time_pct", "kick_height", "kick_foot_peak"),
                 "jump": ("jump_time_pct",)}
"""Motion -> the decoded figures logged as ``drift/<motion>/<figure>``."""


class DecoderDrift:
    """A drift hook for ``run_bmi``: ``drift(latent) -> {"drift/...": value}``.

    ``feet``: motion -> kicking foot (0 left, 1 right) of the motions in
    ``DRIFT_FIGURES`` the buffer has (others are skipped); ``samples``: 4 x ``(B, c)``
    latent samples for the distance from ``original`` (copied: the original stays fixed).
    """

    def __init__(self, original: LatentCheckpoint, buffer: LatentBuffer, feet: dict[str, int],
                 episodes: int, steps: int, dt: float, kick_height: float, jump_height: float,
                 samples: tuple[torch.Tensor, ...]) -> None:
        self.original = copy.deepcopy(original)
        self.buffer, self.episodes, self.steps, self.dt = buffer, episodes, steps, dt
        self.kick_height, self.jump_height = kick_height, jump_height
        self.feet = {m: f for m, f in feet.items()
                     if m in DRIFT_FIGURES and m in buffer.motion_names}
        self.samples = samples
        self.model = load_model()

    @torch.no_grad()
    def __call__(self, latent: LatentCheckpoint) -> dict[str, float]:
        decoded = decoded_metrics(self.model, latent, self.buffer, self.feet, self.episodes,
                                  self.steps, self.dt, self.kick_height, self.jump_height)
        out = {f"drift/{motion}/{key}": decoded[motion][key]
               for motion in self.feet for key in DRIFT_FIGURES[motion]}
        distance = decoding_distance(self.original, latent, self.samples)
        out["drift/motion_distance"] = distance["motion"]
        out["drift/latent_distance"] = distance["latent"]
        return out
