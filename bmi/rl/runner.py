"""The frame of a policy-learning stage, in the manner of rsl-rl's ``OnPolicyRunner``.

``Runner`` does what pretraining and fine-tuning share, in this order:

1. relaunch: with ``pretrain.nproc_per_node`` G > 1, the stage's script again on G
   processes (``bmi.rl.distributed.relaunch``), then the process group, the device and
   the CUDA allocator;
2. ``build``: the seed, the tracking env (physics recording off) and PPO;
3. ``resume``: the newest checkpoint of the same run, if one is there (pretraining);
4. ``learn``: PPO iterations with a checkpoint every ``pretrain.checkpoint_interval`` and
   on SIGTERM (which stops after the current iteration), the metrics logged, the progress
   line printed (pretraining; fine-tuning's loop is ``bmi.rl.bilevel.run_bmi``);
5. ``finish``: the env and the process group closed; then rank 0 saves the outputs
   (``save_pretrained``, ``save_finetuned``), each written only at the end.

Fine-tuning starts from a pretrained policy (``restore_pretrained``) instead of
``resume``.
"""

from __future__ import annotations

import shutil
import signal
from pathlib import Path
from typing import Any

import torch

from bmi.config import EnvConfig, PretrainConfig
from bmi.env.tracking_env import TrackingEnv
from bmi.errors import BmiError
from bmi.io import sha256, write_json, write_yaml
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import LatentCheckpoint, save_latent_model
from bmi.perf import tune_allocator
from bmi.rl import checkpoint as ckpt_io
from bmi.rl.bilevel import BmiRun, reset_learning_rate
from bmi.rl.distributed import init_distributed, process_env_config, relaunch
from bmi.rl.episodes import EpisodeTracker
from bmi.rl.monitored_ppo import MonitoredPPO
from bmi.rl.ppo import make_ppo, set_noise_std
from bmi.rl.ppo_iteration import ppo_iteration
from bmi.rl.summary import summarize
from bmi.stage import Progress
from bmi.writer import MetricsWriter, NullWriter


class StopRequest:
    """SIGTERM sets ``requested``; the loop checkpoints and stops after the iteration."""

    def __init__(self) -> None:
        self.requested = False
        signal.signal(signal.SIGTERM, self._handle)

    def _handle(self, signum: int, frame: object) -> None:
        self.requested = True


class Runner:
    """Set-up, resume, checkpoints, SIGTERM and outputs of a PPO stage on ``cfg``'s
    device(s). ``script`` and ``argv``: the stage's own, for the relaunch on G processes."""

    def __init__(self, script: str, argv: list[str] | None, cfg: PretrainConfig) -> None:
        relaunch(cfg.nproc_per_node, script, argv)  # G > 1: the script again on G processes
        self.cfg = cfg
        self.ddp = init_distributed(cfg.device)
        self.device = self.ddp.device(cfg.device)
        tune_allocator()
        self.env: TrackingEnv
        self.alg: MonitoredPPO
        self.history: list[dict[str, float]] = []
        self.resumed_from = 0

    @property
    def is_main(self) -> bool:
        return self.ddp.is_main

    def build(self, env_cfg: EnvConfig, latent: LatentCheckpoint, buffer: LatentBuffer,
              seed: int) -> None:
        """The env on ``latent``'s references (already on ``self.device``) and PPO, each
        process seeded with its own ``ddp.seed(seed)``."""
        torch.manual_seed(self.ddp.seed(seed))
        self.env = TrackingEnv(process_env_config(env_cfg, self.ddp), latent, buffer,
                               seed=self.ddp.seed(seed), device=self.device)
        self.env.record_physics = False
        self.alg = make_ppo(self.env, self.cfg, self.device, self.ddp)

    def restore_pretrained(self, policy: dict[str, Any], path: Path,
                           learning_rate: float | None) -> None:
        """Fine-tuning's start: the pretrained policy, optimiser and env learning state
        (``path``: the same file on every process), PPO's rate restarted at
        ``learning_rate`` (None: continued), and random first time limits (the pretrained
        robots survive: no burst of time-outs)."""
        ckpt_io.restore(self.alg, policy, path, env=self.env)
        if learning_rate is not None:
            reset_learning_rate(self.alg, learning_rate)
        self.env.spread_time_outs()  # the pretrained robots survive: no burst of time-outs

    def writer(self, out: Path) -> MetricsWriter | NullWriter:
        """Rank 0 logs (dvclive and TensorBoard under ``out``); the others log nothing."""
        return MetricsWriter(out) if self.is_main else NullWriter()

    def resume(self, checkpoints: Path, run_id: str, label: str) -> None:
        """Continue from the newest checkpoint of run ``run_id`` in ``checkpoints`` (at most
        ``cfg.iterations``): policy, optimiser, env learning state, history, RNG."""
        found = ckpt_io.latest(checkpoints, run_id, self.cfg.iterations)
        if found is None:
            return
        path, data = found
        ckpt_io.restore(self.alg, data, path, env=self.env)
        self.history = list(data["history"])
        if "rng" in data["meta"] and self.is_main:  # rank 0's; the others draw anew
            torch.set_rng_state(data["meta"]["rng"])
        else:
            torch.manual_seed(self.ddp.seed(self.cfg.seed) + 1_000_003 * data["iteration"])
        self.env.spread_time_outs()  # a fresh batch would otherwise time out all at once
        self.resumed_from = len(self.history)
        print(f"[{label}] resuming from {path} (iteration {data['iteration']})")

    def learn(self, out: Path, checkpoints: Path, run_id: str, meta: dict[str, Any],
              label: str, keep_every: int = 0) -> Progress:
        """PPO iterations from ``resumed_from`` to ``cfg.iterations``, logged under ``out``;
        a checkpoint every ``checkpoint_interval`` (older ones pruned but every
        ``keep_every``-th) and on SIGTERM, which then raises ``BmiError``."""
        cfg, stop = self.cfg, StopRequest()
        if self.is_main:
            out.mkdir(parents=True, exist_ok=True)
            shutil.rmtree(out / "tensorboard", ignore_errors=True)  # logged anew
        tracker = EpisodeTracker(self.env.num_envs)
        obs = self.env.get_observations().to(self.device)
        self.alg.train_mode()
        progress = Progress(label, cfg.iterations, first=self.resumed_from)
        with self.writer(out) as writer:
            for step, row in enumerate(self.history):
                writer.log(step, row)
            for it in range(self.resumed_from, cfg.iterations):
                set_noise_std(self.alg, cfg.policy, it)
                obs, metrics = ppo_iteration(self.env, self.alg, obs, cfg.num_steps_per_env,
                                             tracker, it)
                self.history.append(metrics)
                writer.log(it, metrics)
                done = it + 1
                stopping = self.ddp.any(stop.requested)  # all processes stop after the same
                if self.is_main:
                    progress.print(done, f"{metrics['env_steps_per_s']:.0f} steps/s  "
                                         f"reward {metrics['mean_reward']:.3f}  "
                                         f"episode {metrics['mean_episode_length']:.1f}")
                if self.is_main and done < cfg.iterations and (
                        done % cfg.checkpoint_interval == 0 or stopping):
                    self.checkpoint(checkpoints / f"iter_{done}.pt", done, run_id, meta,
                                    keep_every)
                if stopping:
                    raise BmiError(f"stopped by SIGTERM after iteration {done}; a checkpoint "
                                   f"is in {checkpoints}: rerun to resume")
        return progress

    def checkpoint(self, path: Path, iteration: int, run_id: str, meta: dict[str, Any],
                   keep_every: int) -> None:
        """A resumable checkpoint (with the RNG state); older ones in its folder pruned."""
        ckpt_io.save_policy(path, self.alg, iteration, self.history, run_id,
                            meta | {"rng": torch.get_rng_state()}, self.env.learning_state())
        ckpt_io.prune(path.parent, keep=path, every=keep_every)

    def finish(self) -> bool:
        """Close the env and the process group; True on the process that writes outputs."""
        self.env.close()
        self.ddp.close()
        return self.is_main

    def save_pretrained(self, out: Path, checkpoints: Path, run_id: str,
                        meta: dict[str, Any], resolved: dict[str, Any], label: str,
                        keep_every: int = 0) -> dict[str, Any]:
        """The final checkpoint (a longer run continues from it), then ``config.yaml``,
        ``summary.json`` and ``policy.pt`` (history without timings) in ``out``."""
        iterations = self.cfg.iterations
        self.checkpoint(checkpoints / f"iter_{iterations}.pt", iterations, run_id, meta,
                        keep_every)
        summary = summarize(self.history, label, self.resumed_from,
                            self.cfg.ppo.min_learning_rate)
        write_yaml(out / "config.yaml", resolved)
        write_json(out / "summary.json", summary)
        ckpt_io.save_policy(out / "policy.pt", self.alg, iterations,
                            ckpt_io.without_timings(self.history), run_id, meta,
                            self.env.learning_state())
        return summary

    def save_finetuned(self, out: Path, latent: LatentCheckpoint, result: BmiRun,
                       summary: dict[str, Any], resolved: dict[str, Any],
                       sources: dict[str, Path]) -> None:
        """``config.yaml``, ``summary.json``, the fine-tuned ``model.pt`` and ``policy.pt``
        in ``out``; ``sources``: the ``model``, ``buffer`` and ``policy`` it started from."""
        run, finetune = resolved["run"], resolved["finetune"]
        write_yaml(out / "config.yaml", resolved)
        write_json(out / "summary.json", summary)
        save_latent_model(out / "model.pt", latent.model, latent.mean, latent.std, "bmi",
                          latent.beta, latent.config | {
                              "finetune": finetune, "run": run,
                              "finetuned_from": sha256(sources["model"])})
        meta = {"variant": "bmi", "run": run, "model_sha256": sha256(out / "model.pt"),
                "buffer_sha256": sha256(sources["buffer"]),
                "pretrained_from": sha256(sources["policy"])}
        ckpt_io.save_policy(out / "policy.pt", self.alg, len(result.history),
                            ckpt_io.without_timings(result.history), ckpt_io.fingerprint(meta),
                            meta | resolved, self.env.learning_state())
