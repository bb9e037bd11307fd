"""Typed, frozen configuration: one dataclass per ``params.yaml`` section.

Fields carry no defaults: ``params.yaml`` is the only place a value lives. Loading
rejects unknown keys, missing keys and values of the wrong type, naming the full key
(``train_latent.learning_rate``). Range checks live in each class's ``__post_init__``.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, TypeVar

import yaml

from bmi.errors import BmiError

T = TypeVar("T")


# --------------------------------------------------------------------------- loading
def _convert(value: Any, tp: Any, key: str) -> Any:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise BmiError(f"params key '{key}' must be a mapping, got {type(value).__name__}")
        return _build(tp, value, key)
    if origin is Literal:
        if value not in args:
            raise BmiError(f"params key '{key}' must be one of {list(args)}, got {value!r}")
        return value
    if origin is list:
        if not isinstance(value, list):
            raise BmiError(f"params key '{key}' must be a list, got {type(value).__name__}")
        return tuple(_convert(v, args[0], f"{key}[{i}]") for i, v in enumerate(value))
    if origin is dict:
        if not isinstance(value, dict):
            raise BmiError(f"params key '{key}' must be a mapping, got {type(value).__name__}")
        return types.MappingProxyType(
            {str(k): _convert(v, args[1], f"{key}.{k}") for k, v in value.items()}
        )
    if tp is bool:
        if not isinstance(value, bool):
            raise BmiError(f"params key '{key}' must be true or false, got {value!r}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise BmiError(f"params key '{key}' must be an integer, got {value!r}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise BmiError(f"params key '{key}' must be a number, got {value!r}")
        if not math.isfinite(value):
            raise BmiError(f"params key '{key}' must be finite, got {value!r}")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise BmiError(f"params key '{key}' must be a string, got {value!r}")
        return value
    raise TypeError(f"unsupported config type {tp!r} for '{key}'")  # a bug, not user input


def _build(cls: type[T], data: dict[str, Any], prefix: str) -> T:
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
    unknown = sorted(set(data) - set(names))
    if unknown:
        raise BmiError(f"unknown params key '{_join(prefix, unknown[0])}'")
    missing = [n for n in names if n not in data]
    if missing:
        raise BmiError(f"missing params key '{_join(prefix, missing[0])}'")
    kwargs = {n: _convert(data[n], hints[n], _join(prefix, n)) for n in names}
    try:
        return cls(**kwargs)
    except ValueError as exc:  # raised by __post_init__ range checks
        raise BmiError(str(exc)) from None


def _join(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


def from_dict(cls: type[T], data: dict[str, Any], section: str) -> T:
    """Build ``cls`` from a plain mapping; ``section`` prefixes key names in errors."""
    return _build(cls, data, section)


def read_params(path: str | Path) -> dict[str, Any]:
    """Read a params file as a mapping; a missing or malformed file is a ``BmiError``."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise BmiError(f"{path}: params file not found") from None
    except yaml.YAMLError as exc:
        raise BmiError(f"{path}: not valid YAML ({exc})") from None
    if not isinstance(data, dict):
        raise BmiError(f"{path}: must hold a mapping of sections")
    return data


def load_section(cls: type[T], path: str | Path, section: str) -> T:
    """Load one section of a params file into its config class.

    The whole file is validated first, so a typo anywhere is reported by any stage.
    """
    return validate_params(read_params(path), str(path))[section]


def to_dict(config: Any) -> Any:
    """The plain-data form of a config (for writing the resolved config beside outputs)."""
    if dataclasses.is_dataclass(config):
        return {f.name: to_dict(getattr(config, f.name)) for f in dataclasses.fields(config)}
    if isinstance(config, tuple | list):
        return [to_dict(v) for v in config]
    if isinstance(config, types.MappingProxyType | dict):
        return {k: to_dict(v) for k, v in config.items()}
    return config


RUN_SETTINGS: dict[str, tuple[str, ...]] = {"env": ("nthread",),
                                            "pretrain": ("checkpoint_interval",)}
"""Params keys that decide how a run goes, not what it computes (the results do not depend
on them: tested). DVC does not track them (``dvc.yaml`` lists the other keys of their
sections) and no artifact records them (``result_dict``), so changing one reruns nothing."""


def result_dict(section: str, config: Any) -> dict[str, Any]:
    """``to_dict(config)`` of params section ``section`` without its ``RUN_SETTINGS``."""
    skip = RUN_SETTINGS.get(section, ())
    return {k: v for k, v in to_dict(config).items() if k not in skip}


def _require(ok: bool, message: str) -> None:
    if not ok:
        raise ValueError(message)


# --------------------------------------------------------------------------- sections
@dataclass(frozen=True)
class SyntheticConfig:
    """Small generated motions in the dataset's format (the ``smoke`` profile)."""

    trajectories: int
    steps: int
    seed: int

    def __post_init__(self) -> None:
        _require(self.trajectories >= 1, "params key 'fetch.synthetic.trajectories' must be >= 1")
        _require(self.steps >= 2, "params key 'fetch.synthetic.steps' must be >= 2")


@dataclass(frozen=True)
class FetchConfig:
    """Section ``fetch``: where the 13 motion files come from."""

    dataset: Literal["fld_mit_humanoid", "synthetic"]
    upstream_ref: str
    timeout_s: float
    synthetic: SyntheticConfig

    def __post_init__(self) -> None:
        _require(self.timeout_s > 0, "params key 'fetch.timeout_s' must be > 0")


@dataclass(frozen=True)
class SourceConfig:
    """A user motion file in the dataset's format, added to the prepared dataset."""

    name: str
    path: str


@dataclass(frozen=True)
class PrepareConfig:
    """Section ``prepare``: conversion, checks and normalisation of the motions."""

    motions: list[str]
    extra_sources: list[SourceConfig]
    dt: float
    min_base_height: float
    max_base_height: float
    quat_norm_tol: float
    std_eps: float

    def __post_init__(self) -> None:
        _require(len(self.motions) + len(self.extra_sources) >= 1,
                 "params key 'prepare.motions' must name at least one motion")
        names = [*self.motions, *(s.name for s in self.extra_sources)]
        _require(len(set(names)) == len(names), "params key 'prepare.motions': duplicate names")
        _require(self.dt > 0, "params key 'prepare.dt' must be > 0")
        _require(self.min_base_height < self.max_base_height,
                 "params key 'prepare.min_base_height' must be < 'prepare.max_base_height'")
        _require(self.quat_norm_tol > 0, "params key 'prepare.quat_norm_tol' must be > 0")
        _require(self.std_eps > 0, "params key 'prepare.std_eps' must be > 0")


@dataclass(frozen=True)
class LatentModelConfig:
    """The periodic autoencoder's shape (paper appendix, architecture table)."""

    window: int
    latent_channels: int
    encoder_channels: list[int]
    decoder_channels: list[int]
    target_frame: int

    def __post_init__(self) -> None:
        _require(self.window >= 3 and self.window % 2 == 1,
                 "params key 'train_latent.model.window' must be odd and >= 3")
        _require(0 <= self.target_frame < self.window,
                 "params key 'train_latent.model.target_frame' must be in [0, window)")
        _require(self.latent_channels >= 1,
                 "params key 'train_latent.model.latent_channels' must be >= 1")
        _require(len(self.encoder_channels) >= 1 and min(self.encoder_channels) >= 1,
                 "params key 'train_latent.model.encoder_channels' must be positive sizes")
        _require(len(self.decoder_channels) >= 1 and min(self.decoder_channels) >= 1,
                 "params key 'train_latent.model.decoder_channels' must be positive sizes")


@dataclass(frozen=True)
class VariantConfig:
    """One latent-model variant: ``fld`` (beta = 0) or ``scae`` (beta > 0)."""

    beta: float

    def __post_init__(self) -> None:
        _require(self.beta >= 0, "params key 'train_latent.variants.*.beta' must be >= 0")


@dataclass(frozen=True)
class FidelityConfig:
    """The decoded references ``train_latent`` measures: episodes per motion and length.

    With ``evaluate``'s values (and ``build_buffer.stride`` 1) they are exactly the
    references the evaluation episodes track.
    """

    episodes_per_motion: int
    episode_length_s: float

    def __post_init__(self) -> None:
        _require(self.episodes_per_motion >= 1,
                 "params key 'train_latent.fidelity.episodes_per_motion' must be >= 1")
        _require(self.episode_length_s > 0,
                 "params key 'train_latent.fidelity.episode_length_s' must be > 0")


@dataclass(frozen=True)
class TrainLatentConfig:
    """Section ``train_latent``: model, multi-step loss, optimiser and schedule."""

    seed: int
    device: str
    model: LatentModelConfig
    horizon: int
    horizon_samples: int
    decay: float
    learning_rate: float
    weight_decay: float
    iterations: int
    epochs: int
    minibatches: int
    samples_per_iteration: int
    eval_stride: int
    fidelity: FidelityConfig
    variants: dict[str, VariantConfig]

    def __post_init__(self) -> None:
        _require(self.horizon >= 0, "params key 'train_latent.horizon' must be >= 0")
        _require(self.horizon_samples >= 0,
                 "params key 'train_latent.horizon_samples' must be >= 0 (0 = all windows)")
        _require(0 < self.decay <= 1, "params key 'train_latent.decay' must be in (0, 1]")
        _require(self.learning_rate > 0, "params key 'train_latent.learning_rate' must be > 0")
        _require(self.weight_decay >= 0, "params key 'train_latent.weight_decay' must be >= 0")
        _require(self.iterations >= 1, "params key 'train_latent.iterations' must be >= 1")
        _require(self.epochs >= 1, "params key 'train_latent.epochs' must be >= 1")
        _require(self.minibatches >= 1, "params key 'train_latent.minibatches' must be >= 1")
        _require(self.samples_per_iteration >= 0,
                 "params key 'train_latent.samples_per_iteration' must be >= 0 (0 = all)")
        _require(self.eval_stride >= 1, "params key 'train_latent.eval_stride' must be >= 1")
        _require(len(self.variants) >= 1, "params key 'train_latent.variants' must not be empty")


@dataclass(frozen=True)
class BuildBufferConfig:
    """Section ``build_buffer``: encoding every window and the latent figures."""

    stride: int
    batch_size: int
    phase_figure_motions: list[str]

    def __post_init__(self) -> None:
        _require(self.stride >= 1, "params key 'build_buffer.stride' must be >= 1")
        _require(self.batch_size >= 1, "params key 'build_buffer.batch_size' must be >= 1")


@dataclass(frozen=True)
class RewardTermConfig:
    """One reward term: its weight and the keyword parameters of its function."""

    weight: float
    params: dict[str, float]


@dataclass(frozen=True)
class ObservationConfig:
    """Observation scales and noise levels (paper appendix, observation table).

    The table's noise levels are in scaled units (legged_gym's convention, which FLD and
    BMI inherit): each entry is ``scale * value + U(-noise, noise)``.
    """

    lin_vel_scale: float
    ang_vel_scale: float
    joint_vel_scale: float
    lin_vel_noise: float
    ang_vel_noise: float
    gravity_noise: float
    joint_pos_noise: float
    joint_vel_noise: float
    clip: float

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            _require(getattr(self, f.name) >= 0,
                     f"params key 'env.observation.{f.name}' must be >= 0")
        _require(self.clip > 0, "params key 'env.observation.clip' must be > 0")


@dataclass(frozen=True)
class DomainRandConfig:
    """Domain randomisation (FLD's MIT Humanoid settings)."""

    observation_noise: bool
    added_base_mass: list[float]
    push_interval_s: float
    max_push_vel: float

    def __post_init__(self) -> None:
        _require(len(self.added_base_mass) == 2
                 and self.added_base_mass[0] <= self.added_base_mass[1],
                 "params key 'env.domain_rand.added_base_mass' must be [low, high]")
        _require(self.push_interval_s >= 0,
                 "params key 'env.domain_rand.push_interval_s' must be >= 0 (0 = no pushes)")
        _require(self.max_push_vel >= 0, "params key 'env.domain_rand.max_push_vel' must be >= 0")


@dataclass(frozen=True)
class TrackingTerminationConfig:
    """Tracking terminations: the robot stopped following its reference (mjlab, ASAP).

    The body-height threshold follows a curriculum over the mean episode length
    (``bmi.env.terminations.HeightCurriculum``).
    """

    enabled: bool
    gravity_z_error: float
    height_error_start: float
    height_error_end: float
    curriculum_from: float
    curriculum_to: float
    length_ema: float

    def __post_init__(self) -> None:
        key = "params key 'env.termination.tracking"
        _require(self.gravity_z_error > 0, f"{key}.gravity_z_error' must be > 0")
        _require(self.height_error_start >= self.height_error_end > 0,
                 f"{key}.height_error_start' must be >= 'height_error_end' > 0")
        _require(0 <= self.curriculum_from <= self.curriculum_to <= 1,
                 f"{key}.curriculum_from' and 'curriculum_to' must satisfy "
                 "0 <= from <= to <= 1")
        _require(0 < self.length_ema <= 1, f"{key}.length_ema' must be in (0, 1]")


@dataclass(frozen=True)
class TerminationConfig:
    """When an episode ends before its time limit."""

    base_contact: bool
    min_base_height: float
    max_tilt: float
    tracking: TrackingTerminationConfig

    def __post_init__(self) -> None:
        _require(0 < self.max_tilt <= math.pi,
                 "params key 'env.termination.max_tilt' must be in (0, pi]")


@dataclass(frozen=True)
class SamplingConfig:
    """How references are drawn at reset: ``uniform`` (the paper's) or ``adaptive``.

    ``adaptive``: over (motion, phase bin) cells, with weights from an EMA of each
    cell's failure rate plus a uniform floor (``bmi.env.sampling``).
    """

    mode: Literal["uniform", "adaptive"]
    phase_bins: int
    failure_ema: float
    uniform_floor: float

    def __post_init__(self) -> None:
        key = "params key 'env.sampling"
        _require(self.phase_bins >= 1, f"{key}.phase_bins' must be >= 1")
        _require(0 < self.failure_ema <= 1, f"{key}.failure_ema' must be in (0, 1]")
        _require(0 <= self.uniform_floor <= 1, f"{key}.uniform_floor' must be in [0, 1]")


@dataclass(frozen=True)
class AdaptiveToleranceConfig:
    """Adaptive tracking tolerance (KungfuBot/PBHC): each tracking term's tolerance follows
    the EMA of its batch mean squared error and only ever tightens."""

    enabled: bool
    ema: float

    def __post_init__(self) -> None:
        _require(0 < self.ema <= 1, "params key 'env.adaptive_tolerance.ema' must be in (0, 1]")


@dataclass(frozen=True)
class EnvConfig:
    """Section ``env``: the latent-conditioned tracking environment."""

    num_envs: int
    nthread: int
    decimation: int
    episode_length_s: float
    action_scale: float
    action_clip: float
    only_positive_rewards: bool
    observation: ObservationConfig
    domain_rand: DomainRandConfig
    termination: TerminationConfig
    sampling: SamplingConfig
    adaptive_tolerance: AdaptiveToleranceConfig
    critic_target: bool
    rewards: dict[str, RewardTermConfig]

    def __post_init__(self) -> None:
        _require(self.num_envs >= 1, "params key 'env.num_envs' must be >= 1")
        _require(self.nthread >= 0, "params key 'env.nthread' must be >= 0 (0 = one per core)")
        _require(self.decimation >= 1, "params key 'env.decimation' must be >= 1")
        _require(self.episode_length_s > 0, "params key 'env.episode_length_s' must be > 0")
        _require(self.action_scale > 0, "params key 'env.action_scale' must be > 0")
        _require(self.action_clip > 0, "params key 'env.action_clip' must be > 0")
        _require(len(self.rewards) >= 1, "params key 'env.rewards' must name at least one term")


@dataclass(frozen=True)
class PolicyConfig:
    """Actor and critic MLPs (paper appendix, policy architecture table)."""

    actor_hidden_dims: list[int]
    critic_hidden_dims: list[int]
    activation: Literal["elu", "relu", "tanh"]
    init_noise_std: float
    obs_normalization: bool

    def __post_init__(self) -> None:
        _require(len(self.actor_hidden_dims) >= 1 and min(self.actor_hidden_dims) >= 1,
                 "params key 'pretrain.policy.actor_hidden_dims' must be positive sizes")
        _require(len(self.critic_hidden_dims) >= 1 and min(self.critic_hidden_dims) >= 1,
                 "params key 'pretrain.policy.critic_hidden_dims' must be positive sizes")
        _require(self.init_noise_std > 0, "params key 'pretrain.policy.init_noise_std' must be > 0")


@dataclass(frozen=True)
class PpoConfig:
    """PPO (paper appendix, policy training table; rsl-rl's names)."""

    learning_rate: float
    schedule: Literal["adaptive", "fixed"]
    desired_kl: float
    num_learning_epochs: int
    num_mini_batches: int
    gamma: float
    lam: float
    clip_param: float
    entropy_coef: float
    value_loss_coef: float
    max_grad_norm: float
    use_clipped_value_loss: bool

    def __post_init__(self) -> None:
        _require(self.learning_rate > 0, "params key 'pretrain.ppo.learning_rate' must be > 0")
        _require(self.desired_kl > 0, "params key 'pretrain.ppo.desired_kl' must be > 0")
        _require(self.num_learning_epochs >= 1,
                 "params key 'pretrain.ppo.num_learning_epochs' must be >= 1")
        _require(self.num_mini_batches >= 1,
                 "params key 'pretrain.ppo.num_mini_batches' must be >= 1")
        _require(0 < self.gamma <= 1, "params key 'pretrain.ppo.gamma' must be in (0, 1]")
        _require(0 <= self.lam <= 1, "params key 'pretrain.ppo.lam' must be in [0, 1]")
        _require(self.clip_param > 0, "params key 'pretrain.ppo.clip_param' must be > 0")
        _require(self.max_grad_norm > 0, "params key 'pretrain.ppo.max_grad_norm' must be > 0")


@dataclass(frozen=True)
class PretrainConfig:
    """Section ``pretrain``: PPO on the tracking environment, one run per latent variant."""

    seed: int
    device: str
    iterations: int
    num_steps_per_env: int
    checkpoint_interval: int
    policy: PolicyConfig
    ppo: PpoConfig

    def __post_init__(self) -> None:
        _require(self.iterations >= 1, "params key 'pretrain.iterations' must be >= 1")
        _require(self.num_steps_per_env >= 1,
                 "params key 'pretrain.num_steps_per_env' must be >= 1")
        _require(self.checkpoint_interval >= 1,
                 "params key 'pretrain.checkpoint_interval' must be >= 1")


@dataclass(frozen=True)
class FinetuneConfig:
    """Section ``finetune``: Algorithm 1 (BMI) from the SCAE policy and decoder."""

    seed: int
    iterations: int
    ppo_iterations: int
    decoder_epochs: int
    decoder_minibatches: int
    decoder_learning_rate: float
    beta: float
    decoder_stop_loss: float

    def __post_init__(self) -> None:
        _require(self.iterations >= 1, "params key 'finetune.iterations' must be >= 1")
        _require(self.decoder_stop_loss >= 0,
                 "params key 'finetune.decoder_stop_loss' must be >= 0 (0 = never stop)")
        _require(self.ppo_iterations >= 1, "params key 'finetune.ppo_iterations' must be >= 1")
        _require(self.decoder_epochs >= 1, "params key 'finetune.decoder_epochs' must be >= 1")
        _require(self.decoder_minibatches >= 1,
                 "params key 'finetune.decoder_minibatches' must be >= 1")
        _require(self.decoder_learning_rate > 0,
                 "params key 'finetune.decoder_learning_rate' must be > 0")
        _require(self.beta >= 0, "params key 'finetune.beta' must be >= 0")


@dataclass(frozen=True)
class EvaluateConfig:
    """Section ``evaluate``: episodes, the robustness variant, metric thresholds, outputs."""

    seed: int
    episodes_per_motion: int
    episode_length_s: float
    added_base_mass: float
    observation_noise: bool
    kick_height: float
    jump_height: float
    saturation: float
    video: bool

    def __post_init__(self) -> None:
        _require(self.episodes_per_motion >= 1,
                 "params key 'evaluate.episodes_per_motion' must be >= 1")
        _require(self.episode_length_s > 0, "params key 'evaluate.episode_length_s' must be > 0")
        _require(self.kick_height > 0, "params key 'evaluate.kick_height' must be > 0")
        _require(self.jump_height > 0, "params key 'evaluate.jump_height' must be > 0")
        _require(0 < self.saturation <= 1, "params key 'evaluate.saturation' must be in (0, 1]")


SECTIONS: dict[str, type] = {
    "fetch": FetchConfig,
    "prepare": PrepareConfig,
    "train_latent": TrainLatentConfig,
    "build_buffer": BuildBufferConfig,
    "env": EnvConfig,
    "pretrain": PretrainConfig,
    "finetune": FinetuneConfig,
    "evaluate": EvaluateConfig,
}
"""Every params section and its config class."""


def validate_params(data: dict[str, Any], source: str) -> dict[str, Any]:
    """Check a whole params mapping: known sections only, each complete and well-typed."""
    unknown = sorted(set(data) - set(SECTIONS))
    if unknown:
        raise BmiError(f"{source}: unknown params section '{unknown[0]}'")
    missing = sorted(set(SECTIONS) - set(data))
    if missing:
        raise BmiError(f"{source}: missing params section '{missing[0]}'")
    try:
        return {name: from_dict(cls, data[name], name) for name, cls in SECTIONS.items()}
    except BmiError as exc:
        raise BmiError(f"{source}: {exc}") from None
