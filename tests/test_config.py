from __future__ import annotations

import pytest
import yaml

from bmi.config import (
    SECTIONS,
    TrainLatentConfig,
    from_dict,
    load_section,
    read_params,
    validate_params,
)
from bmi.errors import BmiError
from tests.conftest import ROOT, profile


def test_params_yaml_is_the_cpu_profile() -> None:
    assert read_params(ROOT / "params.yaml") == profile("cpu")


@pytest.mark.parametrize("name", ["cpu", "smoke", "paper", "long"])
def test_profiles_are_complete_and_valid(name: str) -> None:
    configs = validate_params(profile(name), name)
    assert set(configs) == set(SECTIONS)


def test_long_profile_is_the_cpu_profile_with_larger_budgets() -> None:
    cpu, long = profile("cpu"), profile("long")
    assert long["train_latent"]["fidelity"]["episodes_per_motion"] == \
        long["evaluate"]["episodes_per_motion"]  # the same references as the evaluation
    budgets = {("train_latent", "iterations"): 3, ("pretrain", "iterations"): 5,
               ("finetune", "iterations"): 3, ("evaluate", "episodes_per_motion"): 2}
    for (section, key), factor in budgets.items():
        assert long[section][key] == factor * cpu[section][key], (section, key)
        long[section][key] = cpu[section][key]
    long["train_latent"]["fidelity"] = cpu["train_latent"]["fidelity"]
    assert long == cpu  # nothing else differs


def test_paper_profile_holds_the_appendix_values() -> None:
    cfg = validate_params(profile("paper"), "paper")["train_latent"]
    assert (cfg.learning_rate, cfg.weight_decay, cfg.epochs, cfg.minibatches) == (1e-4, 5e-4, 5, 4)
    assert (cfg.iterations, cfg.horizon, cfg.decay) == (5000, 50, 1.0)
    assert (cfg.model.window, cfg.model.latent_channels) == (51, 8)
    assert cfg.model.encoder_channels == (64, 64) and cfg.model.decoder_channels == (64, 64)
    assert cfg.variants["fld"].beta == 0.0 and cfg.variants["scae"].beta == 1.0
    assert validate_params(profile("paper"), "paper")["prepare"].dt == 0.02


def test_unknown_key_is_named(smoke_params: dict) -> None:
    smoke_params["train_latent"]["learnig_rate"] = 1e-3
    with pytest.raises(BmiError, match=r"unknown params key 'train_latent.learnig_rate'"):
        validate_params(smoke_params, "p")


def test_missing_key_is_named(smoke_params: dict) -> None:
    del smoke_params["train_latent"]["model"]["window"]
    with pytest.raises(BmiError, match=r"missing params key 'train_latent.model.window'"):
        validate_params(smoke_params, "p")


def test_unknown_and_missing_sections(smoke_params: dict) -> None:
    with pytest.raises(BmiError, match="unknown params section 'trian'"):
        validate_params({**smoke_params, "trian": {}}, "p")
    del smoke_params["fetch"]
    with pytest.raises(BmiError, match="missing params section 'fetch'"):
        validate_params(smoke_params, "p")


def test_negative_learning_rate_is_rejected(smoke_params: dict) -> None:
    smoke_params["train_latent"]["learning_rate"] = -1e-4
    with pytest.raises(BmiError, match=r"'train_latent.learning_rate' must be > 0"):
        from_dict(TrainLatentConfig, smoke_params["train_latent"], "train_latent")


@pytest.mark.parametrize(("key", "value", "message"), [
    ("iterations", 2.5, "must be an integer"),
    ("iterations", True, "must be an integer"),
    ("decay", "1", "must be a number"),
    ("seed", None, "must be an integer"),
])
def test_wrong_types_are_rejected(smoke_params: dict, key: str, value: object,
                                  message: str) -> None:
    smoke_params["train_latent"][key] = value
    with pytest.raises(BmiError, match=rf"'train_latent.{key}' {message}"):
        from_dict(TrainLatentConfig, smoke_params["train_latent"], "train_latent")


def test_configs_are_frozen(smoke_params: dict) -> None:
    cfg = from_dict(TrainLatentConfig, smoke_params["train_latent"], "train_latent")
    with pytest.raises(AttributeError):
        cfg.seed = 3  # type: ignore[misc]
    with pytest.raises(TypeError):
        cfg.variants["fld"] = None  # type: ignore[index]


def test_load_section_reads_a_file(tmp_path, smoke_params: dict) -> None:
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(smoke_params))
    assert load_section(TrainLatentConfig, path, "train_latent").horizon == 4
    with pytest.raises(BmiError, match="params file not found"):
        load_section(TrainLatentConfig, tmp_path / "nope.yaml", "train_latent")
