"""The reference sampler: cells, failure rates and draw weights by hand."""

from __future__ import annotations

import pytest
import torch

from bmi.config import SamplingConfig
from bmi.env.sampling import ReferenceSampler, failure_signal
from bmi.errors import BmiError
from bmi.latent.buffer import LatentBuffer
from bmi.latent.model import LatentParams


def _buffer() -> LatentBuffer:
    """6 rows, motions [run, run, run, jog, jog, jog]; strongest channel 1, 1, 0, 0, 1, 0."""
    amp = torch.tensor([[0.1, 0.9], [0.2, 0.8], [0.7, 0.3], [0.6, 0.1], [0.0, 0.5],
                        [0.9, 0.2]])
    params = LatentParams(torch.zeros(6, 2), torch.ones(6, 2), amp, torch.zeros(6, 2))
    return LatentBuffer(params, torch.tensor([0, 0, 0, 1, 1, 1]), torch.zeros(6, dtype=torch.long),
                        torch.arange(6), ["run", "jog"], "0" * 64, "x")


def _sampler(mode: str, bins: int = 2, alpha: float = 0.5, floor: float = 0.1,
             weights: dict[str, float] | None = None) -> ReferenceSampler:
    return ReferenceSampler(SamplingConfig(mode, bins, alpha, floor, weights or {}, 0.0),
                            _buffer())


def test_motion_weights_scale_a_motions_share_by_hand() -> None:
    s = _sampler("adaptive", bins=2, alpha=0.5, floor=0.1, weights={"jog": 3.0, "walk": 5.0})
    # equal failure rates: 0.25 per cell; jog's cells x 3, renormalised: 1/8 and 3/8
    torch.testing.assert_close(s.probabilities(), torch.tensor([1, 1, 3, 3]) / 8.0)
    assert s.motion_log()["Sampling/weight_jog"] == pytest.approx(0.75)
    rows, _ = s.draw(4000, torch.Generator().manual_seed(0))
    assert (rows >= 3).float().mean().item() == pytest.approx(0.75, abs=0.03)
    u = _sampler("uniform", weights={"run": 0.0})
    rows, _ = u.draw(200, torch.Generator().manual_seed(1))
    assert set(rows.tolist()) == {3, 4, 5}  # run's rows weigh 0
    assert u.motion_log()["Sampling/weight_run"] == 0.0
    # weights of 1 draw exactly what no weights draw
    a, b = _sampler("uniform"), _sampler("uniform", weights={"run": 1.0})
    ga, gb = torch.Generator().manual_seed(2), torch.Generator().manual_seed(2)
    assert all(torch.equal(x, y) for x, y in zip(a.draw(50, ga), b.draw(50, gb), strict=True))
    with pytest.raises(BmiError, match="every motion of the buffer weight 0"):
        _sampler("uniform", weights={"run": 0.0, "jog": 0.0})


def test_cells_come_from_the_motion_and_the_strongest_channels_phase_bin() -> None:
    s = _sampler("adaptive")
    rows = torch.tensor([0, 2, 3, 4])
    # row 0: channel 1 at 0.2 -> bin 1; row 2: channel 0 at -0.3 -> bin 0;
    # row 3 (jog): channel 0 at 0.1 -> bin 1; row 4 (jog): channel 1 at -0.5 -> bin 0
    phase = torch.tensor([[-0.4, 0.2], [-0.3, 0.4], [0.1, -0.2], [0.3, -0.5]])
    assert s.cell(rows, phase).tolist() == [1, 0, 3, 2]


def test_weights_from_given_failures_by_hand() -> None:
    s = _sampler("adaptive", bins=2, alpha=0.5, floor=0.1)
    assert s.failure_rate.tolist() == [1.0, 1.0, 1.0, 1.0]  # untried cells count as failing
    torch.testing.assert_close(s.probabilities(), torch.full((4,), 0.25))
    # cell 0 (run, bin 0): two successes -> 1 -> 0.5 -> 0.25; cell 2 (jog, bin 0): one success
    # and one failure -> 0.5 -> 0.75; cell 3 fails again -> stays 1
    s.record(torch.tensor([0, 2, 0, 2, 3]), torch.tensor([False, False, False, True, True]))
    torch.testing.assert_close(s.failure_rate, torch.tensor([0.25, 1.0, 0.75, 1.0]))
    rate = torch.tensor([0.25, 1.0, 0.75, 1.0])
    expected = 0.9 * rate / 3.0 + 0.1 / 4  # (1 - u) r / sum r + u / C
    torch.testing.assert_close(s.probabilities(), expected)
    log = s.motion_log()
    assert log["Sampling/weight_run"] == pytest.approx(float(expected[:2].sum()))
    assert log["Sampling/weight_jog"] == pytest.approx(float(expected[2:].sum()))
    assert log["Sampling/failure_rate_run"] == pytest.approx(0.625)
    assert log["Sampling/failure_rate_jog"] == pytest.approx(0.875)


def test_the_failure_signal_by_hand() -> None:
    ended = torch.tensor([True, True, True, False])
    alive = torch.tensor([1.0, 4.0, 9.0, 20.0])
    assert failure_signal(ended, alive, 0.0).tolist() == [1.0, 1.0, 1.0, 0.0]
    # horizon 5 s: 1 - 1/5, 1 - 4/5, past the horizon 0; a time-out never fails
    assert failure_signal(ended, alive, 5.0).tolist() == pytest.approx([0.8, 0.2, 0.0, 0.0])


def test_graded_failures_move_a_cells_rate_by_their_value() -> None:
    s = _sampler("adaptive", alpha=0.5)
    s.record(torch.tensor([0, 1]), torch.tensor([0.2, 1.0]))
    assert s.failure_rate[:2].tolist() == pytest.approx([1.0 + 0.5 * (0.2 - 1.0), 1.0])


def test_adaptive_draws_follow_the_weights_and_land_in_their_cells() -> None:
    s = _sampler("adaptive", bins=2, alpha=1.0, floor=0.0)
    s.record(torch.tensor([0, 1, 2, 3]), torch.tensor([False, True, False, False]))
    assert s.probabilities().tolist() == [0.0, 1.0, 0.0, 0.0]  # only (run, bin 1) failed
    rows, phase = s.draw(500, torch.Generator().manual_seed(0))
    assert set(rows.tolist()) <= {0, 1, 2}  # run's rows
    assert (s.cell(rows, phase) == 1).all()
    s = _sampler("adaptive", bins=2, alpha=1.0, floor=0.4)
    s.record(torch.tensor([0, 1, 2, 3]), torch.tensor([False, True, False, False]))
    rows, phase = s.draw(20000, torch.Generator().manual_seed(1))
    freq = torch.bincount(s.cell(rows, phase), minlength=4).float() / 20000
    torch.testing.assert_close(freq, torch.tensor([0.1, 0.7, 0.1, 0.1]), atol=0.01, rtol=0)


def test_uniform_draws_rows_evenly_and_phases_uniformly() -> None:
    s = _sampler("uniform")
    s.record(torch.tensor([1]), torch.tensor([True]))  # failures are kept but not used
    rows, phase = s.draw(30000, torch.Generator().manual_seed(2))
    counts = torch.bincount(rows, minlength=6).float() / 30000
    torch.testing.assert_close(counts, torch.full((6,), 1 / 6), atol=0.01, rtol=0)
    assert phase.min() >= -0.5 and phase.max() < 0.5 and abs(float(phase.mean())) < 0.01
    assert s.motion_log()["Sampling/weight_run"] == pytest.approx(0.5)
