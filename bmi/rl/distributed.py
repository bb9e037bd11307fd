"""Training on G processes (one per GPU) with ``torchrun``, as rsl-rl's runner does it.

``pretrain.nproc_per_node`` = G > 1: a stage script started as one command (DVC's) starts
itself again under ``torch.distributed.run --standalone --nproc_per_node G``
(``relaunch``), so the stage command stays the same. Each process then:

- joins the process group (NCCL on CUDA, gloo on the CPU) and, on CUDA, uses GPU
  ``LOCAL_RANK`` for PPO and for the Warp simulator (``device``);
- simulates its share ``num_envs / G`` of the robots, with seed ``seed + rank``;
- builds PPO with rsl-rl's ``multi_gpu`` config (``multi_gpu_cfg``): rsl-rl then averages
  the gradients, the adaptive learning rate's KL and the observation normalisers'
  statistics over the processes; the project broadcasts rank 0's weights after building
  and after loading a checkpoint (``broadcast_module``), so every process holds the same
  policy;
- averages BMI's decoder gradients and losses itself (``all_reduce_mean``);
- writes outputs, logs and checkpoints on rank 0 only (``is_main``); a resumed run loads
  the same checkpoint everywhere.

With G = 1 nothing of this happens: no process group, no collective calls.
"""

from __future__ import annotations

import dataclasses
import os
import sys
from collections.abc import Iterable
from dataclasses import dataclass

import torch
import torch.distributed as dist

from bmi.config import EnvConfig
from bmi.errors import BmiError


@dataclass(frozen=True)
class Distributed:
    """This process's place among ``world_size`` training processes."""

    world_size: int = 1
    rank: int = 0
    local_rank: int = 0
    collective_device: str = "cpu"
    """Where collective calls run (NCCL: this process's GPU; tensors elsewhere are staged)."""

    @property
    def enabled(self) -> bool:
        return self.world_size > 1

    @property
    def is_main(self) -> bool:
        """Rank 0: the one process that writes."""
        return self.rank == 0

    def device(self, device: str) -> str:
        """``device`` for this process: ``cuda`` becomes ``cuda:LOCAL_RANK``."""
        if self.enabled and device == "cuda":
            return f"cuda:{self.local_rank}"
        return device

    def seed(self, seed: int) -> int:
        return seed + self.rank

    def share(self, num_envs: int) -> int:
        """This process's robots of ``num_envs`` (which G must divide)."""
        if num_envs % self.world_size:
            raise BmiError(f"params key 'env.num_envs' ({num_envs}) must be a multiple of "
                           f"'pretrain.nproc_per_node' ({self.world_size})")
        return num_envs // self.world_size

    def multi_gpu_cfg(self) -> dict[str, int] | None:
        """rsl-rl's ``cfg["multi_gpu"]`` (what ``OnPolicyRunner`` fills from torchrun)."""
        if not self.enabled:
            return None
        return {"global_rank": self.rank, "local_rank": self.local_rank,
                "world_size": self.world_size}

    def broadcast_module(self, modules: Iterable[torch.nn.Module]) -> None:
        """Copy rank 0's parameters and buffers into every process's ``modules``."""
        if not self.enabled:
            return
        for module in modules:
            for tensor in module.state_dict().values():
                staged = tensor.to(self.collective_device)
                dist.broadcast(staged, src=0)
                if staged is not tensor:
                    tensor.copy_(staged)

    def all_reduce_mean(self, tensors: Iterable[torch.Tensor]) -> None:
        """Average ``tensors`` in place over the processes."""
        if not self.enabled:
            return
        for tensor in tensors:
            staged = tensor.to(self.collective_device)
            dist.all_reduce(staged, op=dist.ReduceOp.SUM)
            staged /= self.world_size
            if staged is not tensor:
                tensor.copy_(staged)

    def any(self, flag: bool) -> bool:
        """True on every process when ``flag`` is True on one (e.g. a SIGTERM seen)."""
        if not self.enabled:
            return flag
        value = torch.tensor([float(flag)], device=self.collective_device)
        dist.all_reduce(value, op=dist.ReduceOp.MAX)
        return bool(value.item())

    def close(self) -> None:
        if self.enabled and dist.is_initialized():
            dist.destroy_process_group()


def init_distributed(device: str) -> Distributed:
    """This process's ``Distributed`` from torchrun's variables; joins the group when G > 1.

    ``device`` is the training device of the params (``cpu`` selects gloo)."""
    world_size = int(os.environ.get("WORLD_SIZE", "1"))
    if world_size <= 1:
        return Distributed()
    rank, local_rank = int(os.environ["RANK"]), int(os.environ["LOCAL_RANK"])
    cuda = device.startswith("cuda")
    if cuda:
        if torch.cuda.device_count() <= local_rank:
            raise BmiError(f"process {rank} needs GPU {local_rank}, this machine has "
                           f"{torch.cuda.device_count()}: lower 'pretrain.nproc_per_node'")
        torch.cuda.set_device(local_rank)
    else:  # the processes share the cores
        torch.set_num_threads(cpu_threads(0, int(os.environ.get("LOCAL_WORLD_SIZE",
                                                                world_size))))
    if not dist.is_initialized():
        dist.init_process_group(backend="nccl" if cuda else "gloo", rank=rank,
                                world_size=world_size)
    return Distributed(world_size, rank, local_rank, f"cuda:{local_rank}" if cuda else "cpu")


def process_env_config(cfg: EnvConfig, ddp: Distributed) -> EnvConfig:
    """The ``env`` section of this process: its share of the robots, cores and GPU."""
    if not ddp.enabled:
        return cfg
    warp = dataclasses.replace(cfg.warp, device=ddp.device(cfg.warp.device))
    return dataclasses.replace(cfg, num_envs=ddp.share(cfg.num_envs),
                               nthread=cpu_threads(cfg.nthread, ddp.world_size), warp=warp)


def relaunch(nproc_per_node: int, script: str, argv: list[str] | None) -> None:
    """Run stage ``script`` with ``argv`` (default: this command's arguments) on
    ``nproc_per_node`` processes under torchrun, and exit with their status.

    Returns at once when G is 1 or when this process already runs under torchrun."""
    if nproc_per_node <= 1 or "LOCAL_RANK" in os.environ:
        return
    import subprocess

    script = os.path.abspath(script)
    args = sys.argv[1:] if argv is None else argv
    cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone",
           f"--nproc_per_node={nproc_per_node}", script, *args]
    print(f"starting {nproc_per_node} processes: torchrun --standalone "
          f"--nproc_per_node={nproc_per_node} {os.path.relpath(script)} ...", flush=True)
    raise SystemExit(subprocess.call(cmd))


def cpu_threads(nthread: int, world_size: int) -> int:
    """Physics threads per process: ``nthread``, or the cores shared out when it is 0."""
    if nthread:
        return nthread
    return max(1, len(os.sched_getaffinity(0)) // max(world_size, 1))
