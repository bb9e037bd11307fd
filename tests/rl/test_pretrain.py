"""pretrain: smoke run, summary, resume, SIGTERM / SIGKILL, NaN, same seed twice."""

from __future__ import annotations

import dataclasses
import json
import os
import runpy
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
import yaml

from bmi.config import EnvConfig, PretrainConfig, from_dict
from bmi.env.tracking_env import TrackingEnv
from bmi.errors import BmiError
from bmi.rl import checkpoint as ckpt_io
from bmi.rl.episodes import EpisodeTracker
from bmi.rl.ppo import make_ppo
from bmi.rl.ppo_iteration import ppo_iteration
from bmi.rl.summary import summarize
from tests.conftest import ROOT, profile
from tests.env.conftest import write_latent_files


@pytest.fixture(scope="module")
def inputs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    return write_latent_files(tmp_path_factory.mktemp("latent"))


def main(argv: list[str]) -> None:
    """``pipeline/pretrain.py`` run as DVC runs it, in this process (so that a test can
    patch bmi's classes)."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(sys, "argv", [str(ROOT / "pipeline/pretrain.py"), *argv])
        runpy.run_path(str(ROOT / "pipeline/pretrain.py"), run_name="__main__")


def _params(tmp: Path, **pretrain: object) -> Path:
    data = profile("smoke")
    data["pretrain"].update(pretrain)
    path = tmp / "params.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _args(inputs: dict[str, Path], tmp: Path, params: Path, out: str = "out") -> list[str]:
    return ["--params", str(params), "--variant", "scae", "--model", str(inputs["model"]),
            "--buffer", str(inputs["buffer"]), "--out", str(tmp / out),
            "--checkpoints", str(tmp / "ckpt")]


def test_smoke_run_writes_policy_summary_and_curves(inputs: dict[str, Path],
                                                     tmp_path: Path) -> None:
    main(_args(inputs, tmp_path, _params(tmp_path, iterations=3, checkpoint_interval=2)))
    out = tmp_path / "out"
    summary = json.loads((out / "summary.json").read_text())
    for key in ("mean_reward_first", "mean_reward_last", "mean_episode_length_first",
                "mean_episode_length_last", "env_steps_per_s"):
        assert key in summary
    assert summary["iterations"] == 3 and summary["resumed_from"] == 0
    for key in ("learning_rate_median", "learning_rate_step_median",
                "learning_rate_floor_share", "kl_update_median"):
        assert summary[key] is not None, key
    assert summary["env_steps_per_s"] > 0
    policy = ckpt_io.load_policy(out / "policy.pt")
    assert policy["iteration"] == 3 and len(policy["history"]) == 3
    assert "actor_state_dict" in policy and "obs_normalizer._mean" in " ".join(
        policy["actor_state_dict"])
    for name in ("mean_reward", "mean_episode_length", "learning_rate", "action_std",
                 "env_steps_per_s", "Episode_Reward/track_lin_vel", "Episode_Reward/torque",
                 "ppo/kl_mean", "ppo/kl_max", "ppo/kl_update", "ppo/clip_fraction",
                 "ppo/explained_variance", "ppo/value_loss", "ppo/learning_rate_mean"):
        tsv = out / "live/plots/metrics" / f"{name}.tsv"
        assert tsv.is_file(), name
    assert list((out / "tensorboard").glob("events.out.tfevents.*"))
    assert [p.name for p in (tmp_path / "ckpt").iterdir()] == ["iter_3.pt"]


def test_longer_run_resumes_and_other_params_do_not(inputs: dict[str, Path],
                                                   tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str],
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    spread: list[int] = []
    original = TrackingEnv.spread_time_outs
    monkeypatch.setattr(TrackingEnv, "spread_time_outs",
                        lambda env: spread.append(env.common_step_counter) or original(env))
    main(_args(inputs, tmp_path, _params(tmp_path, iterations=2, checkpoint_interval=1)))
    assert spread == []  # a fresh run starts every episode together, at full length
    main(_args(inputs, tmp_path, _params(tmp_path, iterations=4, checkpoint_interval=1)))
    assert "resuming from" in capsys.readouterr().out
    assert spread == [0]  # a resumed one spreads its time-outs before its first step
    summary = json.loads((tmp_path / "out/summary.json").read_text())
    assert summary["iterations"] == 4 and summary["resumed_from"] == 2
    assert len(ckpt_io.load_policy(tmp_path / "out/policy.pt")["history"]) == 4
    # a different entropy coefficient is a different run: it starts from scratch
    ppo = profile("smoke")["pretrain"]["ppo"] | {"entropy_coef": 0.02}
    main(_args(inputs, tmp_path, _params(tmp_path, iterations=5, ppo=ppo)))
    assert "resuming" not in capsys.readouterr().out
    assert json.loads((tmp_path / "out/summary.json").read_text())["resumed_from"] == 0


def _spawn(inputs: dict[str, Path], tmp: Path, params: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen([sys.executable, str(ROOT / "pipeline/pretrain.py"),
                             *_args(inputs, tmp, params)], cwd=tmp, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_checkpoint(tmp: Path, proc: subprocess.Popen, timeout: float = 60) -> None:
    end = time.monotonic() + timeout
    while not list((tmp / "ckpt").glob("iter_*.pt")):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < end, "no checkpoint appeared"
        time.sleep(0.05)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_interrupted_run_leaves_no_output_and_resumes(inputs: dict[str, Path], tmp_path: Path,
                                                      sig: signal.Signals) -> None:
    params = _params(tmp_path, iterations=400, checkpoint_interval=2)
    proc = _spawn(inputs, tmp_path, params)
    _wait_for_checkpoint(tmp_path, proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    out = tmp_path / "out"
    assert not (out / "policy.pt").exists() and not (out / "summary.json").exists()
    assert not list(out.glob(".*.part")) or sig == signal.SIGKILL
    if sig == signal.SIGTERM:
        assert proc.returncode == 2
        assert "error: stopped by SIGTERM after iteration" in err and "Traceback" not in err
    else:
        assert proc.returncode == -signal.SIGKILL
    saved = max(int(p.stem.split("_")[1]) for p in (tmp_path / "ckpt").glob("iter_*.pt"))
    shorter = _params(tmp_path, iterations=saved + 2, checkpoint_interval=2)
    rerun = subprocess.run([sys.executable, str(ROOT / "pipeline/pretrain.py"),
                            *_args(inputs, tmp_path, shorter)], cwd=tmp_path,
                           env={**os.environ, "PYTHONPATH": str(ROOT)}, capture_output=True,
                           text=True, check=True)
    assert f"iteration {saved})" in rerun.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["resumed_from"] == saved and summary["iterations"] == saved + 2


def test_nan_in_training_names_the_iteration(inputs: dict[str, Path]) -> None:
    from bmi.latent.buffer import LatentBuffer
    from bmi.latent.checkpoint import load_latent_model

    data = profile("smoke")
    env = TrackingEnv(from_dict(EnvConfig, data["env"], "env"),
                      load_latent_model(inputs["model"]), LatentBuffer.load(inputs["buffer"]), 0)
    cfg = from_dict(PretrainConfig, data["pretrain"], "pretrain")
    alg = make_ppo(env, cfg, "cpu")
    update = alg.update

    def poisoned() -> dict[str, float]:
        losses = update()
        with torch.no_grad():
            next(alg.actor.parameters()).fill_(float("nan"))
        return losses

    alg.update = poisoned  # type: ignore[method-assign]
    obs = env.get_observations()
    tracker = EpisodeTracker(env.num_envs)
    with pytest.raises(BmiError, match="training diverged at iteration 7: non-finite "
                                       "parameter actor"):
        ppo_iteration(env, alg, obs, cfg.num_steps_per_env, tracker, iteration=7)
    env.close()


def test_same_seed_same_summary(inputs: dict[str, Path], tmp_path: Path) -> None:
    params = _params(tmp_path, iterations=3)
    main(_args(inputs, tmp_path / "a", params))
    main(_args(inputs, tmp_path / "b", params))
    a, b = (json.loads((tmp_path / x / "out/summary.json").read_text()) for x in "ab")
    timing = {"env_steps_per_s"}
    assert {k: v for k, v in a.items() if k not in timing} == \
        {k: v for k, v in b.items() if k not in timing}
    pa, pb = (ckpt_io.load_policy(tmp_path / x / "out/policy.pt") for x in "ab")
    for key, value in pa["actor_state_dict"].items():
        assert torch.equal(value, pb["actor_state_dict"][key]), key


def test_summary_first_and_last_are_five_percent_means() -> None:
    rows = [{"mean_reward": float(i), "mean_episode_length": 10.0 * i,
             "mean_step_reward": 0.1, "env_steps_per_s": 100.0 + i,
             "learning_rate": 1e-5 if i < 10 else 1e-3 * i, "ppo/learning_rate_mean": 2e-4,
             "action_std": 1.0} for i in range(40)]
    rows[0]["mean_reward"] = float("nan")  # no finished episode yet
    s = summarize(rows, "fld", 0, min_learning_rate=1e-5)
    assert s["mean_reward_first"] == 1.0  # iterations 0, 1: only 1 is defined
    assert s["mean_reward_last"] == 38.5 and s["mean_episode_length_last"] == 385.0
    assert s["env_steps_per_s"] == 119.5
    # 10 of 40 iterations ended at the floor; sorted, 10 x 1e-5 then 10e-3 .. 39e-3: the
    # 20th and 21st values are 19e-3 and 20e-3
    assert s["learning_rate_floor_share"] == 0.25
    assert s["learning_rate_median"] == pytest.approx((19e-3 + 20e-3) / 2)
    assert s["learning_rate_step_median"] == pytest.approx(2e-4)
    assert s["kl_update_median"] is None  # no iteration measured it
    # the mean over iterations 80 .. 99 of episode lengths 10 i: 895; 300 not reached
    assert s["episode_length_at"] == {}
    long = summarize([rows[0] | {"mean_episode_length": 10.0 * i} for i in range(120)],
                     "fld", 0, min_learning_rate=1e-5)
    assert long["episode_length_at"] == {"100": pytest.approx(895.0)}


def test_run_settings_and_timings_leave_the_outputs_byte_identical(
        inputs: dict[str, Path], tmp_path: Path) -> None:
    """Two runs that differ in checkpoint interval and thread count (and so in timings)
    write the same policy.pt and config.yaml, byte for byte."""
    for name, interval, nthread in (("a", 1, 1), ("b", 2, 2)):
        data = profile("smoke")
        data["pretrain"].update(iterations=3, checkpoint_interval=interval)
        data["env"]["nthread"] = nthread
        params = tmp_path / f"{name}.yaml"
        params.write_text(yaml.safe_dump(data))
        main(_args(inputs, tmp_path / name, params))
    for output in ("policy.pt", "config.yaml"):
        a, b = ((tmp_path / x / "out" / output).read_bytes() for x in "ab")
        assert a == b, output
    policy = ckpt_io.load_policy(tmp_path / "a/out/policy.pt")
    assert not set(ckpt_io.TIMINGS) & {k for row in policy["history"] for k in row}
    assert "checkpoint_interval" not in policy["meta"]["pretrain"]
    assert "nthread" not in policy["meta"]["env"]
    # the resumable checkpoint keeps the timings (a resumed summary covers every iteration)
    kept = ckpt_io.load_policy(tmp_path / "a/ckpt/iter_3.pt")
    assert all("env_steps_per_s" in row for row in kept["history"])


def test_the_noise_schedules_by_hand() -> None:
    policy = profile("smoke")["pretrain"]["policy"]
    cfg = from_dict(PretrainConfig, profile("smoke")["pretrain"] | {"policy": policy | {
        "noise": "linear", "init_noise_std": 1.0, "final_noise_std": 0.2,
        "noise_iterations": 4}}, "pretrain").policy
    assert [cfg.noise_std(i) for i in (0, 1, 2, 4, 9)] == pytest.approx([1.0, 0.8, 0.6, 0.2,
                                                                         0.2])
    fixed = dataclasses.replace(cfg, noise="fixed")
    assert fixed.noise_std(0) == fixed.noise_std(100) == 1.0
    assert dataclasses.replace(cfg, noise="learned").noise_std(3) is None
    with pytest.raises(BmiError, match="pretrain.policy.noise"):
        from_dict(PretrainConfig, profile("smoke")["pretrain"] | {"policy": policy | {
            "noise": "cosine"}}, "pretrain")
    with pytest.raises(BmiError, match="pretrain.policy.final_noise_std"):
        from_dict(PretrainConfig, profile("smoke")["pretrain"] | {"policy": policy | {
            "final_noise_std": 0.0}}, "pretrain")


@pytest.mark.parametrize("noise", ["linear", "fixed", "learned"])
def test_a_scheduled_std_is_the_schedules_at_every_iteration_and_ppo_leaves_it(
        inputs: dict[str, Path], tmp_path: Path, noise: str) -> None:
    policy = profile("smoke")["pretrain"]["policy"] | {
        "noise": noise, "init_noise_std": 0.8, "final_noise_std": 0.3, "noise_iterations": 2}
    main(_args(inputs, tmp_path, _params(tmp_path, iterations=4, policy=policy)))
    history = ckpt_io.load_policy(tmp_path / "out/policy.pt")["history"]
    stds = [row["action_std"] for row in history]  # after each iteration's update
    if noise == "learned":  # PPO moves it from 0.8
        assert all(s != pytest.approx(0.8, abs=1e-7) for s in stds)
    else:
        expected = [0.8, 0.55, 0.3, 0.3] if noise == "linear" else [0.8] * 4
        assert stds == pytest.approx(expected, abs=1e-6)
