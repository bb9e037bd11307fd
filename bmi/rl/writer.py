"""Training metrics to dvclive (DVC plots) and TensorBoard at once."""

from __future__ import annotations

import math
from pathlib import Path
from types import TracebackType


class MetricsWriter:
    """``log(step, metrics)`` writes every finite scalar to both backends.

    dvclive goes to ``<folder>/live`` (``plots/metrics/<name>.tsv``), TensorBoard to
    ``<folder>/tensorboard``. Keys keep their ``/`` groups (``Episode_Reward/torque``).
    """

    def __init__(self, folder: Path) -> None:
        from dvclive import Live  # slow imports, here only
        from torch.utils.tensorboard import SummaryWriter

        self.live = Live(dir=str(folder / "live"), dvcyaml=None, save_dvc_exp=False,
                         report=None)
        self.tb = SummaryWriter(log_dir=str(folder / "tensorboard"), flush_secs=30)

    def log(self, step: int, metrics: dict[str, float]) -> None:
        self.live.step = step
        for key, value in metrics.items():
            if key != "iteration" and math.isfinite(value):
                self.live.log_metric(key, value)
                self.tb.add_scalar(key, value, step)
        self.live.next_step()

    def close(self) -> None:
        self.live.end()
        self.tb.close()

    def __enter__(self) -> MetricsWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
