"""BMI's decoder update (paper eq. 5, Algorithm 1, lower loop).

From pairs (latent sample z_hat, robot state s) collected while the policy tracked the
decoded references, the decoder minimises::

    |s_hat - s|^2 + beta |z_hat_bar - z_hat|^2

with ``s_hat`` the target frame of the window decoded from ``z_hat`` (de-normalised, so the
first term is in the robot's units, as in the latent training's motion term) and
``z_hat_bar`` that window encoded again and rebuilt as a sinusoid (the SCAE latent
term). Only the decoder's convolutions and its batch-norm scales and shifts learn; the
encoder, the phase layer and their batch norms stay frozen (eval mode), so the latent
buffer stays valid. The decoder's own batch norms either run in train mode during the
update (batch statistics in the loss, running statistics re-estimated, eval mode after:
BMI's official ``update_decoder``) or stay in eval mode (``batch_norm="frozen"``).

The motion term is the official one: the mean over the batch of the squared error summed
over the 27 de-normalised dimensions, at the frame the environment tracks
(``target_frame``; the official code tracks and fits the window's last frame).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import torch

from bmi.env.tracking_env import TrackedStep, TrackingEnv
from bmi.errors import BmiError
from bmi.latent.checkpoint import LatentCheckpoint
from bmi.latent.model import PeriodicAutoencoder
from bmi.motion.layout import ANG_VEL, ARM_INDEX, GRAVITY, JOINT_POS, LEG_INDEX, LIN_VEL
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


STATE_GROUPS: dict[str, list[int]] = {
    "lin_vel": list(range(LIN_VEL.start, LIN_VEL.stop)),
    "ang_vel": list(range(ANG_VEL.start, ANG_VEL.stop)),
    "gravity": list(range(GRAVITY.start, GRAVITY.stop)),
    "leg_joints": [JOINT_POS.start + i for i in LEG_INDEX],
    "arm_joints": [JOINT_POS.start + i for i in ARM_INDEX],
}
"""The 27 state dimensions in groups, for the motion term's breakdown (they sum to it)."""

LOSS_KEYS = ("decoder/loss", "decoder/motion", "decoder/latent",
             *(f"decoder/by_group/{g}" for g in STATE_GROUPS))
"""What ``update_decoder`` and ``decoder_losses`` return."""


def decoder_parameters(model: PeriodicAutoencoder) -> list[torch.nn.Parameter]:
    return [*model.decoder_convs.parameters(), *model.decoder_norms.parameters()]


def freeze_all_but_decoder(model: PeriodicAutoencoder) -> None:
    """Eval mode (frozen batch-norm statistics); gradients for the decoder only."""
    model.eval()
    for p in model.parameters():
        p.requires_grad_(False)
    for p in decoder_parameters(model):
        p.requires_grad_(True)


def decoder_optimizer(model: PeriodicAutoencoder, learning_rate: float,
                      weight_decay: float) -> torch.optim.Adam:
    """Adam over ``decoder_parameters`` (the official update: lr 1e-5, weight decay 5e-4)."""
    return torch.optim.Adam(decoder_parameters(model), lr=learning_rate,
                            weight_decay=weight_decay)


def set_decoder_batch_norm(model: PeriodicAutoencoder, mode: str) -> None:
    """The decoder's batch norms in train mode (``"train"``) or eval mode (anything else);
    the encoder's and the phase layer's stay as they are (eval)."""
    model.decoder_norms.train(mode == "train")


def state_weights(groups: Mapping[str, float]) -> torch.Tensor | None:
    """The per-dimension weights ``(27,)`` of ``finetune.decoder_state_weights`` (group ->
    weight, a group not named: 1), or None when every weight is 1 (the official loss)."""
    unknown = sorted(set(groups) - set(STATE_GROUPS))
    if unknown:
        raise BmiError(f"no robot-state group {', '.join(unknown)}; the groups: "
                       f"{', '.join(STATE_GROUPS)}")
    if all(w == 1.0 for w in groups.values()):
        return None
    weights = torch.ones(sum(len(i) for i in STATE_GROUPS.values()))
    for name, w in groups.items():
        weights[STATE_GROUPS[name]] = w
    return weights


def decoder_loss(checkpoint: LatentCheckpoint, phase: torch.Tensor, frequency: torch.Tensor,
                 amplitude: torch.Tensor, offset: torch.Tensor, state: torch.Tensor,
                 beta: float, frame: int | None = None, weights: torch.Tensor | None = None
                 ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """(total, motion term, latent term, the motion term per dimension ``(27,)``) of one
    minibatch; inputs ``(B, c)``, ``(B, 27)``. ``frame``: the window frame compared with
    ``state`` (default the model's ``target_frame``). ``weights`` ``(27,)``: the total
    weighs each dimension's squared error by them (``state_weights``); the motion term
    returned stays the unweighted sum."""
    model = checkpoint.model
    z = model.signal(phase, frequency, amplitude, offset)  # (B, c, H)
    window = model.decode(z)  # (B, d, H), normalised
    s_hat = checkpoint.denormalize(window[..., model.target_frame if frame is None else frame])
    per_dim = (s_hat - state).square().mean(0)  # (27,)
    motion = per_dim.sum()  # = mean over the batch of the sum over the dimensions
    fitted = motion if weights is None else (per_dim * weights.to(per_dim)).sum()
    rebuilt = model.reencode(window[None])[0]  # (B, c, H)
    latent = (rebuilt - z).square().sum(1).mean()
    return fitted + beta * latent, motion, latent, per_dim


def _loss_row(total: torch.Tensor, motion: torch.Tensor, latent: torch.Tensor,
              per_dim: torch.Tensor) -> torch.Tensor:
    """``LOSS_KEYS``' values as one float64 vector."""
    groups = [per_dim[idx].sum() for idx in STATE_GROUPS.values()]
    return torch.stack([total, motion, latent, *groups]).detach().double()


def update_decoder(checkpoint: LatentCheckpoint, optimizer: torch.optim.Optimizer,
                   pairs: PairBuffer, epochs: int, minibatches: int, beta: float,
                   generator: torch.Generator, ddp: Distributed | None = None,
                   batch_norm: str = "frozen", weights: torch.Tensor | None = None
                   ) -> dict[str, float]:
    """M2 = ``epochs * minibatches`` Adam steps over D; mean losses of those steps
    (``LOSS_KEYS``: total, motion and latent terms, the motion term by state group).

    Each epoch splits a fresh permutation of D into exactly ``minibatches`` parts (sizes
    differ by one at most). ``batch_norm``: ``"train"`` runs the decoder's batch norms in
    train mode for the update and returns them to eval mode, ``"frozen"`` keeps them in
    eval mode. With ``ddp`` on G > 1 processes, each holds its own D; the gradients of
    every step and the returned losses are averaged over the processes, so the decoders
    stay identical and every process takes the same stop decision (with train-mode batch
    norm each process's running statistics follow its own minibatches). ``weights``: the
    robot-state dimensions' weights in the minimised loss (``decoder_loss``)."""
    data = tuple(x.clone() for x in pairs.tensors())  # normal tensors: rollouts ran in
    n = len(data[0])                                  # inference mode, autograd needs these
    if n < minibatches:
        raise BmiError(f"the decoder update has {n} valid pairs, fewer than "
                       f"'finetune.decoder_minibatches' ({minibatches})")
    params = decoder_parameters(checkpoint.model)
    sums = torch.zeros(len(LOSS_KEYS), dtype=torch.float64)
    set_decoder_batch_norm(checkpoint.model, batch_norm)
    try:
        for _ in range(epochs):
            order = torch.randperm(n, generator=generator)
            for idx in order.tensor_split(minibatches):
                losses = decoder_loss(checkpoint, *(x[idx] for x in data), beta,
                                      weights=weights)
                optimizer.zero_grad()
                losses[0].backward()
                if ddp is not None:
                    ddp.all_reduce_mean([p.grad for p in params if p.grad is not None])
                optimizer.step()
                sums += _loss_row(*losses)
    finally:
        set_decoder_batch_norm(checkpoint.model, "eval")
    if ddp is not None:
        ddp.all_reduce_mean([sums])
    means = (sums / (epochs * minibatches)).tolist()
    return dict(zip(LOSS_KEYS, means, strict=True))


@torch.no_grad()
def decoder_losses(checkpoint: LatentCheckpoint, pairs: PairBuffer, beta: float,
                   ddp: Distributed | None = None, frame: int | None = None,
                   weights: torch.Tensor | None = None) -> dict[str, float]:
    """The losses of ``update_decoder`` (``LOSS_KEYS``) over all of D in eval mode,
    without learning (averaged over the processes with ``ddp``); ``frame`` and
    ``weights`` as in ``decoder_loss``."""
    losses = _loss_row(*decoder_loss(checkpoint, *pairs.tensors(), beta, frame, weights))
    if ddp is not None:
        ddp.all_reduce_mean([losses])
    return dict(zip(LOSS_KEYS, losses.tolist(), strict=True))


@torch.no_grad()
def motion_loss_per_dimension(checkpoint: LatentCheckpoint, pairs: PairBuffer
                              ) -> torch.Tensor:
    """The motion term over all of D per state dimension ``(27,)`` (it sums to the term)."""
    return decoder_loss(checkpoint, *pairs.tensors(), 0.0)[3]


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
