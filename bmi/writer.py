"""Training metrics to dvclive (DVC plots) and TensorBoard at once, for every training stage."""

from __future__ import annotations

import math
from pathlib import Path
from types import TracebackType


class MetricsWriter:
    """``log(step, metrics)`` writes every finite scalar to both backends.

    dvclive goes to ``<folder>/live`` (``plots/metrics/<name>.tsv``), TensorBoard to
    ``<folder>/tensorboard`` unless ``tensorboard`` is False. Keys keep their ``/`` groups
    (``Episode_Reward/torque``). Keys in ``skip`` (timings) go to neither.
    """

    def __init__(self, folder: Path, tensorboard: bool = True,
                 skip: tuple[str, ...] = ("iteration",)) -> None:
        from dvclive import Live  # slow imports, here only

        self.live = Live(dir=str(folder / "live"), dvcyaml=None, save_dvc_exp=False,
                         report=None)
        self.skip = skip
        self.tb = None
        if tensorboard:
            from torch.utils.tensorboard import SummaryWriter

            self.tb = SummaryWriter(log_dir=str(folder / "tensorboard"), flush_secs=30)

    def log(self, step: int, metrics: dict[str, float]) -> None:
        self.live.step = step
        for key, value in metrics.items():
            if key not in self.skip and math.isfinite(value):
                self.live.log_metric(key, value)
                if self.tb is not None:
                    self.tb.add_scalar(key, value, step)
        self.live.next_step()

    def close(self) -> None:
        self.live.end()
        if self.tb is not None:
            self.tb.close()

    def __enter__(self) -> MetricsWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


class NullWriter:
    """A ``MetricsWriter`` that writes nothing (the processes of a multi-GPU run but rank 0)."""

    def log(self, step: int, metrics: dict[str, float]) -> None:
        pass

    def __enter__(self) -> NullWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        pass
