from __future__ import annotations

import pytest
import torch

from bmi.latent import losses
from bmi.latent.losses import multi_step_loss, windows_of
from bmi.latent.model import ForwardResult, LatentParams, PeriodicAutoencoder


class _Stub:
    """A model whose predictions are zero and whose re-encoded signal is off by one."""

    window = 2

    def __init__(self) -> None:
        self.reencoded = 0

    def __call__(self, x: torch.Tensor, offsets: torch.Tensor) -> ForwardResult:
        b, k = x.shape[0], len(offsets)
        zeros = torch.zeros(b, 1)
        return ForwardResult(torch.zeros(k, *x.shape), torch.zeros(b, 1, 2),
                             torch.zeros(k, b, 1, 2), LatentParams(zeros, zeros, zeros, zeros))

    def reencode(self, prediction: torch.Tensor) -> torch.Tensor:
        self.reencoded += 1
        return torch.ones(*prediction.shape[:2], 1, 2)


GROUPS = torch.tensor([[[1.0, 0.0], [0.0, 2.0], [1.0, 1.0]]])  # (B=1, N + H = 3, d=2)
STD = torch.tensor([1.0, 2.0])


def test_multi_step_loss_by_hand() -> None:
    # window 0: frames (1, 0), (0, 2) -> scaled (1, 0), (0, 4): |.|^2 = 1, 16 -> mean 8.5
    # window 1: frames (0, 2), (1, 1) -> scaled (0, 4), (1, 2): |.|^2 = 16, 5 -> mean 10.5
    terms = multi_step_loss(_Stub(), GROUPS, horizon=1, decay=0.5, beta=0.0, std=STD)
    assert terms.total.item() == pytest.approx(8.5 + 0.5 * 10.5)
    assert terms.motion.item() == pytest.approx((8.5 + 10.5) / 2)
    assert terms.latent.item() == 0.0
    # latent term: |1 - 0|^2 per frame -> 1 per window; beta = 2
    stub = _Stub()
    terms = multi_step_loss(stub, GROUPS, horizon=1, decay=0.5, beta=2.0, std=STD)
    assert terms.total.item() == pytest.approx(13.75 + 2.0 * (1.0 + 0.5 * 1.0))
    assert terms.latent.item() == pytest.approx(1.0)
    assert stub.reencoded == 1


def test_sampled_windows_by_hand_and_unbiased() -> None:
    groups = torch.tensor([[[1.0, 0.0], [0.0, 2.0], [1.0, 1.0], [2.0, 0.0]]])  # N = 2, H = 2
    # window 2: frames (1, 1), (2, 0) -> scaled (1, 2), (2, 0): |.|^2 = 5, 4 -> mean 4.5
    full = multi_step_loss(_Stub(), groups, horizon=2, decay=0.5, beta=0.0, std=STD)
    assert full.total.item() == pytest.approx(8.5 + 0.5 * 10.5 + 0.25 * 4.5)
    # window 0 and window 2 only: window 2 weighs N / (K - 1) = 2 times decay^2
    part = multi_step_loss(_Stub(), groups, horizon=2, decay=0.5, beta=0.0, std=STD,
                           offsets=torch.tensor([0, 2]))
    assert part.total.item() == pytest.approx(8.5 + 2 * 0.25 * 4.5)
    assert part.motion.item() == pytest.approx((8.5 + 4.5) / 2)
    other = multi_step_loss(_Stub(), groups, horizon=2, decay=0.5, beta=0.0, std=STD,
                            offsets=torch.tensor([0, 1]))
    # the two equally likely draws average to the full loss
    assert (part.total.item() + other.total.item()) / 2 == pytest.approx(full.total.item())
    with pytest.raises(ValueError, match="start with window 0"):
        multi_step_loss(_Stub(), groups, 2, 0.5, 0.0, STD, offsets=torch.tensor([1, 2]))


def test_sample_offsets() -> None:
    g = torch.Generator().manual_seed(0)
    draws = [losses.sample_offsets(50, 11, g) for _ in range(300)]
    for d in draws[:20]:
        assert d[0] == 0 and len(d) == 11 and len(d.unique()) == 11 and d.max() <= 50
        assert torch.equal(d, d.sort().values)
    counts = torch.bincount(torch.cat([d[1:] for d in draws]), minlength=51).float()
    assert counts[0] == 0 and counts[1:].min() > 0.5 * counts[1:].mean()  # all of 1 .. 50
    assert torch.equal(losses.sample_offsets(10, 0, g), torch.arange(11))
    assert torch.equal(losses.sample_offsets(10, 20, g), torch.arange(11))


def test_beta_zero_is_exactly_the_fld_loss(monkeypatch) -> None:
    torch.manual_seed(0)
    model = PeriodicAutoencoder(27, 51, 8, [16, 16], [16, 16], 0.02)
    groups, std = torch.randn(4, 51 + 3, 27), torch.rand(27) + 0.5
    calls = []
    monkeypatch.setattr(model, "reencode", lambda w: calls.append(w) or w)
    torch.manual_seed(1)
    terms = multi_step_loss(model, groups, horizon=3, decay=0.9, beta=0.0, std=std)
    assert calls == []  # FLD neither computes nor optimises the latent term
    torch.manual_seed(1)
    targets = windows_of(groups, 51)
    out = model(targets[0], 3)
    fld = sum(0.9**i * ((out.prediction[i] - targets[i]) * std[:, None]).square().sum(1).mean()
              for i in range(4))
    assert terms.total.item() == pytest.approx(fld.item(), rel=1e-6)


def test_wrong_group_length_is_an_error() -> None:
    with pytest.raises(ValueError, match="do not hold 3 windows"):
        multi_step_loss(_Stub(), GROUPS, horizon=2, decay=1.0, beta=0.0, std=STD)


def test_windows_of_layout() -> None:
    groups = torch.arange(2 * 5 * 3, dtype=torch.float32).view(2, 5, 3)
    w = windows_of(groups, 3)
    assert w.shape == (3, 2, 3, 3)
    assert torch.equal(w[1, 0], groups[0, 1:4].T)
