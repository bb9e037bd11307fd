"""BMI fine-tuning: the decoder learns, the encoder is bit-identical, the model stays usable."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch
import yaml

from bmi.env.tracking_env import TrackedStep, TrackingEnv
from bmi.errors import BmiError
from bmi.latent.buffer import LatentBuffer
from bmi.latent.checkpoint import load_latent_model
from bmi.rl import checkpoint as ckpt_io
from bmi.rl.bmi_decoder import (
    PairBuffer,
    decoder_loss,
    decoder_parameters,
    freeze_all_but_decoder,
    update_decoder,
)
from pipeline import finetune, pretrain
from tests.conftest import profile
from tests.env.conftest import tiny_checkpoint, write_latent_files


@pytest.fixture(scope="module")
def stage_outputs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    spread: list[int] = []
    original = TrackingEnv.spread_time_outs
    with pytest.MonkeyPatch.context() as patch:  # count the calls of the fine-tuning run
        patch.setattr(TrackingEnv, "spread_time_outs",
                      lambda env: spread.append(env.common_step_counter) or original(env))
        outputs = _stage_outputs(tmp_path_factory)
    outputs["spread"] = spread
    return outputs


def _stage_outputs(tmp_path_factory: pytest.TempPathFactory) -> dict:
    tmp = tmp_path_factory.mktemp("bmi")
    write_latent_files(tmp)
    data = profile("smoke")
    data["finetune"]["decoder_learning_rate"] = 1e-3  # visible change in two iterations
    (tmp / "params.yaml").write_text(yaml.safe_dump(data))
    common = ["--params", str(tmp / "params.yaml"), "--model", str(tmp / "model.pt"),
              "--buffer", str(tmp / "buffer.pt")]
    pretrain.main([*common, "--variant", "scae", "--out", str(tmp / "pre"),
                   "--checkpoints", str(tmp / "ckpt")])
    finetune.main([*common, "--policy", str(tmp / "pre/policy.pt"), "--out", str(tmp / "ft")])
    return {"tmp": tmp, "model": tmp / "model.pt", "buffer": tmp / "buffer.pt",
            "ft": tmp / "ft"}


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
    summary = json.loads((stage_outputs["ft"] / "summary.json").read_text())
    assert summary["encoder_changed"] is False and summary["decoder_changed"] is True
    assert summary["latent_distance"] > 0 and summary["motion_distance"] > 0
    for key in ("decoder_motion_loss_first", "decoder_latent_loss_last", "mean_reward_last"):
        assert key in summary


def test_the_pretrained_robots_time_outs_are_spread(stage_outputs: dict) -> None:
    # pretraining (fresh) spreads nothing; fine-tuning once, before its first step
    assert stage_outputs["spread"] == [0]


def test_outputs_load_like_any_other(stage_outputs: dict[str, Path]) -> None:
    tuned = load_latent_model(stage_outputs["ft"] / "model.pt")
    buffer = LatentBuffer.load(stage_outputs["buffer"])
    assert tuned.variant == "bmi"
    assert tuned.model.encoder_digest() == buffer.encoder_digest  # the SCAE buffer still fits
    policy = ckpt_io.load_policy(stage_outputs["ft"] / "policy.pt")
    assert policy["iteration"] == profile("smoke")["finetune"]["iterations"]
    for term in ("motion", "latent"):
        assert (stage_outputs["ft"] / f"live/plots/metrics/decoder/{term}.tsv").is_file()


def test_decoder_loss_hand_checked_and_update_moves_only_the_decoder() -> None:
    ckpt = tiny_checkpoint()
    ckpt.model.target_frame = 20  # not the window's last frame: the loss must use this one
    freeze_all_but_decoder(ckpt.model)
    g = torch.Generator().manual_seed(0)
    n, c = 16, ckpt.model.latent_channels
    params = [torch.rand(n, c, generator=g) - 0.5, 1 + torch.rand(n, c, generator=g),
              torch.rand(n, c, generator=g), torch.zeros(n, c)]
    with torch.no_grad():
        s_hat = ckpt.denormalize(ckpt.model.decode_target(*params))
    state = s_hat + 0.1  # every dimension 0.1 off: motion term = 27 * 0.01
    total, motion, latent = decoder_loss(ckpt, *params, state, beta=0.0)
    assert motion.item() == pytest.approx(0.27, rel=1e-4) and total.item() == motion.item()
    total_b, _, latent_b = decoder_loss(ckpt, *params, state, beta=5.0)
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
    assert set(losses) == {"decoder/loss", "decoder/motion", "decoder/latent"}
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


def test_decoder_freezes_for_good_below_the_stop_loss(stage_outputs: dict[str, Path]) -> None:
    """Stop loss huge: the first update is the last. Its decoder equals a one-iteration run's."""
    tmp = stage_outputs["tmp"]
    data = yaml.safe_load((tmp / "params.yaml").read_text())
    common = ["--model", str(tmp / "model.pt"), "--buffer", str(tmp / "buffer.pt"),
              "--policy", str(tmp / "pre/policy.pt")]
    runs = {}
    for name, iterations, stop in (("one", 1, 0.0), ("stopped", 3, 1e9)):
        data["finetune"] |= {"iterations": iterations, "decoder_stop_loss": stop}
        params = tmp / f"params_{name}.yaml"
        params.write_text(yaml.safe_dump(data))
        finetune.main([*common, "--params", str(params), "--out", str(tmp / name)])
        runs[name] = json.loads((tmp / name / "summary.json").read_text())
    assert runs["one"]["decoder_stopped_at"] is None  # 0 = never stops
    assert runs["stopped"]["decoder_stopped_at"] == 1
    one = torch.load(tmp / "one/model.pt", weights_only=True)["state_dict"]
    stopped = torch.load(tmp / "stopped/model.pt", weights_only=True)["state_dict"]
    original = torch.load(stage_outputs["model"], weights_only=True)["state_dict"]
    decoder = [k for k in one if k.startswith("decoder_")]
    assert any(not torch.equal(one[k], original[k]) for k in decoder)  # it did learn once
    for k in decoder:
        assert torch.equal(one[k], stopped[k]), k  # and never again
    frozen = [float(v) for v in (tmp / "stopped/live/plots/metrics/decoder/frozen.tsv")
              .read_text().split()[3::2]]
    assert frozen == [0.0, 1.0, 1.0]
