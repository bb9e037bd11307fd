"""bmi/profiles.py: profiles as overrides of the one complete default."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from bmi.config import SECTIONS, load_section, validate_params
from bmi.errors import BmiError
from bmi.profiles import DEFAULT_PARAMS, apply_text, merge, profile_params
from tests.conftest import ROOT

PROFILES = sorted(p.stem for p in (ROOT / "profiles").glob("*.yaml"))
DEFAULT = DEFAULT_PARAMS.read_text()


def _apply(tmp_path: Path, text: str, default: str = DEFAULT) -> str:
    (tmp_path / "mine.yaml").write_text(text)
    return apply_text(default, tmp_path / "mine.yaml")


def test_the_default_is_params_yaml_and_the_cpu_profile_changes_nothing() -> None:
    assert PROFILES == ["cpu", "long", "paper", "smoke"]
    assert (ROOT / "params.yaml").read_bytes() == DEFAULT_PARAMS.read_bytes()
    assert apply_text(DEFAULT, ROOT / "profiles/cpu.yaml") == DEFAULT


@pytest.mark.parametrize("name", PROFILES)
def test_every_profile_applied_is_a_params_yaml_the_config_loads(name: str,
                                                                 tmp_path: Path) -> None:
    source = ROOT / "profiles" / f"{name}.yaml"
    assert len(source.read_text().splitlines()) <= 80  # only what differs
    path = tmp_path / "params.yaml"
    path.write_text(apply_text(DEFAULT, source))
    assert load_section(SECTIONS["env"], path, "env").num_envs > 0
    assert set(validate_params(yaml.safe_load(path.read_text()), name)) == set(SECTIONS)
    # every override is in the result, and what the profile does not name is the default's
    override, params, default = (yaml.safe_load(source.read_text()) or {},
                                 profile_params(source), yaml.safe_load(DEFAULT))
    assert params == merge(default, override, name)
    for section, values in default.items():
        if section not in override:
            assert params[section] == values


def test_long_profile_is_the_default_with_larger_budgets() -> None:
    override = yaml.safe_load((ROOT / "profiles/long.yaml").read_text())
    assert override == {"train_latent": {"iterations": 180,
                                         "fidelity": {"episodes_per_motion": 16}},
                        "pretrain": {"iterations": 2200},
                        "evaluate": {"episodes_per_motion": 16}}
    params = profile_params(ROOT / "profiles/long.yaml")
    assert params["env"]["num_envs"] * params["pretrain"]["num_steps_per_env"] * 2200 \
        == 13_516_800  # its comment: 13.5M steps
    assert params["train_latent"]["fidelity"]["episode_length_s"] == 20.0  # kept


def test_values_replace_sections_merge_and_comments_follow(tmp_path: Path) -> None:
    text = _apply(tmp_path, (
        "# Profile \"mine\": one line of header.\n"
        "env:\n"
        "  num_envs: 64            # fewer robots\n"
        "  termination:\n"
        "    max_tilt: 0.8\n"
        "  rewards:\n"
        "    torque: {weight: -2.0e-5}\n"
        "retarget:\n"
        "  validate: {kick: kick}\n"
        "  clips: [kick]\n"
        "finetune:\n"
        "  runs:\n"
        "    frozen: {update_decoder: false}\n"))
    lines = text.splitlines()
    assert lines[0] == "# Profile \"mine\": one line of header." and lines[1] == "fetch:"
    # a new comment where the profile put it (the default has none here); a value without
    # one keeps the default's comment, in its column
    assert "  num_envs: 64            # fewer robots" in lines
    assert "    max_tilt: 0.8               # rad between the base z axis and the vertical" \
        in lines
    assert "    torque: {weight: -2.0e-05, params: {}}" in lines  # merged entry
    assert "  validate: {kick: kick}        # clip -> FLD's motion made from it by hand" \
        in lines  # a mapping of plain values replaced whole: its old lines are gone
    assert "    run: run" not in lines
    assert "    frozen: {update_decoder: false}" in lines
    params = yaml.safe_load(text)
    assert params["finetune"]["runs"] == {"bmi": {"update_decoder": True},
                                          "control": {"update_decoder": False},
                                          "frozen": {"update_decoder": False}}
    assert params["env"]["rewards"]["track_lin_vel"] == {"weight": 1.0,
                                                         "params": {"tolerance": 5.0}}
    assert len(lines) == len(DEFAULT.splitlines()) - 1 - 5 + 1  # header, validate, frozen


def test_a_multi_line_value_and_its_comment_lines_are_replaced_whole(tmp_path: Path) -> None:
    text = _apply(tmp_path, "prepare:\n  motions: [run, jog, step_fast, jump, spinkick, kick]\n"
                            "train_latent:\n  horizon: 10               # short\n")
    assert "  motions: [run, jog, step_fast, jump, spinkick, kick]" in text.splitlines()
    assert "crossover" not in text.split("extra_sources")[0]
    assert "  horizon: 10                   # short\n  horizon_samples: 11" in text
    assert "for 0.2 s only" not in text
    assert yaml.safe_load(text)["prepare"]["motions"][-1] == "kick"


@pytest.mark.parametrize(("text", "message"), [
    ("env:\n  num_env: 8\n", "unknown params key 'env.num_env' (not in default_params.yaml)"),
    ("envs:\n  num_envs: 8\n", "unknown params key 'envs' (not in default_params.yaml)"),
    ("env:\n  rewards:\n    torque: {weigth: 1.0}\n",
     "unknown params key 'env.rewards.torque.weigth' (not in default_params.yaml)"),
    ("env:\n  num_envs: -8\n", "params key 'env.num_envs' must be"),
    ("finetune:\n  runs:\n    frozen: {}\n",
     "missing params key 'finetune.runs.frozen.update_decoder'"),
    ("- env\n", "must hold a mapping of sections"),
    ("env: [\n", "not valid YAML"),
])
def test_a_bad_profile_is_one_error_naming_it(tmp_path: Path, text: str, message: str) -> None:
    with pytest.raises(BmiError) as err:
        _apply(tmp_path, text)
    assert str(err.value).startswith(f"{tmp_path / 'mine.yaml'}: ")
    assert message in str(err.value)
    with pytest.raises(BmiError, match=r"nowhere.yaml: cannot read the profile \(No such file "
                                       r"or directory\)"):
        apply_text(DEFAULT, tmp_path / "nowhere.yaml")
