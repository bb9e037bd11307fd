"""BMI's decoder update (paper eq. 5, Algorithm 1, lower loop).

From pairs (latent sample z_hat, robot state s) collected while the policy tracked the
decoded references, the decoder minimises::

    |s_hat - s|^2 + beta |z_hat_bar - z_hat|^2

with ``s_hat`` the target frame of the window decoded from ``z_hat`` (de-normalised, so the
first term is in the robot's units, as in the latent training's motion term) and
``z_hat_bar`` that window encoded again and rebuilt as a sinusoid (the SCAE latent
term). Only the decoder's convolutions and its batch-norm scales and shifts learn; the
encoder, the phase layer and every batch-norm statistic stay frozen (the model is kept
in eval mode), so the latent buffer stays valid.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from bmi.env.tracking_env import TrackedStep, TrackingEnv
from bmi.errors import BmiError
from bmi.latent.checkpoint import LatentCheckpoint
from bmi.latent.model import PeriodicAutoencoder
from bmi.rl.distributed import Distributed


@dataclass
class PairBuffer:
    """The buffer D: pairs collected from ``TrackedStep``s. Shapes ``(P, c)`` / ``(P, 27)``."""

    phase: list[torch.Tensor]
    frequency: list[torch.Tensor]
    amplitude: list[torch.Tensor]
    offset: list[torch.Tensor]
    state: list[torch.Tensor]

    @staticmethod
    def empty() -> PairBuffer:
        return PairBuffer([], [], [], [], [])

    def add(self, step: TrackedStep) -> None:
        keep = step.valid
        for name in ("phase", "frequency", "amplitude", "offset", "state"):
            getattr(self, name).append(getattr(step, name)[keep].clone())

    def add_from(self, env: TrackingEnv) -> None:
        """``add`` the environment's last step (a ``ppo_iteration`` step hook)."""
        if env.tracked is not None:
            self.add(env.tracked)

    def __len__(self) -> int:
        return sum(len(x) for x in self.state)

    def tensors(self) -> tuple[torch.Tensor, ...]:
        return tuple(torch.cat(getattr(self, n)) for n in
                     ("phase", "frequency", "amplitude", "offset", "state"))


def decoder_parameters(model: PeriodicAutoencoder) -> list[torch.nn.Parameter]:
    return [*model.decoder_convs.parameters(), *model.decoder_norms.parameters()]


def freeze_all_but_decoder(model: PeriodicAutoencoder) -> None:
    """Eval mode (frozen batch-norm statistics); gradients for the decoder only."""
    model.eval()
    for p in model.parameters():
        p.requires_grad_(False)
    for p in decoder_parameters(model):
        p.requires_grad_(True)


def decoder_loss(checkpoint: LatentCheckpoint, phase: torch.Tensor, frequency: torch.Tensor,
                 amplitude: torch.Tensor, offset: torch.Tensor, state: torch.Tensor,
                 beta: float) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """(total, motion term, latent term) of one minibatch; inputs ``(B, c)``, ``(B, 27)``."""
    model = checkpoint.model
    z = model.signal(phase, frequency, amplitude, offset)  # (B, c, H)
    window = model.decode(z)  # (B, d, H), normalised
    s_hat = checkpoint.denormalize(window[..., model.target_frame])
    motion = (s_hat - state).square().sum(-1).mean()
    rebuilt = model.reencode(window[None])[0]  # (B, c, H)
    latent = (rebuilt - z).square().sum(1).mean()
    return motion + beta * latent, motion, latent


def update_decoder(checkpoint: LatentCheckpoint, optimizer: torch.optim.Optimizer,
                   pairs: PairBuffer, epochs: int, minibatches: int, beta: float,
                   generator: torch.Generator, ddp: Distributed | None = None
                   ) -> dict[str, float]:
    """M2 = ``epochs * minibatches`` Adam steps over D; mean losses of those steps.

    Each epoch splits a fresh permutation of D into exactly ``minibatches`` parts (sizes
    differ by one at most). With ``ddp`` on G > 1 processes, each holds its own D; the
    gradients of every step and the returned losses are averaged over the processes, so
    the decoders stay identical and every process takes the same stop decision."""
    data = tuple(x.clone() for x in pairs.tensors())  # normal tensors: rollouts ran in
    n = len(data[0])                                  # inference mode, autograd needs these
    if n < minibatches:
        raise BmiError(f"the decoder update has {n} valid pairs, fewer than "
                       f"'finetune.decoder_minibatches' ({minibatches})")
    params = decoder_parameters(checkpoint.model)
    sums = torch.zeros(3, dtype=torch.float64)
    for _ in range(epochs):
        order = torch.randperm(n, generator=generator)
        for idx in order.tensor_split(minibatches):
            total, motion, latent = decoder_loss(checkpoint, *(x[idx] for x in data), beta)
            optimizer.zero_grad()
            total.backward()
            if ddp is not None:
                ddp.all_reduce_mean([p.grad for p in params if p.grad is not None])
            optimizer.step()
            sums += torch.stack([total, motion, latent]).detach().double()
    if ddp is not None:
        ddp.all_reduce_mean([sums])
    means = (sums / (epochs * minibatches)).tolist()
    return dict(zip(("decoder/loss", "decoder/motion", "decoder/latent"), means, strict=True))


@torch.no_grad()
def decoder_losses(checkpoint: LatentCheckpoint, pairs: PairBuffer, beta: float,
                   ddp: Distributed | None = None) -> dict[str, float]:
    """The losses of ``update_decoder`` over all of D, without learning (averaged over
    the processes with ``ddp``)."""
    losses = torch.stack(decoder_loss(checkpoint, *pairs.tensors(), beta)).double()
    if ddp is not None:
        ddp.all_reduce_mean([losses])
    return dict(zip(("decoder/loss", "decoder/motion", "decoder/latent"), losses.tolist(),
                    strict=True))


@torch.no_grad()
def decoding_distance(original: LatentCheckpoint, tuned: LatentCheckpoint,
                      params: tuple[torch.Tensor, ...]) -> dict[str, float]:
    """How far fine-tuning moved the decodings of latent samples ``params`` (4 x (B, c)).

    ``latent``: mean ``|z_bar_tuned - z_bar_original|^2`` (summed over channels, mean over
    the window), each decoded window encoded again; ``motion``: mean squared distance of
    the decoded target states (summed over the 27 dimensions, robot units).
    """
    out = {}
    reencoded, targets = [], []
    for ckpt in (original, tuned):
        z = ckpt.model.signal(*params)
        window = ckpt.model.decode(z)
        reencoded.append(ckpt.model.reencode(window[None])[0])
        targets.append(ckpt.denormalize(window[..., ckpt.model.target_frame]))
    out["latent"] = float((reencoded[1] - reencoded[0]).square().sum(1).mean())
    out["motion"] = float((targets[1] - targets[0]).square().sum(-1).mean())
    return out


def parameters_equal(a: list[torch.Tensor], b: list[torch.Tensor]) -> bool:
    """Bit-identical tensors, pairwise."""
    return len(a) == len(b) and all(torch.equal(x, y) for x, y in zip(a, b, strict=True))
