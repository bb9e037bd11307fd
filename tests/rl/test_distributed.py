"""Training on G processes: the shares by hand, and 2 gloo processes on the CPU simulator.

The multi-process tests run what torchrun runs on G GPUs, on the CPU: two processes in a
gloo group, each with its own seed and half of the robots. After a PPO iteration both
hold the same actor (rank 0's initial weights were broadcast, the gradients averaged);
after BMI's decoder update (each process with its own pairs) the same decoder.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest
import torch
import torch.multiprocessing as mp
import yaml

from bmi.config import EnvConfig, PretrainConfig, from_dict
from bmi.env.tracking_env import TrackingEnv
from bmi.errors import BmiError
from bmi.rl import checkpoint as ckpt_io
from bmi.rl.bmi_decoder import (
    PairBuffer,
    decoder_parameters,
    freeze_all_but_decoder,
    update_decoder,
)
from bmi.rl.distributed import (
    Distributed,
    cpu_threads,
    init_distributed,
    process_env_config,
    relaunch,
)
from bmi.rl.episodes import EpisodeTracker
from bmi.rl.ppo import make_ppo
from bmi.rl.ppo_iteration import ppo_iteration
from tests.conftest import ROOT, profile
from tests.env.conftest import (
    tiny_buffer,
    tiny_checkpoint,
    write_latent_files,
    write_prepared_files,
)


def test_one_process_is_plain_training() -> None:
    one = Distributed()
    assert not one.enabled and one.is_main and one.multi_gpu_cfg() is None
    assert one.device("cuda") == "cuda" and one.seed(7) == 7 and one.share(10) == 10
    one.all_reduce_mean([torch.ones(2)])  # no process group needed
    assert one.any(True) and not one.any(False)
    cfg = from_dict(EnvConfig, profile("smoke")["env"], "env")
    assert process_env_config(cfg, one) is cfg


def test_shares_of_two_processes_by_hand() -> None:
    second = Distributed(world_size=2, rank=1, local_rank=1)
    assert second.enabled and not second.is_main
    assert second.device("cuda") == "cuda:1" and second.device("cpu") == "cpu"
    assert second.seed(7) == 8 and second.share(256) == 128
    assert second.multi_gpu_cfg() == {"global_rank": 1, "local_rank": 1, "world_size": 2}
    with pytest.raises(BmiError, match=r"'env.num_envs' \(255\) must be a multiple of "
                                       r"'pretrain.nproc_per_node' \(2\)"):
        second.share(255)
    env = from_dict(EnvConfig, profile("smoke")["env"] | {"num_envs": 16, "nthread": 0},
                    "env")
    mine = process_env_config(env, second)
    assert mine.num_envs == 8 and mine.warp.device == "cuda:1"
    assert mine.nthread == max(1, len(os.sched_getaffinity(0)) // 2)
    assert cpu_threads(3, 2) == 3


def test_one_process_needs_no_launcher(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("WORLD_SIZE", raising=False)
    assert init_distributed("cpu") == Distributed()
    relaunch(1, "pipeline/pretrain.py", [])  # returns: nothing to start
    monkeypatch.setenv("LOCAL_RANK", "0")
    relaunch(2, "pipeline/pretrain.py", [])  # already under torchrun: returns


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _worker(rank: int, port: int, out: str) -> None:
    """One of two training processes (what torchrun starts), on the CPU with gloo."""
    os.environ.update({"MASTER_ADDR": "127.0.0.1", "MASTER_PORT": str(port),
                       "WORLD_SIZE": "2", "RANK": str(rank), "LOCAL_RANK": str(rank),
                       "LOCAL_WORLD_SIZE": "2"})
    ddp = init_distributed("cpu")
    data = profile("smoke")
    env_cfg = from_dict(EnvConfig, data["env"] | {"num_envs": 8}, "env")
    pre = from_dict(PretrainConfig, data["pretrain"], "pretrain")
    ckpt = tiny_checkpoint()
    torch.manual_seed(ddp.seed(0))  # different initial weights on each rank
    env = TrackingEnv(process_env_config(env_cfg, ddp), ckpt, tiny_buffer(ckpt),
                      seed=ddp.seed(0))
    alg = make_ppo(env, pre, "cpu", ddp)
    initial = {k: v.clone() for k, v in alg.actor.state_dict().items()}
    alg.train_mode()
    pairs = PairBuffer.empty()
    obs = env.get_observations()
    ppo_iteration(env, alg, obs, pre.num_steps_per_env, EpisodeTracker(env.num_envs), 0,
                  on_step=pairs.add_from)
    freeze_all_but_decoder(ckpt.model)
    opt = torch.optim.Adam(decoder_parameters(ckpt.model), lr=1e-2)
    losses = update_decoder(ckpt, opt, pairs, 2, 2, 1.0, torch.Generator().manual_seed(rank),
                            ddp)
    torch.save({"initial": initial, "actor": alg.actor.state_dict(),
                "decoder": [p.detach().clone() for p in decoder_parameters(ckpt.model)],
                "losses": losses, "states": torch.cat(pairs.state), "num_envs": env.num_envs},
               Path(out) / f"rank{rank}.pt")
    env.close()
    ddp.close()


@pytest.mark.slow
def test_two_gloo_processes_hold_the_same_actor_and_decoder(tmp_path: Path) -> None:
    mp.start_processes(_worker, args=(_free_port(), str(tmp_path)), nprocs=2,
                       start_method="spawn")
    r0, r1 = (torch.load(tmp_path / f"rank{r}.pt", weights_only=True) for r in (0, 1))
    assert r0["num_envs"] == r1["num_envs"] == 4  # each its half of the 8 robots
    for key, value in r0["initial"].items():  # rank 0's initial weights, everywhere
        assert torch.equal(value, r1["initial"][key]), key
    changed = False
    for key, value in r0["actor"].items():
        assert torch.equal(value, r1["actor"][key]), key
        changed |= not torch.equal(value, r0["initial"][key])
    assert changed  # the update moved the actor: equal because the gradients were averaged
    # different robots (seeds), different pairs; one decoder and the same losses
    assert not torch.equal(r0["states"], r1["states"])
    for a, b in zip(r0["decoder"], r1["decoder"], strict=True):
        assert torch.equal(a, b)
    assert r0["losses"] == r1["losses"]


def _pairs_of(rank: int, n: int = 24) -> PairBuffer:
    """``n`` (latent sample, state) pairs of the tiny model, different on each rank."""
    ckpt = tiny_checkpoint()
    g = torch.Generator().manual_seed(100 + rank)
    c = ckpt.model.latent_channels
    params = [torch.rand(n, c, generator=g) - 0.5, 1 + torch.rand(n, c, generator=g),
              torch.rand(n, c, generator=g), 0.1 * torch.randn(n, c, generator=g)]
    with torch.no_grad():
        state = ckpt.denormalize(ckpt.model.decode_target(*params))
    state = state + 0.2 * torch.randn(state.shape, generator=g)
    return PairBuffer(*([x] for x in params), [state])


def _decoder_worker(rank: int, port: int, out: str) -> None:
    """One of two processes: BMI's decoder update on its own pairs, gradients averaged."""
    os.environ.update({"MASTER_ADDR": "127.0.0.1", "MASTER_PORT": str(port),
                       "WORLD_SIZE": "2", "RANK": str(rank), "LOCAL_RANK": str(rank),
                       "LOCAL_WORLD_SIZE": "2"})
    ddp = init_distributed("cpu")
    ckpt = tiny_checkpoint()
    freeze_all_but_decoder(ckpt.model)
    opt = torch.optim.SGD(decoder_parameters(ckpt.model), lr=1.0)
    losses = update_decoder(ckpt, opt, _pairs_of(rank), 1, 1, 1.0,
                            torch.Generator().manual_seed(rank), ddp)
    torch.save({"losses": losses,
                "decoder": [p.detach().clone() for p in decoder_parameters(ckpt.model)]},
               Path(out) / f"decoder{rank}.pt")
    ddp.close()


@pytest.mark.slow
def test_two_processes_take_the_step_of_one_process_on_the_union_of_their_pairs(
        tmp_path: Path) -> None:
    """The stop rule reads the all-reduced loss: it is the loss of one process holding
    both processes' pairs, and the decoder step is that process's step (one minibatch of
    equal size per process, batch norms frozen: the mean of the two means is the mean).
    Plain SGD at rate 1, so that the step is the gradient itself: Adam's first step is
    about lr x sign(gradient), which hides a wrong gradient scale and turns a rounding
    difference in a near-zero gradient element into a step of up to lr."""
    mp.start_processes(_decoder_worker, args=(_free_port(), str(tmp_path)), nprocs=2,
                       start_method="spawn")
    r0, r1 = (torch.load(tmp_path / f"decoder{r}.pt", weights_only=True) for r in (0, 1))
    ckpt = tiny_checkpoint()
    freeze_all_but_decoder(ckpt.model)
    a, b = _pairs_of(0), _pairs_of(1)
    union = PairBuffer(*([torch.cat(getattr(a, n) + getattr(b, n))] for n in
                         ("phase", "frequency", "amplitude", "offset", "state")))
    opt = torch.optim.SGD(decoder_parameters(ckpt.model), lr=1.0)
    losses = update_decoder(ckpt, opt, union, 1, 1, 1.0, torch.Generator().manual_seed(0))
    assert r0["losses"] == r1["losses"]
    for key, value in losses.items():
        assert r0["losses"][key] == pytest.approx(value, rel=1e-5), key
    for mine, theirs in zip(decoder_parameters(ckpt.model), r0["decoder"], strict=True):
        assert torch.allclose(mine, theirs, atol=1e-6)


def _stage(script: str, *args: str) -> str:
    """A stage script as DVC runs it (it starts torchrun itself); its output."""
    proc = subprocess.run([sys.executable, str(ROOT / "pipeline" / script), *args],
                          capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-3000:]
    return proc.stdout


@pytest.mark.slow
def test_pretrain_stage_on_two_processes_writes_once_and_resumes(tmp_path: Path) -> None:
    """One stage command (DVC's) starts torchrun itself; rank 0 writes; resume works."""
    files = write_latent_files(tmp_path)
    data = profile("smoke")

    def run(iterations: int) -> str:
        data["pretrain"] |= {"nproc_per_node": 2, "iterations": iterations,
                             "checkpoint_interval": 1}
        params = tmp_path / "params.yaml"
        params.write_text(yaml.safe_dump(data))
        return _stage("pretrain.py", "--params", str(params), "--variant", "scae",
                      "--model", str(files["model"]), "--buffer", str(files["buffer"]),
                      "--out", str(tmp_path / "out"), "--checkpoints", str(tmp_path / "ckpt"))

    text = run(2)
    assert "starting 2 processes" in text
    assert text.count("[scae] done in") == 1  # rank 0 alone reports and writes
    summary = json.loads((tmp_path / "out/summary.json").read_text())
    assert summary["iterations"] == 2
    assert "resuming from" in run(3)
    policy = ckpt_io.load_policy(tmp_path / "out/policy.pt")
    assert policy["iteration"] == 3 and len(policy["history"]) == 3
    assert json.loads((tmp_path / "out/summary.json").read_text())["resumed_from"] == 2


@pytest.mark.slow
def test_finetune_stage_on_two_processes(tmp_path: Path) -> None:
    """BMI on two processes: one decoder (averaged updates) written once by rank 0."""
    files = write_latent_files(tmp_path)
    data = profile("smoke")
    data["finetune"]["decoder_learning_rate"] = 1e-3  # a visible change in two iterations
    (tmp_path / "one.yaml").write_text(yaml.safe_dump(data))
    common = ["--model", str(files["model"]), "--buffer", str(files["buffer"])]
    _stage("pretrain.py", "--params", str(tmp_path / "one.yaml"), *common, "--variant", "scae",
           "--out", str(tmp_path / "pre"), "--checkpoints", str(tmp_path / "ckpt"))
    data["pretrain"]["nproc_per_node"] = 2
    (tmp_path / "two.yaml").write_text(yaml.safe_dump(data))
    text = _stage("finetune.py", "--params", str(tmp_path / "two.yaml"), *common,
                  "--policy", str(tmp_path / "pre/policy.pt"),
                  "--prepared", str(write_prepared_files(tmp_path)),
                  "--out", str(tmp_path / "ft"))
    assert text.count("[bmi] done in") == 1
    summary = json.loads((tmp_path / "ft/summary.json").read_text())
    assert summary["decoder_changed"] and not summary["encoder_changed"]
    assert summary["iterations"] == data["finetune"]["iterations"]
