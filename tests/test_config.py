from __future__ import annotations

import dataclasses
import math
import typing

import pytest
import yaml

from bmi.config import (
    SECTIONS,
    AdaptiveToleranceConfig,
    Checked,
    Invalid,
    TrainLatentConfig,
    describe,
    from_dict,
    load_section,
    load_yaml,
    read_params,
    validate_params,
)
from bmi.errors import BmiError
from tests.conftest import ROOT, profile


def test_params_yaml_is_the_cpu_profile() -> None:
    assert read_params(ROOT / "params.yaml") == profile("cpu")




def test_long_profile_is_the_cpu_profile_with_larger_budgets() -> None:
    cpu, long = profile("cpu"), profile("long")
    assert long["train_latent"]["fidelity"]["episodes_per_motion"] == \
        long["evaluate"]["episodes_per_motion"]  # the same references as the evaluation
    budgets = {("train_latent", "iterations"): 2 * cpu["train_latent"]["iterations"],
               ("pretrain", "iterations"): 2200,  # its comment: 13.5M steps at 256 envs
               ("evaluate", "episodes_per_motion"): 2 * cpu["evaluate"]["episodes_per_motion"]}
    assert long["env"]["num_envs"] * long["pretrain"]["num_steps_per_env"] * 2200 == 13_516_800
    for (section, key), value in budgets.items():
        assert long[section][key] == value, (section, key)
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


@pytest.mark.parametrize(("path", "value", "message"), [
    (("env", "termination", "tracking", "heading_error"), 4.0,
     r"'env.termination.tracking.heading_error' must be in \[0, 3.14159\], got 4.0"),
    (("pretrain", "policy", "noise_iterations"), 0,
     r"'pretrain.policy.noise_iterations' must be >= 1, got 0"),
    (("pretrain", "policy", "final_noise_std"), -0.1,
     r"'pretrain.policy.final_noise_std' must be > 0, got -0.1"),
    (("pretrain", "policy", "noise"), "cosine",
     r"'pretrain.policy.noise' must be one of \['learned', 'fixed', 'linear'\]")])
def test_a_flight_or_schedule_param_out_of_range_is_one_line(
        smoke_params: dict, path: tuple[str, ...], value: object, message: str) -> None:
    node = smoke_params
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    with pytest.raises(BmiError, match=message) as err:
        validate_params(smoke_params, "params.yaml")
    assert len(str(err.value).splitlines()) == 1


def test_a_joint_range_naming_no_joint_is_one_line(smoke_params: dict) -> None:
    smoke_params["retarget"]["ik"]["joint_ranges"] = {"hip_yaww": [-1.0, 1.0]}
    with pytest.raises(BmiError) as err:
        validate_params(smoke_params, "params.yaml")
    (line,) = str(err.value).splitlines()
    assert "'retarget.ik.joint_ranges' entry 'hip_yaww' names no joint; the joints (without " \
           "left_/right_): ankle, elbow, hip_abad, hip_pitch, hip_yaw, knee, shoulder_abad, " \
           "shoulder_pitch, shoulder_yaw" in line and line.startswith("params.yaml")


@pytest.mark.parametrize(("section", "key", "value", "expected"), [
    ("prepare", "motions", ["run", "jumpp"],
     "'prepare.motions' entry 'jumpp' is no motion of the dataset; its motions: run, jog, "),
    ("retarget", "clips", ["run", "moonwalk"],
     "'retarget.clips' entry 'moonwalk' is no pinned DeepMimic clip; the clips: run, jog, "
     "jump, kick, spinkick, backflip, cartwheel"),
    ("retarget", "validate", {"run": "sprint"},
     "'retarget.validate' entry 'run': 'sprint' is no motion of the dataset; its motions: "),
    ("build_buffer", "phase_figure_motions", ["run", "mocap_run"],
     "'build_buffer.phase_figure_motions' entry 'mocap_run' is no trained motion; the "
     "trained motions: run, jog, "),
])
def test_a_motion_or_clip_name_that_does_not_exist_is_one_line(
        section: str, key: str, value: object, expected: str) -> None:
    params = profile("cpu")
    params[section][key] = value
    with pytest.raises(BmiError) as err:
        validate_params(params, "params.yaml")
    (line,) = str(err.value).splitlines()
    assert line.startswith("params.yaml: ") and expected in line


@pytest.mark.parametrize(("path", "value", "expected"), [
    (("env", "action_offset"), "mirror",
     "'env.action_offset' must be one of ['default', 'reference'], got 'mirror'"),
    (("pretrain", "ppo", "schedule"), "cosine",
     "'pretrain.ppo.schedule' must be one of ['adaptive', 'kl_per_update', 'fixed'], got "
     "'cosine'"),
    (("env", "observation", "reference_frames"), [0, -1],
     "'env.observation.reference_frames' must be >= 0, got -1"),
    (("env", "observation", "reference_frames"), [0, 26],
     "'env.observation.reference_frames' entry 26 lies past the window: the target frame "
     "is 25 of 51 (train_latent.model)"),
    (("env", "sampling", "motion_weights"), {"kick": 2.0, "moonwalk": 1.0},
     "'env.sampling.motion_weights' entry 'moonwalk' is no trained motion; the trained "
     "motions: run, jog, "),
    (("pretrain", "ppo", "min_learning_rate"), 0.1,
     "'pretrain.ppo.min_learning_rate' must be <= 'max_learning_rate'"),
    (("evaluate", "beside_motions"), ["kick", "moonwalk"],
     "'evaluate.beside_motions' entry 'moonwalk' is no trained motion; the trained motions: "
     "run, jog, "),
    (("env", "sampling", "motion_weights"), {"kick": 3.0, "jump": -1.0},
     "'env.sampling.motion_weights.jump' must be >= 0, got -1.0 (motion -> multiplier of its "
     "share of the draws (not named: 1))"),
    (("env", "termination", "tracking", "height_error", "feet"), 0.0,
     "'env.termination.tracking.height_error.feet' must be in (0, 2], got 0.0"),
])
def test_a_lever_with_an_unknown_value_is_one_line(path: tuple[str, ...], value: object,
                                                   expected: str) -> None:
    params = profile("cpu")
    node = params
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    with pytest.raises(BmiError) as err:
        validate_params(params, "params.yaml")
    (line,) = str(err.value).splitlines()
    assert expected in line


def test_figure_motions_may_be_trained_retargeted_clips() -> None:
    params = profile("cpu")
    params["build_buffer"]["phase_figure_motions"] = ["run", "mocap_kick"]
    with pytest.raises(BmiError, match="'mocap_kick' is no trained motion"):
        validate_params(params, "p")  # unseen clips are not trained
    params["prepare"]["retarget" + "ed"] = "train"
    validate_params(params, "p")
    params["fetch_mocap"]["mocap"] = "none"  # no clips fetched: nothing retargeted
    with pytest.raises(BmiError, match="'mocap_kick' is no trained motion"):
        validate_params(params, "p")


def test_the_checked_names_are_the_pinned_files() -> None:
    from bmi.data import fetch
    from bmi.motion.names import DATASET_MOTIONS, DEEPMIMIC_CLIPS
    from bmi.retarget import fetch as mocap_fetch

    assert tuple(fetch.PINNED) == fetch.MOTIONS == DATASET_MOTIONS  # the paper's order
    pinned_clips = tuple(f.removeprefix("humanoid3d_").removesuffix(".txt")
                         for f in mocap_fetch.PINNED if f != mocap_fetch.CHARACTER_FILE)
    assert pinned_clips == mocap_fetch.CLIPS == DEEPMIMIC_CLIPS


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


def test_a_float_as_dvc_exp_run_writes_it_reads_as_a_float(tmp_path) -> None:
    from dvc.utils.hydra import apply_overrides  # what `dvc exp run -S` calls

    path = tmp_path / "params.yaml"
    path.write_text((ROOT / "params.yaml").read_text())
    apply_overrides(str(path), ["finetune.decoder_learning_rate=1.0e-6",
                                "++finetune.decoder_state_weights.ang_vel=0.1"])
    assert "decoder_learning_rate: 1e-06" in path.read_text()  # no dot: a YAML 1.1 string
    assert yaml.safe_load(path.read_text())["finetune"]["decoder_learning_rate"] == "1e-06"
    finetune = validate_params(read_params(path), str(path))["finetune"]
    assert finetune.decoder_learning_rate == 1e-6
    assert dict(finetune.decoder_state_weights) == {"ang_vel": 0.1}
    assert load_yaml("a: -3E+2\nb: 1_0\nc: 1e\nd: '1e-6'\ne: 2") == {
        "a": -300.0, "b": 10, "c": "1e", "d": "1e-6", "e": 2}


@pytest.mark.parametrize(("path", "value", "message"), [
    # the key path names the mapping entry that is wrong, then the bounds and the field's doc
    (("train_latent", "variants", "scae", "beta"), -1.0,
     r"'train_latent.variants.scae.beta' must be >= 0, got -1.0 \(weight of the state-"),
    (("train_latent", "decay"), 0.0, r"'train_latent.decay' must be in \(0, 1\], got 0.0"),
    (("train_latent", "decay"), 1.5, r"'train_latent.decay' must be in \(0, 1\], got 1.5"),
    (("train_latent", "model", "window"), 50, r"'train_latent.model.window' must be >= 3 and "
                                              r"odd, got 50"),
    (("train_latent", "model", "encoder_channels"), [64, 0],
     r"'train_latent.model.encoder_channels' must be >= 1, got 0"),
    (("train_latent", "model", "encoder_channels"), [],
     r"'train_latent.model.encoder_channels' must have at least 1 item"),
    (("train_latent", "model", "target_frame"), 99,
     r"'train_latent.model.target_frame' must be in \[0, window\)"),
    (("prepare", "min_base_height"), 2.0,
     r"'prepare.min_base_height' must be < 'max_base_height'"),
    (("env", "termination", "tracking", "height_error", "feet"), 0.0,
     r"'env.termination.tracking.height_error.feet' must be in \(0, 2\], got 0.0 "
     r"\(\|z - z ref\| of either foot"),
    (("env", "termination", "tracking", "height_error", "base"), 2.5,
     r"'env.termination.tracking.height_error.base' must be in \(0, 2\], got 2.5"),
    (("env", "termination", "tracking", "curriculum", "length_from"), 0.9,
     r"'env.termination.tracking.curriculum.length_from' must be <= 'length_to'"),
    (("env", "sampling", "failure_horizon_s"), -1.0,
     r"'env.sampling.failure_horizon_s' must be >= 0, got -1.0"),
    (("env", "termination", "max_tilt"), 3.5,
     r"'env.termination.max_tilt' must be in \(0, 3.14159\], got 3.5"),
    (("env", "sampling", "uniform_floor"), -0.1,
     r"'env.sampling.uniform_floor' must be in \[0, 1\], got -0.1"),
    (("pretrain", "ppo", "gamma"), 0.0, r"'pretrain.ppo.gamma' must be in \(0, 1\]"),
])
def test_bounds_come_from_the_field_declarations(smoke_params: dict, path: tuple[str, ...],
                                                 value: object, message: str) -> None:
    node = smoke_params
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    with pytest.raises(BmiError, match=message):
        validate_params(smoke_params, "p")


def test_a_curriculum_must_start_at_or_above_every_threshold(smoke_params: dict) -> None:
    tracking = smoke_params["env"]["termination"]["tracking"]
    tracking["height_error"]["hands"] = 0.6
    tracking["curriculum"]["start"] = 0.5
    tracking["curriculum"]["enabled"] = False
    validate_params(smoke_params, "p")  # a disabled curriculum's start is not used
    tracking["curriculum"]["enabled"] = True
    with pytest.raises(BmiError, match=r"^p: params key 'env.termination.tracking.curriculum"
                                       r".start' must be >= every height_error \(0.6 m\) "
                                       r"when the curriculum is enabled$"):
        validate_params(smoke_params, "p")


def test_values_on_the_bounds_are_accepted(smoke_params: dict) -> None:
    smoke_params["train_latent"]["decay"] = 1.0  # (0, 1]
    smoke_params["env"]["sampling"]["uniform_floor"] = 0.0  # [0, 1]
    smoke_params["train_latent"]["variants"]["scae"]["beta"] = 0.0  # >= 0
    smoke_params["env"]["termination"]["max_tilt"] = math.pi
    validate_params(smoke_params, "p")


def test_direct_construction_checks_the_same_bounds() -> None:
    with pytest.raises(Invalid, match=r"'ema' must be in \(0, 1\], got 0.0"):
        AdaptiveToleranceConfig(True, 0.0)
    assert AdaptiveToleranceConfig(True, 1.0).ema == 1.0


def _leaf_keys(data: object, prefix: str, cls: type) -> set[str]:
    """The key paths of a params mapping, mapping entries as <name> and list items as []."""
    keys = set()
    hints = typing.get_type_hints(cls)
    for name, value in data.items():  # type: ignore[attr-defined]
        key, tp = f"{prefix}.{name}", hints[name]
        keys.add(key)
        inner = typing.get_args(tp)[-1] if typing.get_origin(tp) in (list, dict) else tp
        if dataclasses.is_dataclass(inner):
            if typing.get_origin(tp) is dict:
                for v in value.values():
                    keys |= _leaf_keys(v, f"{key}.<name>", inner)
            elif typing.get_origin(tp) is list:
                for v in value:
                    keys |= _leaf_keys(v, f"{key}[]", inner)
            else:
                keys |= _leaf_keys(value, key, inner)
    return keys


def test_every_key_has_a_one_line_description(smoke_params: dict) -> None:
    rows = describe()
    described = {key for key, _, _ in rows}
    cpu = profile("cpu")
    cpu["prepare"]["extra_sources"] = [{"name": "x", "path": "data/raw/extra/y.pt",
                                        "use": "train"}]
    cpu["retarget"]["extra_clips"] = [{"name": "hop", "file": "data/raw/clips/h.txt",
                                       "character": "data/raw/clips/c.txt"}]
    used = set().union(*(_leaf_keys(cpu[s], s, cls) for s, cls in SECTIONS.items()))
    assert used <= described
    assert len(rows) == len(described)
    for key, _, doc in rows:
        assert doc and "\n" not in doc and len(doc) <= 90, key
    assert ("train_latent.decay", "in (0, 1]",
            "alpha, loss weight decay per prediction step") in rows
    assert ("pretrain.ppo.schedule", "one of adaptive, kl_per_update, fixed",
            "rate follows the KL at every minibatch (rsl-rl's), once per update, or fixed") in rows


def test_a_field_without_a_declaration_is_a_bug() -> None:
    @dataclasses.dataclass(frozen=True)
    class Bad(Checked):
        x: int

    with pytest.raises(TypeError, match=r"Bad.x is not declared with param\(\)"):
        Bad(1)
