"""Drawing references for new episodes: a buffer row's (f, a, b) and an initial phase.

``uniform`` (the paper's): a buffer row uniformly, and a phase uniform in [-0.5, 0.5)
per channel. ``adaptive`` (failure-driven, after mjlab's adaptive motion sampling): the
references are grouped in cells (motion, phase bin), the bin being where the initial
phase of the row's strongest channel (largest amplitude) falls among ``phase_bins``
equal bins of [-0.5, 0.5). Each cell keeps an exponential moving average of the failure
rate of the episodes started in it (weight ``failure_ema`` per finished episode, from
1.0: an untried cell counts as failing), and a cell is drawn with probability

    p_c = (1 - u) * r_c / sum(r) + u / C        (u = ``uniform_floor``, C cells)

then a row of that motion uniformly, phases uniform per channel with the strongest
channel's phase uniform within the cell's bin. Failure rates are kept in both modes, so
that a uniform run logs them too.

What counts as a failure (``failure_signal``): with ``failure_horizon_s`` 0, every
episode that ended before its time limit (1) against one that timed out (0); when almost
every episode ends early, as in a policy's first millions of steps, that saturates at 1
for every cell and the draws are uniform. With ``failure_horizon_s`` h > 0 an early end
after t s of life counts ``max(0, 1 - t / h)``: a motion the policy follows for longer
fails less and gets fewer draws even before any episode times out.

``motion_weights`` (motion -> w, 1 for motions not named, not the paper's) multiply the
draw probability of each motion's cells (adaptive) or rows (uniform), renormalised: a
weight of 2 doubles a motion's share against the others. Names of motions the buffer
does not hold (an evaluation's other motions) are ignored; with no weight other than 1
the draws are exactly those without weights.
"""

from __future__ import annotations

import torch

from bmi.config import SamplingConfig
from bmi.errors import BmiError
from bmi.latent.buffer import LatentBuffer


def failure_signal(terminated: torch.Tensor, alive_s: torch.Tensor, horizon_s: float
                   ) -> torch.Tensor:
    """Finished episodes' failure in [0, 1], ``(k,)``: ``terminated (k,)`` bool (ended
    before the time limit), ``alive_s (k,)`` their length (s); see the module docstring."""
    ended = terminated.float()
    if horizon_s <= 0:
        return ended
    return ended * (1.0 - alive_s.float() / horizon_s).clamp(0.0, 1.0)


class ReferenceSampler:
    """Cells, failure rates and draws over one latent buffer; see the module docstring."""

    def __init__(self, cfg: SamplingConfig, buffer: LatentBuffer,
                 device: torch.device | str = "cpu") -> None:
        self.cfg = cfg
        self.device = torch.device(device)
        self.motion_names = list(buffer.motion_names)
        if len(buffer.motion_id) == 0 or int(buffer.motion_id.max()) >= len(self.motion_names):
            raise BmiError(f"the latent buffer labels its rows with {len(self.motion_names)} "
                           "motion names but has rows of other motions (or none)")
        self.bins = cfg.phase_bins
        self.motion_id = buffer.motion_id.long().to(self.device)
        self.dominant = buffer.params.amplitude.argmax(dim=1).to(self.device)  # (W,)
        self.channels = buffer.params.amplitude.shape[1]
        self.num_cells = len(self.motion_names) * self.bins
        self.failure_rate = torch.ones(self.num_cells)  # host: updated episode by episode
        self._rows_of = [(self.motion_id == m).nonzero().flatten()
                         for m in range(len(self.motion_names))]
        self.row_pool = torch.arange(len(self.motion_id), device=self.device)
        weights = [float(cfg.motion_weights.get(name, 1.0)) for name in self.motion_names]
        if not any(w > 0 for w in weights):
            raise BmiError("env.sampling.motion_weights gives every motion of the buffer "
                           "weight 0: nothing left to draw")
        self.motion_weight = (None if all(w == 1.0 for w in weights)
                              else torch.tensor(weights))

    def restrict(self, rows: torch.Tensor | None) -> None:
        """Draw rows from these buffer rows only (None: all rows); uniform mode."""
        if rows is not None and len(rows) == 0:
            raise BmiError("cannot restrict the references to an empty set of buffer rows")
        self.row_pool = (torch.arange(len(self.motion_id), device=self.device) if rows is None
                         else rows.to(self.device))

    def cell(self, rows: torch.Tensor, phase: torch.Tensor) -> torch.Tensor:
        """Cell index ``motion * bins + bin`` of rows ``(n,)`` started at phases ``(n, c)``."""
        rows, phase = rows.to(self.device), phase.to(self.device)
        dominant_phase = phase.gather(1, self.dominant[rows, None])[:, 0]
        b = ((dominant_phase + 0.5) * self.bins).floor().long().clamp(0, self.bins - 1)
        return self.motion_id[rows] * self.bins + b

    def probabilities(self) -> torch.Tensor:
        """``(C,)`` draw probabilities of the cells in adaptive mode."""
        u, rate = self.cfg.uniform_floor, self.failure_rate
        total = float(rate.sum())
        shaped = rate / total if total > 0 else torch.full_like(rate, 1.0 / self.num_cells)
        p = (1.0 - u) * shaped + u / self.num_cells
        if self.motion_weight is None:
            return p
        p = p * self.motion_weight.repeat_interleave(self.bins)
        return p / p.sum()

    def draw(self, n: int, generator: torch.Generator) -> tuple[torch.Tensor, torch.Tensor]:
        """``n`` new references: buffer rows ``(n,)`` and initial phases ``(n, c)``.

        ``generator`` is on the sampler's device; so are the draws."""
        dev = self.device
        if self.cfg.mode == "uniform":
            if self.motion_weight is None:
                pick = torch.randint(len(self.row_pool), (n,), generator=generator, device=dev)
            else:
                w = self.motion_weight.to(dev)[self.motion_id[self.row_pool]]
                pick = torch.multinomial(w, n, replacement=True, generator=generator)
            rows = self.row_pool[pick]
            return rows, torch.rand(n, self.channels, generator=generator, device=dev) - 0.5
        cells = torch.multinomial(self.probabilities().to(dev), n, replacement=True,
                                  generator=generator)
        motions, bins = cells // self.bins, cells % self.bins
        rows = torch.empty(n, dtype=torch.long, device=dev)
        for m in motions.unique().tolist():
            at = (motions == m).nonzero().flatten()
            pool = self._rows_of[m]
            rows[at] = pool[torch.randint(len(pool), (len(at),), generator=generator,
                                          device=dev)]
        phase = torch.rand(n, self.channels, generator=generator, device=dev) - 0.5
        within = torch.rand(n, generator=generator, device=dev)
        phase[torch.arange(n, device=dev), self.dominant[rows]] = (bins + within) / self.bins - 0.5
        return rows, phase

    def record(self, cells: torch.Tensor, failed: torch.Tensor) -> None:
        """Finished episodes: their cells ``(k,)`` and how much each failed ``(k,)``, bool
        or in [0, 1] (``failure_signal``)."""
        alpha = self.cfg.failure_ema
        for c, f in zip(cells.tolist(), failed.float().tolist(), strict=True):
            self.failure_rate[c] += alpha * (f - self.failure_rate[c])

    def motion_log(self) -> dict[str, float]:
        """Per motion: draw probability (adaptive; uniform: share of rows) and failure rate."""
        if self.cfg.mode == "adaptive":
            weights = self.probabilities().view(len(self.motion_names), self.bins).sum(1)
        else:
            counts = torch.bincount(self.motion_id[self.row_pool],
                                    minlength=len(self.motion_names)).float().cpu()
            if self.motion_weight is not None:
                counts = counts * self.motion_weight
            weights = counts / counts.sum()
        rates = self.failure_rate.view(len(self.motion_names), self.bins).mean(1)
        out = {}
        for name, w, r in zip(self.motion_names, weights.tolist(), rates.tolist(), strict=True):
            out[f"Sampling/weight_{name}"] = w
            out[f"Sampling/failure_rate_{name}"] = r
        return out

    def state_dict(self) -> dict[str, torch.Tensor]:
        return {"failure_rate": self.failure_rate.clone()}

    def load_state_dict(self, state: dict[str, torch.Tensor]) -> None:
        rate = state["failure_rate"]
        if rate.shape != self.failure_rate.shape:
            raise BmiError(f"sampler state has {rate.shape[0]} cells, this buffer and params "
                           f"give {self.num_cells}")
        self.failure_rate = rate.clone().float().cpu()
