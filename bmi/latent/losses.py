"""FLD's multi-step prediction loss and SCAE's latent-reconstruction term (paper eqs. 4, 6).

For a group of N + H consecutive normalised states, window i (i = 0 .. N) is
``tau_{t+i} = group[:, i : i + H]``. The model encodes window 0 only and predicts every
window from the propagated phase. Per window::

    motion_i = mean over batch and frames of |(tau_hat'_{t+i} - tau_{t+i}) * std|^2
    latent_i = mean over batch and frames of |z_hat_bar'_{t+i} - z_hat'_{t+i}|^2

where ``|.|^2`` sums over the state (27) or latent (c) dimensions, the motion error is in
the dataset's units (normalisation undone, as FLD's code does), and ``z_hat_bar'`` is the
decoded window encoded again and rebuilt as a sinusoid. The loss is
``sum_i alpha^i (motion_i + beta latent_i)``; with beta = 0 the latent term is neither
computed nor optimised (FLD), and ``evaluate`` measures it without gradients.

A long horizon costs N + 1 decoded windows per group. ``offsets`` (``sample_offsets``)
estimates the same sum from window 0 and K - 1 others drawn at random, without bias, so
that the multi-step consistency of a long horizon (the latent dynamics must hold over N
steps, which is what a 20 s reference replays) is affordable on a CPU.
"""

from __future__ import annotations

from typing import NamedTuple

import torch

from bmi.latent.model import PeriodicAutoencoder


class LossTerms(NamedTuple):
    """Scalars. ``motion``/``latent``: unweighted means over the N + 1 windows."""

    total: torch.Tensor
    motion: torch.Tensor
    latent: torch.Tensor


def windows_of(groups: torch.Tensor, window: int) -> torch.Tensor:
    """The N + 1 windows of each group, channels first.

    Shape: ``(B, N + H, d) -> (N + 1, B, d, H)``.
    """
    return groups.unfold(1, window, 1).permute(1, 0, 2, 3)


def multi_step_loss(model: PeriodicAutoencoder, groups: torch.Tensor, horizon: int,
                    decay: float, beta: float, std: torch.Tensor,
                    measure_latent: bool = False,
                    offsets: torch.Tensor | None = None) -> LossTerms:
    """The training loss of one minibatch of groups.

    Args:
        groups: normalised states, shape ``(B, horizon + H, d)``.
        std: per-dimension std of the normalisation, shape ``(d,)``.
        measure_latent: compute the latent term even when ``beta == 0``.
        offsets: the windows to use, 0 and K - 1 distinct others of 1 .. N, sorted
            (``sample_offsets``; None: all N + 1). Window 0 keeps weight 1 and each other
            one weighs N / (K - 1): with the others drawn uniformly, the total is an
            unbiased estimate of the sum over all N + 1 windows.
    """
    windows = windows_of(groups, model.window)  # (N + 1, B, d, H)
    if windows.shape[0] != horizon + 1:
        raise ValueError(f"groups of {groups.shape[1]} frames do not hold {horizon + 1} "
                         f"windows of {model.window}")
    weights = decay ** torch.arange(horizon + 1, dtype=groups.dtype, device=groups.device)
    if offsets is None:
        offsets = torch.arange(horizon + 1, device=groups.device)
    else:
        offsets = offsets.to(groups.device)
        if int(offsets[0]) != 0:
            raise ValueError("the offsets must start with window 0, the encoded one")
        weights = weights[offsets]
        if len(offsets) > 1:
            weights[1:] *= horizon / (len(offsets) - 1)
    targets = windows[offsets]
    out = model(windows[0], offsets)
    err = ((out.prediction - targets) * std[:, None]).square().sum(2)  # (K, B, H)
    motion = err.mean(dim=(1, 2))  # (K,)
    total = (weights * motion).sum()
    if beta > 0 or measure_latent:
        rebuilt = model.reencode(out.prediction)
        latent = (rebuilt - out.signal).square().sum(2).mean(dim=(1, 2))  # (K,)
        if beta > 0:
            total = total + beta * (weights * latent).sum()
    else:
        latent = torch.zeros_like(motion)
    return LossTerms(total, motion.mean(), latent.mean())


def sample_offsets(horizon: int, count: int, generator: torch.Generator) -> torch.Tensor:
    """Window 0 (the encoded window's own reconstruction) and ``count - 1`` distinct
    others drawn uniformly from 1 .. ``horizon``, sorted; all N + 1 when ``count`` is 0
    or at least N + 1."""
    if count <= 0 or count >= horizon + 1:
        return torch.arange(horizon + 1)
    rest = torch.randperm(horizon, generator=generator)[: count - 1] + 1
    return torch.cat([torch.zeros(1, dtype=torch.long), rest.sort().values])


