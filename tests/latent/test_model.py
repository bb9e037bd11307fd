from __future__ import annotations

import math

import pytest
import torch

from bmi.latent.model import PeriodicAutoencoder
from bmi.latent.plain import PlainPeriodicAutoencoder


def model(channels: int = 16) -> PeriodicAutoencoder:
    torch.manual_seed(0)
    return PeriodicAutoencoder(27, 51, 8, [channels, channels], [channels, channels], 0.02)


def test_fft_layer_recovers_frequency_amplitude_offset() -> None:
    m = model()
    t = m.time  # window time stamps, seconds
    freqs = torch.tensor([3, 1, 7, 12, 2, 5, 9, 20]) / (51 * 0.02)  # exact FFT bins, Hz
    amps = torch.linspace(0.2, 1.5, 8)
    offsets = torch.linspace(-1, 1, 8)
    phases = torch.linspace(0, 0.9, 8)
    z = amps[:, None] * torch.sin(2 * math.pi * (freqs[:, None] * t + phases[:, None])) \
        + offsets[:, None]
    params = m.eval().latent_params(z[None])
    assert torch.allclose(params.frequency[0], freqs, atol=1e-4)
    assert torch.allclose(params.amplitude[0], amps, atol=1e-5)
    assert torch.allclose(params.offset[0], offsets, atol=1e-5)


def test_phase_dynamics_advance_by_f_dt() -> None:
    m = model().eval()
    x = torch.randn(3, 27, 51)
    out = m(x, horizon=4)
    p = out.params
    for i in range(5):
        expected = m.signal(p.phase + i * p.frequency * 0.02, p.frequency, p.amplitude, p.offset)
        assert torch.allclose(out.signal[i], expected, atol=1e-5)
    # the propagated sinusoid is the window shifted by one frame
    assert torch.allclose(out.signal[1][..., :-1], out.signal[0][..., 1:], atol=1e-4)
    assert out.prediction.shape == (5, 3, 27, 51)


@pytest.mark.parametrize("training", [True, False])
def test_fast_equals_plain(training: bool) -> None:
    fast = model(64)
    plain = PlainPeriodicAutoencoder.from_fast(fast)
    fast.train(training)
    plain.train(training)
    x = torch.randn(6, 27, 51)
    a, b = fast(x, 3), plain(x, 3)
    scale = b.prediction.abs().max()
    assert ((a.prediction - b.prediction).abs().max() / scale) < 1e-4
    for u, v in zip(a.params, b.params, strict=True):
        assert torch.allclose(u, v, atol=1e-4)
    if training:
        # weight gradients (a conv bias before batch norm has a gradient of zero in theory)
        ga = torch.autograd.grad(a.prediction.square().sum(), fast.decoder_convs[1].weight)[0]
        conv = [mod for mod in plain.decoder if isinstance(mod, torch.nn.Conv1d)][1]
        gb = torch.autograd.grad(b.prediction.square().sum(), conv.weight)[0]
        assert ((ga - gb).abs().max() / gb.abs().max()) < 1e-4


@pytest.mark.parametrize("frame", [None, 25, 0])
def test_decode_target_equals_that_frame_of_decode(frame: int | None) -> None:
    torch.manual_seed(0)
    m = PeriodicAutoencoder(27, 51, 8, [64, 64], [64, 64], 0.02, frame)
    m(torch.randn(64, 27, 51), 2)  # move the BN statistics off their initial values
    m.eval()
    assert m.target_frame == (50 if frame is None else frame)
    plain = PlainPeriodicAutoencoder.from_fast(m).eval()
    params = [torch.rand(32, 8) for _ in range(4)]
    with torch.no_grad():
        fast_last = m.decode_target(*params)
        again = m.decode_target(*params)  # cached spectra
        full = m.decode(m.signal(*params))[..., m.target_frame]
        ref = plain.decode_target(*params)
    assert torch.allclose(fast_last, full, atol=1e-4)
    assert torch.equal(fast_last, again)
    with_grad = m.decode_target(*params)  # the differentiable path (BMI's decoder update)
    assert with_grad.requires_grad
    assert torch.allclose(with_grad, fast_last, atol=1e-5)
    assert ((fast_last - ref).abs().max() / ref.abs().max()) < 1e-4
    with torch.no_grad():  # the cache follows parameter updates
        m.decoder_convs[0].weight.mul_(1.1)
        assert not torch.allclose(m.decode_target(*params), fast_last)


def test_encoder_digest_ignores_the_decoder_only() -> None:
    torch.manual_seed(0)
    model = PeriodicAutoencoder(5, 11, 2, (4,), (4,), 0.02)
    digest = model.encoder_digest()
    with torch.no_grad():
        model.decoder_convs[0].weight.add_(1.0)
    assert model.encoder_digest() == digest
    with torch.no_grad():
        model.encoder_convs[0].weight.add_(1e-6)
    assert model.encoder_digest() != digest
