"""BMI fine-tuning: the decoder update's mechanics, the bi-level loop, the stage's outputs.

The stage runs as a subprocess (``pipeline/finetune.py``); the loop and the update are
driven directly through ``bmi.rl``.
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch
import yaml

from bmi.config import STATE_GROUP_NAMES, EnvConfig, FinetuneConfig, PretrainConfig, from_dict
from bmi.env.tracking_env import TrackedStep, TrackingEnv
from bmi.errors import BmiError
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import LatentCheckpoint, load_latent_model
from bmi.rl import checkpoint as ckpt_io
from bmi.rl.bilevel import reset_learning_rate, run_bmi
from bmi.rl.bmi_decoder import (
    LOSS_KEYS,
    STATE_GROUPS,
    PairBuffer,
    decoder_loss,
    decoder_losses,
    decoder_optimizer,
    decoder_parameters,
    freeze_all_but_decoder,
    state_weights,
    update_decoder,
)
from bmi.rl.ppo import make_ppo
from tests.conftest import ROOT, profile
from tests.env.conftest import (
    tiny_buffer,
    tiny_checkpoint,
    write_latent_files,
    write_prepared_files,
)


def _stage(tmp: Path, script: str, *args: str) -> None:
    proc = subprocess.run([sys.executable, str(ROOT / "pipeline" / script), *args], cwd=tmp,
                          capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr[-3000:]


@pytest.fixture(scope="module")
def stage_outputs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("bmi")
    write_latent_files(tmp)
    buffer = LatentBuffer.load(tmp / "buffer.pt")  # motions the drift figures measure
    dataclasses.replace(buffer, motion_names=["kick", "jump"]).save(tmp / "buffer.pt")
    data = profile("smoke")
    write_prepared_files(tmp)
    data["finetune"] |= {"decoder_learning_rate": 1e-3, "drift_interval": 1}  # visible moves
    (tmp / "params.yaml").write_text(yaml.safe_dump(data))
    common = ["--params", "params.yaml", "--model", "model.pt", "--buffer", "buffer.pt"]
    _stage(tmp, "pretrain.py", *common, "--variant", "scae", "--out", "pre",
           "--checkpoints", "ckpt")
    for run in ("bmi", "control"):
        _stage(tmp, "finetune.py", *common, "--run", run, "--policy", "pre/policy.pt",
               "--prepared", "prepared", "--out", run)
    return {"tmp": tmp, "model": tmp / "model.pt", "buffer": tmp / "buffer.pt",
            "ft": tmp / "bmi", "control": tmp / "control"}


def test_encoder_bit_identical_decoder_changed(stage_outputs: dict[str, Path]) -> None:
    before = torch.load(stage_outputs["model"], weights_only=True)["state_dict"]
    after = torch.load(stage_outputs["ft"] / "model.pt", weights_only=True)["state_dict"]
    assert before.keys() == after.keys()
    encoder = [k for k in before if not k.startswith("decoder_")]
    decoder = [k for k in before if k.startswith("decoder_")]
    assert encoder and decoder
    for k in encoder:
        assert torch.equal(before[k], after[k]), k  # includes every batch-norm statistic
    assert any(not torch.equal(before[k], after[k]) for k in decoder)
    running = [k for k in decoder if k.endswith("running_mean")]
    assert running and any(not torch.equal(before[k], after[k]) for k in running)  # train BN
    summary = json.loads((stage_outputs["ft"] / "summary.json").read_text())
    assert summary["encoder_changed"] is False and summary["decoder_changed"] is True
    assert summary["latent_distance"] > 0 and summary["motion_distance"] > 0
    assert summary["update_decoder"] is True and summary["run"] == "bmi"
    assert set(summary["decoder_motion_by_group_last"]) == set(STATE_GROUPS)
    assert sum(summary["decoder_motion_by_group_first"].values()) == pytest.approx(
        summary["decoder_motion_loss_first"], rel=1e-6)
    by_dim = summary["decoder_motion_by_dimension_first"]
    assert len(by_dim) == 27 and "left_knee" in " ".join(by_dim)
    # the first D, original decoder, measured before the first update (the loss is a mean
    # over its updates' minibatches, so the two agree only roughly)
    assert sum(by_dim.values()) > 0 and len(summary["decoder_motion_by_dimension_last"]) == 27


def test_the_control_run_never_touches_the_decoder(stage_outputs: dict[str, Path]) -> None:
    before = torch.load(stage_outputs["model"], weights_only=True)["state_dict"]
    after = torch.load(stage_outputs["control"] / "model.pt", weights_only=True)["state_dict"]
    for k in before:
        assert torch.equal(before[k], after[k]), k
    summary = json.loads((stage_outputs["control"] / "summary.json").read_text())
    assert summary["decoder_changed"] is False and summary["motion_distance"] == 0.0
    assert summary["update_decoder"] is False and summary["decoder_stopped_at"] is None
    # same PPO budget as BMI's run: the policy learned
    bmi = ckpt_io.load_policy(stage_outputs["ft"] / "policy.pt")
    control = ckpt_io.load_policy(stage_outputs["control"] / "policy.pt")
    assert bmi["iteration"] == control["iteration"] == profile("smoke")["finetune"]["iterations"]
    pre = ckpt_io.load_policy(stage_outputs["tmp"] / "pre/policy.pt")
    assert any(not torch.equal(a, b) for a, b in zip(pre["actor_state_dict"].values(),
                                                     control["actor_state_dict"].values(),
                                                     strict=True))


def test_outputs_load_like_any_other(stage_outputs: dict[str, Path]) -> None:
    tuned = load_latent_model(stage_outputs["ft"] / "model.pt")
    buffer = LatentBuffer.load(stage_outputs["buffer"])
    assert tuned.variant == "bmi"
    assert tuned.model.encoder_digest() == buffer.encoder_digest  # the SCAE buffer still fits
    policy = ckpt_io.load_policy(stage_outputs["ft"] / "policy.pt")
    assert policy["iteration"] == profile("smoke")["finetune"]["iterations"]
    plots = stage_outputs["ft"] / "live/plots/metrics"
    for term in ("decoder/motion", "decoder/latent", "decoder/check/motion_last_frame",
                 "decoder/by_group/leg_joints", "drift/motion_distance",
                 "drift/kick/kick_time_pct", "drift/kick/kick_foot_peak",
                 "drift/jump/jump_time_pct"):
        assert (plots / f"{term}.tsv").is_file(), term
    # drift: before fine-tuning (distance 0), then after each outer iteration (interval 1)
    distance = (plots / "drift/motion_distance.tsv").read_text().split()[3::2]
    assert len(distance) == 1 + profile("smoke")["finetune"]["iterations"]
    assert float(distance[0]) == 0.0 and float(distance[-1]) > 0
    summary = json.loads((stage_outputs["ft"] / "summary.json").read_text())
    drift = summary["drift"]
    assert [d["outer_iteration"] for d in drift] == [0.0, 1.0, 2.0]
    assert list(summary["drift_at"]) == ["0", "1", "2"]  # the same, by name for dvc exp show
    assert summary["drift_at"]["2"]["motion_distance"] == drift[2]["drift/motion_distance"]
    assert summary["drift_at"]["1"]["kick_time_pct"] == drift[1]["drift/kick/kick_time_pct"]


def test_an_unknown_run_is_one_line(stage_outputs: dict[str, Path]) -> None:
    tmp = stage_outputs["tmp"]
    proc = subprocess.run(
        [sys.executable, str(ROOT / "pipeline/finetune.py"), "--params", "params.yaml",
         "--run", "other", "--model", "model.pt", "--buffer", "buffer.pt", "--policy",
         "pre/policy.pt", "--prepared", "prepared", "--out", "other"],
        cwd=tmp, capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 2 and not (tmp / "other").exists()
    assert proc.stderr == ("error: params.yaml: no fine-tuning run 'other': 'finetune.runs' "
                           "has ['bmi', 'control']\n")


def _pairs(ckpt: LatentCheckpoint, n: int = 16) -> tuple[list[torch.Tensor], torch.Tensor]:
    g = torch.Generator().manual_seed(0)
    c = ckpt.model.latent_channels
    params = [torch.rand(n, c, generator=g) - 0.5, 1 + torch.rand(n, c, generator=g),
              torch.rand(n, c, generator=g), torch.zeros(n, c)]
    with torch.no_grad():
        s_hat = ckpt.denormalize(ckpt.model.decode_target(*params))
    return params, s_hat + 0.1  # every dimension 0.1 off: motion term = 27 * 0.01


def test_decoder_loss_hand_checked_and_update_moves_only_the_decoder() -> None:
    ckpt = tiny_checkpoint()
    ckpt.model.target_frame = 20  # not the window's last frame: the loss must use this one
    freeze_all_but_decoder(ckpt.model)
    params, state = _pairs(ckpt)
    n = len(state)
    g = torch.Generator().manual_seed(1)
    total, motion, latent, per_dim = decoder_loss(ckpt, *params, state, beta=0.0)
    assert motion.item() == pytest.approx(0.27, rel=1e-4) and total.item() == motion.item()
    assert per_dim.shape == (27,) and torch.allclose(per_dim, torch.full((27,), 0.01),
                                                     rtol=1e-3)
    total_b, _, latent_b, _ = decoder_loss(ckpt, *params, state, beta=5.0)
    assert latent_b.item() == pytest.approx(latent.item()) and latent.item() > 0
    assert total_b.item() == pytest.approx(motion.item() + 5.0 * latent.item())
    pairs = PairBuffer.empty()
    pairs.add(TrackedStep(*params, state, torch.ones(n, dtype=torch.bool)))
    pairs.add(TrackedStep(*params, state, torch.arange(n) < 4))  # 4 valid of 16
    assert len(pairs) == 20
    encoder = {k: v.clone() for k, v in ckpt.model.state_dict().items()
               if not k.startswith("decoder_")}
    decoder = [p.clone() for p in decoder_parameters(ckpt.model)]
    opt = torch.optim.Adam(decoder_parameters(ckpt.model), lr=1e-3)
    steps = []
    opt.register_step_post_hook(lambda *_: steps.append(1))
    losses = update_decoder(ckpt, opt, pairs, epochs=2, minibatches=3, beta=1.0, generator=g)
    assert len(steps) == 6  # M2 = epochs x minibatches Adam steps
    assert set(losses) == set(LOSS_KEYS)
    groups = sum(losses[f"decoder/by_group/{k}"] for k in STATE_GROUPS)
    assert groups == pytest.approx(losses["decoder/motion"], rel=1e-6)  # the groups partition
    for k, v in ckpt.model.state_dict().items():
        if k in encoder:
            assert torch.equal(v, encoder[k]), k
    assert any(not torch.equal(a, b) for a, b in zip(decoder, decoder_parameters(ckpt.model),
                                                      strict=True))
    # 20 pairs in 6 minibatches (chunk(6) would make 5 of 4): exactly 6 steps an epoch
    steps.clear()
    update_decoder(ckpt, opt, pairs, epochs=2, minibatches=6, beta=1.0, generator=g)
    assert len(steps) == 12
    with pytest.raises(BmiError, match="20 valid pairs, fewer than 'finetune.decoder_minibat"):
        update_decoder(ckpt, opt, pairs, epochs=1, minibatches=21, beta=1.0, generator=g)


def test_state_weights_weigh_the_minimised_loss_and_leave_the_logged_one() -> None:
    assert tuple(STATE_GROUPS) == STATE_GROUP_NAMES  # what params.yaml's check accepts
    assert state_weights({}) is None and state_weights({"ang_vel": 1.0}) is None  # official
    weights = state_weights({"ang_vel": 0.1, "leg_joints": 2.0})
    assert weights is not None and weights.shape == (27,)
    assert weights.sum().item() == pytest.approx(3 + 3 * 0.1 + 3 + 10 * 2.0 + 8)
    with pytest.raises(BmiError, match="no robot-state group ang; the groups: lin_vel, ang_vel"):
        state_weights({"ang": 0.5})
    ckpt = tiny_checkpoint()
    ckpt.model.target_frame = 20
    params, state = _pairs(ckpt)
    # every dimension's squared error is 0.01 (the test above): 0.01 x (3 + 0.3 + 3 + 20 + 8)
    total, motion, _, _ = decoder_loss(ckpt, *params, state, beta=0.0, weights=weights)
    assert total.item() == pytest.approx(0.343, rel=1e-3)
    assert motion.item() == pytest.approx(0.27, rel=1e-4)  # the robot-state loss: unweighted
    pairs = PairBuffer([params[0]], [params[1]], [params[2]], [params[3]], [state])
    logged = decoder_losses(ckpt, pairs, 0.0, weights=weights)
    assert logged["decoder/loss"] == pytest.approx(0.343, rel=1e-3)
    assert logged["decoder/motion"] == pytest.approx(0.27, rel=1e-4)
    assert logged["decoder/by_group/ang_vel"] == pytest.approx(0.03, rel=1e-3)
    # weights of 0 drop their groups from the minimised loss: gravity alone is left
    freeze_all_but_decoder(ckpt.model)
    only = state_weights({g: 0.0 for g in STATE_GROUPS if g != "gravity"})
    assert only is not None
    total, *_ = decoder_loss(ckpt, *params, state, beta=0.0, weights=only)
    assert total.item() == pytest.approx(0.03, rel=1e-3)


def test_an_unknown_state_group_in_params_is_one_error() -> None:
    cfg = profile("smoke")["finetune"] | {"decoder_state_weights": {"angvel": 0.1}}
    with pytest.raises(BmiError, match=r"'finetune.decoder_state_weights.angvel' is no "
                                       r"robot-state group; the groups: lin_vel, ang_vel"):
        from_dict(FinetuneConfig, cfg, "finetune")
    cfg["decoder_state_weights"] = {"ang_vel": -1.0}
    with pytest.raises(BmiError, match=r"decoder_state_weights.ang_vel' must be >= 0"):
        from_dict(FinetuneConfig, cfg, "finetune")


def test_the_official_loss_formula_at_the_last_frame() -> None:
    """boi_humanoid.update_decoder: ``mean(sum(square(dec[:, -1] * std + mean - s), -1))``."""
    ckpt = tiny_checkpoint()
    params, _ = _pairs(ckpt)
    state = torch.randn(len(params[0]), 27, generator=torch.Generator().manual_seed(3))
    with torch.no_grad():
        window = ckpt.model.decode(ckpt.model.signal(*params)).swapaxes(1, 2)  # (B, H, d)
        official = ((window[:, -1, :] * ckpt.std + ckpt.mean - state) ** 2).sum(-1).mean()
    pairs = PairBuffer([params[0]], [params[1]], [params[2]], [params[3]], [state])
    ours = decoder_losses(ckpt, pairs, 0.0, frame=ckpt.model.window - 1)["decoder/motion"]
    assert ours == pytest.approx(official.item(), rel=1e-6)
    assert ckpt.model.target_frame == ckpt.model.window - 1  # the default: the same frame
    assert decoder_losses(ckpt, pairs, 0.0)["decoder/motion"] == pytest.approx(ours)


def _bn_state(ckpt: LatentCheckpoint, prefix: str) -> dict[str, torch.Tensor]:
    return {k: v.clone() for k, v in ckpt.model.state_dict().items() if k.startswith(prefix)}


@pytest.mark.parametrize("mode", ["train", "frozen"])
def test_batch_norm_modes_of_the_decoder_update(mode: str) -> None:
    ckpt = tiny_checkpoint()
    freeze_all_but_decoder(ckpt.model)
    params, state = _pairs(ckpt, 32)
    pairs = PairBuffer([params[0]], [params[1]], [params[2]], [params[3]], [state])
    before = {k: v.clone() for k, v in ckpt.model.state_dict().items()}
    opt = decoder_optimizer(ckpt.model, 1e-3, 5e-4)
    update_decoder(ckpt, opt, pairs, 1, 2, 1.0, torch.Generator().manual_seed(0),
                   batch_norm=mode)
    after = ckpt.model.state_dict()
    stats = [k for k in before if k.startswith("decoder_norms")
             and k.endswith(("running_mean", "running_var"))]
    assert stats
    moved = [k for k in stats if not torch.equal(before[k], after[k])]
    assert (moved == stats) if mode == "train" else not moved
    for k in before:  # encoder, phase layer and their batch norms: untouched either way
        if not k.startswith("decoder_"):
            assert torch.equal(before[k], after[k]), k
    assert not ckpt.model.decoder_norms.training  # eval mode again for the environment
    assert not ckpt.model.training


def _group(ckpt: LatentCheckpoint, n: int, amplitude: float, seed: int) -> list[torch.Tensor]:
    """``n`` latent samples of one "motion": its own amplitude and frequency range."""
    g = torch.Generator().manual_seed(seed)
    c = ckpt.model.latent_channels
    return [torch.rand(n, c, generator=g) - 0.5, amplitude + torch.rand(n, c, generator=g),
            amplitude * (0.5 + torch.rand(n, c, generator=g)), torch.zeros(n, c)]


@pytest.mark.parametrize("mode", ["train", "frozen"])
def test_one_motions_batches_move_every_motions_decodings_through_the_batch_norms(
        mode: str) -> None:
    """The drift mechanism of issue 39, without a single weight update: with Adam at rate 0
    the decoder's weights stay bit-identical, yet in ``train`` mode (the official update)
    100 minibatches drawn from one motion set the batch norms' running statistics to that
    motion's own (an EMA with momentum 0.1 keeps 0.9^100 of the rest), and another motion's
    decodings move, far more than when the same update sees both motions; ``frozen``
    leaves every decoding as it was."""
    base = tiny_checkpoint()
    kick, jump = _group(base, 64, 0.5, 1), _group(base, 64, 2.0, 2)

    def after_update(samples: list[torch.Tensor]) -> LatentCheckpoint:
        ckpt = tiny_checkpoint()
        freeze_all_but_decoder(ckpt.model)
        with torch.no_grad():
            state = ckpt.denormalize(ckpt.model.decode_target(*samples))
        pairs = PairBuffer(*([x] for x in samples), [state])
        weights = [p.clone() for p in decoder_parameters(ckpt.model)]
        opt = decoder_optimizer(ckpt.model, 0.0, 5e-4)
        update_decoder(ckpt, opt, pairs, 50, 2, 1.0, torch.Generator().manual_seed(0),
                       batch_norm=mode)
        assert all(torch.equal(a, b) for a, b in zip(weights, decoder_parameters(ckpt.model),
                                                     strict=True))
        return ckpt

    def moved(ckpt: LatentCheckpoint, samples: list[torch.Tensor]) -> float:
        with torch.no_grad():
            a = base.denormalize(base.model.decode_target(*samples))
            b = ckpt.denormalize(ckpt.model.decode_target(*samples))
        return float((a - b).square().sum(-1).mean())

    on_kick = after_update(kick)
    mixed = after_update([torch.cat(pair) for pair in zip(kick, jump, strict=True)])
    if mode == "frozen":
        assert moved(on_kick, jump) == 0.0 and moved(mixed, jump) == 0.0
        return
    norm = on_kick.model.decoder_norms[0]
    seen = []
    hook = base.model.decoder_norms[0].register_forward_hook(
        lambda _m, args, _out: seen.append(args[0]))
    with torch.no_grad():  # the time-major path runs the batch-norm module itself
        base.model._decode(base.model._signal(*kick))
    hook.remove()
    kick_mean = seen[0].mean(0)  # (H B, C): the kick's own activations entering the norm
    assert torch.allclose(norm.running_mean, kick_mean, atol=0.05 * float(seen[0].std()))
    assert moved(on_kick, jump) > 10 * moved(mixed, jump) > 0


def test_weight_decay_reaches_the_optimiser() -> None:
    ckpt = tiny_checkpoint()
    opt = decoder_optimizer(ckpt.model, 1e-5, 5e-4)
    assert [g["weight_decay"] for g in opt.param_groups] == [5e-4]
    assert [g["lr"] for g in opt.param_groups] == [1e-5]
    ids = {id(p) for g in opt.param_groups for p in g["params"]}
    assert ids == {id(p) for p in decoder_parameters(ckpt.model)}


def _tiny_loop(ckpt: LatentCheckpoint, **finetune: object
               ) -> tuple[TrackingEnv, object, FinetuneConfig, PretrainConfig]:
    data = profile("smoke")
    data["env"]["num_envs"] = 8
    pre = from_dict(PretrainConfig, data["pretrain"], "pretrain")
    cfg = from_dict(FinetuneConfig, data["finetune"] | finetune, "finetune")
    env = TrackingEnv(from_dict(EnvConfig, data["env"], "env"), ckpt, tiny_buffer(ckpt), seed=0)
    env.record_physics = False
    return env, make_ppo(env, pre, "cpu"), cfg, pre


def test_learning_rate_reset() -> None:
    ckpt = tiny_checkpoint()
    env, alg, _, pre = _tiny_loop(ckpt)
    alg.learning_rate = 3e-6  # as the adaptive schedule may leave it after pretraining
    for group in alg.optimizer.param_groups:
        group["lr"] = 3e-6
    reset_learning_rate(alg, pre.ppo.learning_rate)
    assert alg.learning_rate == pre.ppo.learning_rate
    assert {g["lr"] for g in alg.optimizer.param_groups} == {pre.ppo.learning_rate}
    env.close()


def test_the_loop_logs_every_ppo_iteration_and_a_control_keeps_the_decoder() -> None:
    ckpt = tiny_checkpoint()
    env, alg, cfg, _ = _tiny_loop(ckpt, iterations=2, ppo_iterations=2, drift_interval=1)
    freeze_all_but_decoder(ckpt.model)
    decoder = [p.clone() for p in decoder_parameters(ckpt.model)]
    logged: list[tuple[int, dict[str, float]]] = []

    class Writer:
        def log(self, step: int, metrics: dict[str, float]) -> None:
            logged.append((step, metrics))

    calls = []
    result = run_bmi(env, alg, ckpt, None, cfg, 4, torch.Generator().manual_seed(0),
                     writer=Writer(),  # type: ignore[arg-type]
                     drift=lambda c: calls.append(1) or {"drift/x": float(len(calls))})
    env.close()
    assert [s for s, _ in logged] == [0, 1, 2, 3, 4]  # K x M1 PPO rows, then the last drift
    assert [r["iteration"] for r in result.history] == [0.0, 1.0, 2.0, 3.0]
    has_decoder = ["decoder/motion" in r for r in result.history]
    assert has_decoder == [False, True, False, True]  # the last PPO iteration of each outer
    assert [r.get("drift/x") for _, r in logged] == [1.0, None, 2.0, None, 3.0]
    assert [d["outer_iteration"] for d in result.drift] == [0.0, 1.0, 2.0]
    assert all(r["decoder/frozen"] == 1.0 for r in result.decoder)
    assert result.stopped_at is None
    for a, b in zip(decoder, decoder_parameters(ckpt.model), strict=True):
        assert torch.equal(a, b)  # update_decoder false: bit-identical


def test_the_stop_rule_freezes_the_decoder_for_good() -> None:
    ckpt = tiny_checkpoint()
    env, alg, cfg, _ = _tiny_loop(ckpt, iterations=3, decoder_stop_loss=1e9,
                                  decoder_learning_rate=1e-3)
    freeze_all_but_decoder(ckpt.model)
    opt = decoder_optimizer(ckpt.model, cfg.decoder_learning_rate, cfg.decoder_weight_decay)
    steps: list[int] = []
    opt.register_step_post_hook(lambda *_: steps.append(1))
    result = run_bmi(env, alg, ckpt, opt, cfg, 4, torch.Generator().manual_seed(0))
    env.close()
    assert result.stopped_at == 1
    assert [r["decoder/frozen"] for r in result.decoder] == [0.0, 1.0, 1.0]
    assert len(steps) == cfg.decoder_epochs * cfg.decoder_minibatches  # one update only
