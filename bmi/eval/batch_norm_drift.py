"""How far the decoder's batch-norm statistics alone move its decodings (issue 39).

BMI's official decoder update runs the decoder's batch norms in train mode, so every
minibatch also moves their running statistics (an EMA, momentum 0.1) towards the
minibatch's own. ``batch_norm_drift`` isolates that: it runs train-mode forward passes of
the decoder on minibatches drawn from some motions' latent samples, without any weight
update, and measures after each requested number of passes how far the decodings of every
motion moved from the original decoder's (``bmi.rl.bmi_decoder.decoding_distance``).
"""

from __future__ import annotations

import copy

import torch

from bmi.errors import BmiError
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import LatentCheckpoint
from bmi.rl.bmi_decoder import decoding_distance, freeze_all_but_decoder, set_decoder_batch_norm


def _params(buffer: LatentBuffer, rows: torch.Tensor) -> tuple[torch.Tensor, ...]:
    """The latent parameters (phase, frequency, amplitude, offset) of ``rows``."""
    return tuple(x[rows] for x in buffer.params)


def motion_rows(buffer: LatentBuffer, motions: list[str]) -> torch.Tensor:
    """The buffer rows of ``motions`` (every row for ``["all"]``). Shape ``(R,)``."""
    if motions == ["all"]:
        return torch.arange(len(buffer.motion_id))
    unknown = [m for m in motions if m not in buffer.motion_names]
    if unknown:
        raise BmiError(f"motion(s) {', '.join(unknown)} not in the buffer (it has "
                       f"{', '.join(buffer.motion_names)})")
    ids = torch.tensor([buffer.motion_names.index(m) for m in motions])
    return torch.isin(buffer.motion_id, ids).nonzero().flatten()


@torch.no_grad()
def batch_norm_drift(checkpoint: LatentCheckpoint, buffer: LatentBuffer, source: list[str],
                     passes: list[int], batch: int, samples_per_motion: int = 256,
                     seed: int = 0) -> list[dict[str, float | int | str]]:
    """One row per entry of ``passes`` (ascending): after that many train-mode passes on
    minibatches of ``batch`` rows drawn from ``source``'s windows, the decodings' motion and
    latent distance from the original's on ``samples_per_motion`` windows of each motion
    (``<motion>/motion``) and on all of them together (``all/motion``, ``all/latent``)."""
    if passes != sorted(passes) or not passes or passes[0] < 1:
        raise BmiError(f"passes must be ascending counts >= 1, got {passes}")
    generator = torch.Generator().manual_seed(seed)
    tuned = copy.deepcopy(checkpoint)
    freeze_all_but_decoder(tuned.model)
    draw_from = motion_rows(buffer, source)
    probes = {m: motion_rows(buffer, [m])[:samples_per_motion] for m in buffer.motion_names}
    every = torch.cat(list(probes.values()))
    rows, done = [], 0
    for target in passes:
        while done < target:
            pick = draw_from[torch.randint(len(draw_from), (batch,), generator=generator)]
            set_decoder_batch_norm(tuned.model, "train")
            tuned.model.decode(tuned.model.signal(*_params(buffer, pick)))
            set_decoder_batch_norm(tuned.model, "eval")
            done += 1
        total = decoding_distance(checkpoint, tuned, _params(buffer, every))
        row: dict[str, float | int | str] = {"source": "+".join(source), "passes": target,
                                             "all/motion": total["motion"],
                                             "all/latent": total["latent"]}
        for motion, picked in probes.items():
            row[f"{motion}/motion"] = decoding_distance(checkpoint, tuned,
                                                        _params(buffer, picked))["motion"]
        rows.append(row)
    return rows
