"""Typed, frozen configuration: one dataclass per ``params.yaml`` section.

Fields carry no defaults: ``params.yaml`` is the only place a value lives. Each field is
declared with :func:`param`: a one-line description and its bounds, in the field's
metadata. Loading rejects unknown keys, missing keys, values of the wrong type and values
out of bounds, naming the full key path (``train_latent.variants.scae.beta``) and the
field's description; ``describe()`` lists every key with both (``bmi profile describe``),
the reference the params files' comments follow. Rules between fields live in each
class's ``_check``.
"""

from __future__ import annotations

import dataclasses
import math
import re
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, TypeVar

import yaml

from bmi.errors import BmiError
from bmi.motion.names import DATASET_MOTIONS, DEEPMIMIC_CLIPS
from bmi.robot.constants import JOINT_NAMES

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
    except Invalid as exc:  # raised by the bounds and rules of __post_init__
        raise BmiError(f"params key '{_join(prefix, exc.field)}' {exc.text}") from None


def _join(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


def from_dict(cls: type[T], data: dict[str, Any], section: str) -> T:
    """Build ``cls`` from a plain mapping; ``section`` prefixes key names in errors."""
    return _build(cls, data, section)


class ParamsLoader(yaml.SafeLoader):
    """PyYAML's safe loader, reading ``1e-06`` as the float YAML 1.2 (and DVC) mean.

    PyYAML follows YAML 1.1, whose floats need a dot: ``1e-06`` would be a string. DVC
    writes a small float that way when ``dvc exp run -S key=1.0e-6`` sets it.
    """


ParamsLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float", re.compile(r"^[-+]?[0-9][0-9_]*[eE][-+]?[0-9]+$"),
    list("-+0123456789"))


def load_yaml(text: str) -> Any:
    """``text`` as params data (:class:`ParamsLoader`)."""
    return yaml.load(text, Loader=ParamsLoader)  # a SafeLoader: no objects


def read_params(path: str | Path) -> dict[str, Any]:
    """Read a params file as a mapping; a missing or malformed file is a ``BmiError``."""
    path = Path(path)
    try:
        data = load_yaml(path.read_text())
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


# --------------------------------------------------------------------------- fields
class Invalid(ValueError):
    """A config value out of its bounds: ``field`` (relative to its class) and what is wrong."""

    def __init__(self, field: str, text: str) -> None:
        super().__init__(f"'{field}' {text}")
        self.field, self.text = field, text


def param(doc: str, *, gt: float | None = None, ge: float | None = None,
          lt: float | None = None, le: float | None = None, odd: bool = False,
          min_items: int | None = None) -> Any:
    """A config field: its one-line description and bounds (numbers, or each item of a list
    or value of a mapping; ``min_items`` for lists and mappings). No default: params.yaml
    holds every value."""
    return dataclasses.field(metadata={"doc": doc, "gt": gt, "ge": ge, "lt": lt, "le": le,
                                       "odd": odd, "min_items": min_items})


def bounds_text(meta: typing.Mapping[str, Any]) -> str:
    """``meta``'s bounds in words (``in (0, 1]``, ``>= 1``), or ``""``."""
    low = (f"({meta['gt']:g}" if meta["gt"] is not None
           else f"[{meta['ge']:g}" if meta["ge"] is not None else None)
    high = (f"{meta['lt']:g})" if meta["lt"] is not None
            else f"{meta['le']:g}]" if meta["le"] is not None else None)
    parts = []
    if low and high:
        parts.append(f"in {low}, {high}")
    elif low:
        parts.append(("> " if low[0] == "(" else ">= ") + low[1:])
    elif high:
        parts.append(("< " if high[-1] == ")" else "<= ") + high[:-1])
    if meta["odd"]:
        parts.append("odd")
    return " and ".join(parts)


def _items_text(meta: typing.Mapping[str, Any]) -> str:
    n = meta["min_items"]
    return f"at least {n} item{'s' if n > 1 else ''}" if n else ""


def _in_bounds(x: float, meta: typing.Mapping[str, Any]) -> bool:
    return ((meta["gt"] is None or x > meta["gt"]) and (meta["ge"] is None or x >= meta["ge"])
            and (meta["lt"] is None or x < meta["lt"]) and (meta["le"] is None or x <= meta["le"])
            and (not meta["odd"] or x % 2 == 1))


class Checked:
    """Base of every config class: checks each field against its :func:`param` bounds,
    then the class's own rules between fields (``_check``)."""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            meta, value = f.metadata, getattr(self, f.name)
            if "doc" not in meta:
                raise TypeError(f"{type(self).__name__}.{f.name} is not declared with param()")
            if isinstance(value, tuple | types.MappingProxyType | dict):
                if meta["min_items"] and len(value) < meta["min_items"]:
                    raise Invalid(f.name, f"must have {_items_text(meta)} ({meta['doc']})")
                items = (tuple((f.name, x) for x in value) if isinstance(value, tuple)
                         else tuple((f"{f.name}.{k}", x) for k, x in value.items()))
            else:
                items = ((f.name, value),)
            for name, x in items:
                if isinstance(x, int | float) and not isinstance(x, bool) \
                        and not _in_bounds(x, meta):
                    raise Invalid(name, f"must be {bounds_text(meta)}, got {x!r} "
                                        f"({meta['doc']})")
        self._check()

    def _check(self) -> None:
        """Rules between fields; raise :class:`Invalid` naming the field."""


def _require(ok: bool, field: str, text: str) -> None:
    if not ok:
        raise Invalid(field, text)


STATE_GROUP_NAMES = ("lin_vel", "ang_vel", "gravity", "leg_joints", "arm_joints")
"""The robot state's groups in the decoder's loss (``bmi.rl.bmi_decoder.STATE_GROUPS``)."""


EXTRA_DIR = "data/raw/extra"
"""Your own motion files (``prepare.extra_sources``): the prepare stage's DVC dependency."""
CLIPS_DIR = "data/raw/clips"
"""Your own DeepMimic-format clips (``retarget.extra_clips``): the retarget stage's."""


def _under(path: str, folder: str) -> bool:
    """Whether the relative path ``path`` names a file inside ``folder`` (no ``..``)."""
    parts = Path(path).parts
    return (not Path(path).is_absolute() and ".." not in parts
            and Path(*parts[:len(Path(folder).parts)]) == Path(folder)
            and len(parts) > len(Path(folder).parts))


# --------------------------------------------------------------------------- sections
@dataclass(frozen=True)
class SyntheticConfig(Checked):
    """Small generated motions in the dataset's format (the ``smoke`` profile)."""

    trajectories: int = param("generated trajectories per motion", ge=1)
    steps: int = param("frames per generated trajectory", ge=2)
    seed: int = param("seed of the generated motions")


@dataclass(frozen=True)
class FetchConfig(Checked):
    """Section ``fetch``: where the 13 motion files come from."""

    dataset: Literal["fld_mit_humanoid", "synthetic"] = param(
        "FLD's MIT Humanoid motions, or small generated ones (no download)")
    upstream_ref: str = param("git ref of mit-biomimetics/fld; the files are SHA-256 pinned")
    timeout_s: float = param("download timeout per file (s)", gt=0)
    synthetic: SyntheticConfig = param("the generated motions")


@dataclass(frozen=True)
class SourceConfig(Checked):
    """A user motion file in the dataset's format, added to the prepared dataset."""

    name: str = param("the motion's name in every later stage")
    path: str = param(f"the file under {EXTRA_DIR}/, [trajectories, steps, 52] in the "
                      "dataset's format")
    use: Literal["train", "unseen"] = param(
        "train (trained on, like the dataset's motions) or unseen (only evaluated)")

    def _check(self) -> None:
        _require(_under(self.path, EXTRA_DIR), "path",
                 f"{self.path!r} must lie under {EXTRA_DIR}/ (the prepare stage's DVC "
                 "dependency: a file elsewhere would not rerun it when it changes)")


@dataclass(frozen=True)
class ExtraClipConfig(Checked):
    """A DeepMimic-format clip of your own and its character file, retargeted like the
    pinned clips (``prepare.retargeted`` decides whether it trains)."""

    name: str = param("the clip's name: its motion is retarget.motion_prefix + this")
    file: str = param(f"the clip (humanoid3d format) under {CLIPS_DIR}/")
    character: str = param(f"its character file under {CLIPS_DIR}/ (humanoid3d joints)")

    def _check(self) -> None:
        for key in ("file", "character"):
            value = getattr(self, key)
            _require(_under(value, CLIPS_DIR), key,
                     f"{value!r} must lie under {CLIPS_DIR}/ (the retarget stage's DVC "
                     "dependency: a file elsewhere would not rerun it when it changes)")


@dataclass(frozen=True)
class PrepareConfig(Checked):
    """Section ``prepare``: conversion, checks and normalisation of the motions."""

    motions: list[str] = param("the dataset's motions to prepare")
    extra_sources: list[SourceConfig] = param("your own motion files beside the dataset's")
    retargeted: Literal["unseen", "train", "none"] = param(
        "the retargeted clips: unseen (only evaluated), train (trained on) or none")
    dt: float = param("frame time of the motion files (s)", gt=0)
    min_base_height: float = param("lowest plausible base height (m)")
    max_base_height: float = param("highest plausible base height (m)")
    quat_norm_tol: float = param("| |q| - 1 | allowed for quaternions and gravity vectors",
                                 gt=0)
    std_eps: float = param("added to the normalisation std (FLD)", gt=0)

    def _check(self) -> None:
        _require(len(self.motions) + len(self.extra_sources) >= 1, "motions",
                 "must name at least one motion")
        names = [*self.motions, *(s.name for s in self.extra_sources)]
        _require(len(set(names)) == len(names), "motions", "has duplicate names")
        for name in self.motions:
            _require(name in DATASET_MOTIONS, "motions",
                     f"entry {name!r} is no motion of the dataset; its motions: "
                     f"{', '.join(DATASET_MOTIONS)} (your own files go in 'extra_sources')")
        _require(self.min_base_height < self.max_base_height, "min_base_height",
                 "must be < 'max_base_height'")


@dataclass(frozen=True)
class FetchMocapConfig(Checked):
    """Section ``fetch_mocap``: the DeepMimic humanoid3d clips and character, SHA-256 pinned."""

    mocap: Literal["deepmimic", "none"] = param(
        "DeepMimic's clips, or none (no retargeted motions: the smoke profile)")
    upstream_ref: str = param("git ref of xbpeng/DeepMimic; the files are SHA-256 pinned")
    timeout_s: float = param("download timeout per file (s)", gt=0)


@dataclass(frozen=True)
class StanceConfig(Checked):
    """When a human foot stands, and how the robot's standing foot is held (m, m/s)."""

    height: float = param("human sole's lowest corner below this (m) and ...", gt=0)
    speed: float = param("... its ground speed below this (m/s) = standing", gt=0)
    release: float = param("standing goes on while below release x both (hysteresis)", ge=1)
    min_frames: int = param("shorter runs of standing are not stance", ge=1)
    blend_frames: int = param("frames over which a held foot blends into its free target",
                              ge=0)


@dataclass(frozen=True)
class IkConfig(Checked):
    """mink's tasks and solver (bmi/retarget/solver.py). Costs weigh errors in m and rad."""

    iterations: int = param("solver steps per frame (each dt / iterations)", ge=1)
    damping: float = param("Levenberg-Marquardt damping of every step", ge=0)
    posture_cost: float = param("pull of every joint towards FLD's default pose", ge=0)
    shoulder_posture_cost: float = param("the same for shoulder pitch and yaw (arm branch)",
                                         ge=0)
    base_position_cost: float = param("base position task", ge=0)
    base_orientation_cost: float = param("base orientation task", ge=0)
    foot_position_cost: float = param("foot position tasks (ankle joint)", ge=0)
    foot_orientation_cost: float = param("foot orientation tasks", ge=0)
    knee_cost: float = param("knee position tasks", ge=0)
    elbow_cost: float = param("elbow position tasks", ge=0)
    hand_cost: float = param("hand position tasks", ge=0)
    joint_ranges: dict[str, list[float]] = param(
        "joint name without left_/right_ -> [low, high] rad, narrower than the model's")

    def _check(self) -> None:
        joints = sorted({n.split("_", 1)[1] for n in JOINT_NAMES})
        for name, pair in self.joint_ranges.items():
            _require(name in joints, "joint_ranges",
                     f"entry {name!r} names no joint; the joints (without left_/right_): "
                     f"{', '.join(joints)}")
            _require(len(pair) == 2 and pair[0] < pair[1], "joint_ranges",
                     f"entry {name!r} must be [low, high] with low < high")


@dataclass(frozen=True)
class RetargetConfig(Checked):
    """Section ``retarget``: the clips to retarget and how (bmi/retarget/)."""

    clips: list[str] = param("DeepMimic clips (humanoid3d_<clip>.txt) to retarget; may be "
                             "empty")
    motion_prefix: str = param("prefix of their motion names in every later stage")
    trajectories: int = param("trajectories per motion, starting at spread phases", ge=1)
    steps: int = param("frames per trajectory (the dataset's 240)", ge=3)
    dt: float = param("frame time of the output (s): the dataset's 50 Hz", gt=0)
    close_s: float = param("a non-looping clip is closed into a loop over this (s)", gt=0)
    warmup_s: float = param("motion solved before the first kept frame (s)", ge=0)
    torso_blend: float = param("base orientation: 0 the human pelvis's, 1 its chest's",
                               ge=0, le=1)
    stance: StanceConfig = param("contact clean-up")
    ik: IkConfig = param("inverse kinematics")
    validate: dict[str, str] = param("clip -> the dataset motion made from it (validation)")
    extra_clips: list[ExtraClipConfig] = param("your own DeepMimic-format clips")

    def _check(self) -> None:
        _require(len(set(self.clips)) == len(self.clips), "clips", "has duplicate names")
        names = [c.name for c in self.extra_clips]
        for name in names:
            _require(name not in self.clips and names.count(name) == 1, "extra_clips",
                     f"entry {name!r} is used twice (names must differ from each other "
                     "and from 'clips')")
        for clip in self.clips:
            _require(clip in DEEPMIMIC_CLIPS, "clips",
                     f"entry {clip!r} is no pinned DeepMimic clip; the clips: "
                     f"{', '.join(DEEPMIMIC_CLIPS)}")
        for clip, motion in self.validate.items():
            _require(clip in self.clips, "validate", f"names clip {clip!r}, not in 'clips'")
            _require(motion in DATASET_MOTIONS, "validate",
                     f"entry {clip!r}: {motion!r} is no motion of the dataset; its motions: "
                     f"{', '.join(DATASET_MOTIONS)}")


@dataclass(frozen=True)
class LatentModelConfig(Checked):
    """The periodic autoencoder's shape (paper appendix, architecture table)."""

    window: int = param("H, frames per window", ge=3, odd=True)
    latent_channels: int = param("c, latent channels (one phase each)", ge=1)
    encoder_channels: list[int] = param("encoder convolution widths", ge=1, min_items=1)
    decoder_channels: list[int] = param("decoder convolution widths", ge=1, min_items=1)
    target_frame: int = param("the window frame that is the reference state", ge=0)

    def _check(self) -> None:
        _require(self.target_frame < self.window, "target_frame", "must be in [0, window)")


@dataclass(frozen=True)
class VariantConfig(Checked):
    """One latent-model variant: ``fld`` (beta = 0) or ``scae`` (beta > 0)."""

    beta: float = param("weight of the state-consistency loss (0: FLD)", ge=0)


@dataclass(frozen=True)
class FidelityConfig(Checked):
    """The decoded references ``train_latent`` measures: episodes per motion and length.

    With ``evaluate``'s values (and ``build_buffer.stride`` 1) they are exactly the
    references the evaluation episodes track.
    """

    episodes_per_motion: int = param("decoded references measured per motion", ge=1)
    episode_length_s: float = param("length of each decoded reference (s)", gt=0)


@dataclass(frozen=True)
class TrainLatentConfig(Checked):
    """Section ``train_latent``: model, multi-step loss, optimiser and schedule."""

    seed: int = param("seed of initialisation and sampling")
    device: str = param("torch device (cpu, cuda)")
    model: LatentModelConfig = param("the autoencoder's shape")
    horizon: int = param("N, multi-step prediction length (windows)", ge=0)
    horizon_samples: int = param("windows per group in each loss (0 = all N + 1)", ge=0)
    decay: float = param("alpha, loss weight decay per prediction step", gt=0, le=1)
    learning_rate: float = param("Adam's learning rate", gt=0)
    weight_decay: float = param("Adam's weight decay (L2)", ge=0)
    iterations: int = param("training iterations", ge=1)
    epochs: int = param("passes over each iteration's groups", ge=1)
    minibatches: int = param("minibatches per epoch", ge=1)
    samples_per_iteration: int = param("groups drawn per iteration (0 = all)", ge=0)
    eval_stride: int = param("errors measured on every n-th group of every trajectory", ge=1)
    fidelity: FidelityConfig = param("the decoded references measured after training")
    variants: dict[str, VariantConfig] = param("latent variants trained (fld, scae)",
                                               min_items=1)


@dataclass(frozen=True)
class BuildBufferConfig(Checked):
    """Section ``build_buffer``: encoding every window and the latent figures."""

    stride: int = param("frames between encoded windows", ge=1)
    batch_size: int = param("windows encoded per batch", ge=1)
    phase_figure_motions: list[str] = param("motions drawn in the phase figure")


@dataclass(frozen=True)
class RewardTermConfig(Checked):
    """One reward term: its weight and the keyword parameters of its function."""

    weight: float = param("per second; negative for penalties")
    params: dict[str, float] = param("the term function's keyword parameters")


@dataclass(frozen=True)
class ObservationConfig(Checked):
    """Observation scales and noise levels (paper appendix, observation table).

    The table's noise levels are in scaled units (legged_gym's convention, which FLD and
    BMI inherit): each entry is ``scale * value + U(-noise, noise)``.
    """

    lin_vel_scale: float = param("base linear velocity scale", ge=0)
    ang_vel_scale: float = param("base angular velocity scale", ge=0)
    joint_vel_scale: float = param("joint velocity scale", ge=0)
    lin_vel_noise: float = param("base linear velocity noise (scaled units)", ge=0)
    ang_vel_noise: float = param("base angular velocity noise (scaled units)", ge=0)
    gravity_noise: float = param("projected gravity noise", ge=0)
    joint_pos_noise: float = param("joint position noise (rad)", ge=0)
    joint_vel_noise: float = param("joint velocity noise (scaled units)", ge=0)
    clip: float = param("observations clipped to +-this", gt=0)
    reference_frames: list[int] = param(
        "reference frames after the target (0: the target) in the actor's observation", ge=0)

    def _check(self) -> None:
        _require(len(set(self.reference_frames)) == len(self.reference_frames),
                 "reference_frames", "has duplicate frames")


@dataclass(frozen=True)
class DomainRandConfig(Checked):
    """Domain randomisation (FLD's MIT Humanoid settings)."""

    observation_noise: bool = param("add the observation noise in training")
    added_base_mass: list[float] = param("[low, high] kg added to the base, drawn per robot")
    push_interval_s: float = param("seconds between pushes (0 = no pushes)", ge=0)
    max_push_vel: float = param("largest push, xy base velocity (m/s)", ge=0)

    def _check(self) -> None:
        _require(len(self.added_base_mass) == 2
                 and self.added_base_mass[0] <= self.added_base_mass[1],
                 "added_base_mass", "must be [low, high]")


@dataclass(frozen=True)
class BodyHeightConfig(Checked):
    """Body-height thresholds: ``|z - z ref|`` (m) above which a body ends an episode."""

    base: float = param("|z - z ref| of the base above this ends an episode (m)", gt=0, le=2)
    feet: float = param("|z - z ref| of either foot above this ends an episode (m)", gt=0, le=2)
    hands: float = param("|z - z ref| of either hand above this ends an episode (m)", gt=0,
                         le=2)


@dataclass(frozen=True)
class HeightCurriculumConfig(Checked):
    """An optional schedule that starts every body-height threshold looser and tightens
    it to ``height_error`` as episodes lengthen (``bmi.env.terminations.HeightCurriculum``)."""

    enabled: bool = param("start looser and tighten; false: height_error from the start")
    start: float = param("every body's threshold at the start (m)", gt=0, le=2)
    length_from: float = param("mean episode length share where tightening starts",
                               ge=0, le=1)
    length_to: float = param("mean episode length share where it ends", ge=0, le=1)
    length_ema: float = param("weight of each finished episode in that mean", gt=0, le=1)

    def _check(self) -> None:
        _require(self.length_from <= self.length_to, "length_from",
                 "must be <= 'length_to'")


@dataclass(frozen=True)
class TrackingTerminationConfig(Checked):
    """Tracking terminations: the robot stopped following its reference (mjlab, ASAP).

    Each tracked body's height threshold is fixed from the start (``height_error``), or
    follows the optional curriculum from a looser start (``curriculum``).
    """

    enabled: bool = param("end episodes whose robot stopped following its reference")
    gravity_z_error: float = param("|g_z - g_z ref| above this ends an episode", gt=0)
    heading_error: float = param("|heading - heading ref| above this ends an episode "
                                 "(rad; 0: never)", ge=0, le=math.pi)
    height_error: BodyHeightConfig = param("per-body height thresholds (m)")
    curriculum: HeightCurriculumConfig = param("optional looser start, tightened to them")

    def _check(self) -> None:
        loosest = max(self.height_error.base, self.height_error.feet, self.height_error.hands)
        _require(not self.curriculum.enabled or self.curriculum.start >= loosest,
                 "curriculum.start", f"must be >= every height_error ({loosest:g} m) when "
                 "the curriculum is enabled")


@dataclass(frozen=True)
class TerminationConfig(Checked):
    """When an episode ends before its time limit."""

    base_contact: bool = param("end an episode when the torso touches anything")
    min_base_height: float = param("base height below this ends an episode (m)")
    max_tilt: float = param("angle between the base z axis and the vertical (rad)",
                            gt=0, le=math.pi)
    tracking: TrackingTerminationConfig = param("tracking terminations")


@dataclass(frozen=True)
class SamplingConfig(Checked):
    """How references are drawn at reset: ``uniform`` (the paper's) or ``adaptive``.

    ``adaptive``: over (motion, phase bin) cells, with weights from an EMA of each
    cell's failure rate plus a uniform floor (``bmi.env.sampling``).
    """

    mode: Literal["uniform", "adaptive"] = param("uniform (the paper's) or failure-driven")
    phase_bins: int = param("phase bins per motion", ge=1)
    failure_ema: float = param("weight of each finished episode in its cell's failure rate",
                               gt=0, le=1)
    uniform_floor: float = param("share of draws spread evenly over the cells", ge=0, le=1)
    motion_weights: dict[str, float] = param(
        "motion -> multiplier of its share of the draws (not named: 1)", ge=0)
    failure_horizon_s: float = param(
        "0: an early end is a failure (1); > 0: it is 1 - time alive / this, >= 0 (s)", ge=0)


@dataclass(frozen=True)
class AdaptiveToleranceConfig(Checked):
    """Adaptive tracking tolerance (KungfuBot/PBHC): each tracking term's tolerance follows
    the EMA of its batch mean squared error and only ever tightens."""

    enabled: bool = param("tracking tolerances follow the batch's errors (PBHC)")
    ema: float = param("weight of each step's mean squared error", gt=0, le=1)


@dataclass(frozen=True)
class WarpConfig(Checked):
    """The MuJoCo Warp simulator (``env.backend: warp``, ``bmi.sim.mujoco_warp``)."""

    device: str = param("Warp device: cuda, cuda:N, or cpu (slow: tests)")
    nconmax: int = param("contacts per robot the buffers hold (overflow = diverged)", ge=1)
    njmax: int = param("constraint rows per robot the buffers hold (overflow = diverged)",
                       ge=1)
    cuda_graph: bool = param("replay the decimation loop as a captured CUDA graph")


@dataclass(frozen=True)
class EnvConfig(Checked):
    """Section ``env``: the latent-conditioned tracking environment."""

    num_envs: int = param("robots simulated together", ge=1)
    backend: Literal["cpu", "warp"] = param("simulator: MuJoCo's threaded CPU rollout or "
                                            "MuJoCo Warp")
    nthread: int = param("physics threads of the cpu backend (0 = one per core)", ge=0)
    warp: WarpConfig = param("the warp backend's device and buffer sizes")
    decimation: int = param("physics steps (dt 0.005 s) per policy step", ge=1)
    episode_length_s: float = param("episode time limit (s)", gt=0)
    action_offset: Literal["default", "reference"] = param(
        "PD target offset: the default pose (the paper's) or the target's joints")
    action_scale: float = param("PD target = offset + action_scale * action", gt=0)
    action_clip: float = param("actions clipped to +-this", gt=0)
    only_positive_rewards: bool = param("total reward clipped at 0 per step")
    observation: ObservationConfig = param("observation scales and noise")
    domain_rand: DomainRandConfig = param("domain randomisation")
    termination: TerminationConfig = param("early terminations")
    sampling: SamplingConfig = param("which references new episodes get")
    adaptive_tolerance: AdaptiveToleranceConfig = param("adaptive tracking tolerances")
    critic_target: bool = param("the decoded target state in the critic's observation")
    rewards: dict[str, RewardTermConfig] = param("reward terms by name", min_items=1)


@dataclass(frozen=True)
class PolicyConfig(Checked):
    """Actor and critic MLPs (paper appendix, policy architecture table)."""

    actor_hidden_dims: list[int] = param("actor hidden layer sizes", ge=1, min_items=1)
    critic_hidden_dims: list[int] = param("critic hidden layer sizes", ge=1, min_items=1)
    activation: Literal["elu", "relu", "tanh"] = param("hidden layer activation")
    init_noise_std: float = param("initial action noise std", gt=0)
    noise: Literal["learned", "fixed", "linear"] = param(
        "action std: learned from init_noise_std, fixed at it, or linear to final_noise_std")
    final_noise_std: float = param("the linear schedule's std from noise_iterations on", gt=0)
    noise_iterations: int = param("PPO iterations of the linear schedule's fall", ge=1)
    obs_normalization: bool = param("running mean/std observation normaliser")

    def noise_std(self, iteration: int) -> float | None:
        """The std the schedule sets at ``iteration``; None where PPO learns it."""
        if self.noise == "learned":
            return None
        if self.noise == "fixed":
            return self.init_noise_std
        x = min(iteration / self.noise_iterations, 1.0)
        return self.init_noise_std + x * (self.final_noise_std - self.init_noise_std)


@dataclass(frozen=True)
class PpoConfig(Checked):
    """PPO (paper appendix, policy training table; rsl-rl's names)."""

    learning_rate: float = param("Adam's initial learning rate", gt=0)
    schedule: Literal["adaptive", "kl_per_update", "fixed"] = param(
        "rate follows the KL at every minibatch (rsl-rl's), once per update, or fixed")
    desired_kl: float = param("target KL of the adaptive schedules", gt=0)
    min_learning_rate: float = param("lowest rate of the adaptive schedules", gt=0)
    max_learning_rate: float = param("highest rate of the adaptive schedules", gt=0)
    num_learning_epochs: int = param("passes over each rollout", ge=1)
    num_mini_batches: int = param("minibatches per pass", ge=1)
    gamma: float = param("discount", gt=0, le=1)
    lam: float = param("GAE lambda", ge=0, le=1)
    clip_param: float = param("PPO ratio clip", gt=0)
    entropy_coef: float = param("entropy bonus weight", ge=0)
    value_loss_coef: float = param("value loss weight", ge=0)
    max_grad_norm: float = param("gradient norm clip", gt=0)
    use_clipped_value_loss: bool = param("clip the value loss like the ratio")

    def _check(self) -> None:
        _require(self.min_learning_rate <= self.max_learning_rate, "min_learning_rate",
                 "must be <= 'max_learning_rate'")


@dataclass(frozen=True)
class PretrainConfig(Checked):
    """Section ``pretrain``: PPO on the tracking environment, one run per latent variant."""

    seed: int = param("seed of the policy and the environment")
    device: str = param("torch device (cpu, cuda)")
    nproc_per_node: int = param("training processes (torchrun, one per GPU), each with "
                                "num_envs / nproc_per_node robots", ge=1)
    iterations: int = param("PPO iterations", ge=1)
    num_steps_per_env: int = param("policy steps per robot per rollout", ge=1)
    checkpoint_interval: int = param("iterations between resumable checkpoints", ge=1)
    policy: PolicyConfig = param("actor and critic")
    ppo: PpoConfig = param("PPO")


@dataclass(frozen=True)
class FinetuneRunConfig(Checked):
    """One fine-tuning run: ``bmi`` (Algorithm 1) or its control (``control``: the same
    loop and PPO budget with the decoder never updated)."""

    update_decoder: bool = param("update the decoder (false: PPO alone, references fixed)")


@dataclass(frozen=True)
class FinetuneConfig(Checked):
    """Section ``finetune``: Algorithm 1 (BMI) from the SCAE policy and decoder."""

    seed: int = param("seed of the fine-tuning run")
    iterations: int = param("K, outer iterations", ge=1)
    ppo_iterations: int = param("M1, PPO iterations per outer iteration", ge=1)
    decoder_epochs: int = param("decoder passes over D per outer iteration", ge=1)
    decoder_minibatches: int = param("decoder minibatches per pass", ge=1)
    decoder_learning_rate: float = param("the decoder's Adam learning rate", gt=0)
    decoder_weight_decay: float = param("the decoder's Adam weight decay", ge=0)
    decoder_batch_norm: Literal["train", "frozen"] = param(
        "decoder batch norms in its update: batch statistics (train) or running ones (frozen)")
    decoder_state_weights: dict[str, float] = param(
        "state group -> its weight in the decoder's minimised loss (not named: 1)", ge=0)
    reset_learning_rate: bool = param(
        "PPO restarts at pretrain.ppo.learning_rate (false: goes on at the pretrained rate)")
    beta: float = param("weight of the decoder's latent-consistency term", ge=0)
    decoder_stop_loss: float = param(
        "the decoder freezes once its robot-state loss is below this (0 = never)", ge=0)
    drift_interval: int = param(
        "outer iterations between measurements of the decoded kick and jump", ge=1)
    drift_episodes: int = param("references per motion in those measurements", ge=1)
    runs: dict[str, FinetuneRunConfig] = param("fine-tuning runs by name (bmi, control)",
                                               min_items=1)

    def _check(self) -> None:
        for name in self.decoder_state_weights:
            _require(name in STATE_GROUP_NAMES, f"decoder_state_weights.{name}",
                     f"is no robot-state group; the groups: {', '.join(STATE_GROUP_NAMES)}")


@dataclass(frozen=True)
class EvaluateConfig(Checked):
    """Section ``evaluate``: episodes, the robustness variant, metric thresholds, outputs."""

    seed: int = param("seed of the evaluation episodes")
    episodes_per_motion: int = param("episodes per motion", ge=1)
    episode_length_s: float = param("episode length (s)", gt=0)
    added_base_mass: float = param("kg on the base in the robustness episodes")
    observation_noise: bool = param("add the observation noise in evaluation")
    kick_height: float = param("kicking foot's sole above this = kicking (m)", gt=0)
    jump_height: float = param("both soles above this = airborne (m)", gt=0)
    saturation: float = param("|torque| at this share of its limit = saturated", gt=0, le=1)
    video: bool = param("a GIF per motion per policy (needs EGL or OSMesa)")
    beside_motions: list[str] = param(
        "motions whose first episode is drawn beside its reference (GIF and PNG strip)")
    beside_seconds: float = param("the first seconds of those episodes drawn (s)", gt=0)


SECTIONS: dict[str, type] = {
    "fetch": FetchConfig,
    "fetch_mocap": FetchMocapConfig,
    "retarget": RetargetConfig,
    "prepare": PrepareConfig,
    "train_latent": TrainLatentConfig,
    "build_buffer": BuildBufferConfig,
    "env": EnvConfig,
    "pretrain": PretrainConfig,
    "finetune": FinetuneConfig,
    "evaluate": EvaluateConfig,
}
"""Every params section and its config class."""


def describe(cls: type | None = None, prefix: str = "") -> list[tuple[str, str, str]]:
    """Every params key under ``cls`` (all sections when None): ``(key path, bounds,
    description)``; a mapping's entries appear as ``<name>``."""
    if cls is None:
        return [row for name, c in SECTIONS.items() for row in describe(c, name)]
    hints, rows = typing.get_type_hints(cls), []
    for f in dataclasses.fields(cls):
        key, tp = _join(prefix, f.name), hints[f.name]
        bounds = " and ".join(x for x in (bounds_text(f.metadata), _items_text(f.metadata)) if x)
        if typing.get_origin(tp) is Literal:
            bounds = "one of " + ", ".join(typing.get_args(tp))
        rows.append((key, bounds, f.metadata["doc"]))
        inner = typing.get_args(tp)[-1] if typing.get_origin(tp) in (list, dict) else tp
        if dataclasses.is_dataclass(inner):
            sub = key + (".<name>" if typing.get_origin(tp) is dict
                         else "[]" if typing.get_origin(tp) is list else "")
            rows += describe(inner, sub)  # type: ignore[arg-type]
    return rows


def validate_params(data: dict[str, Any], source: str) -> dict[str, Any]:
    """Check a whole params mapping: known sections only, each complete and well-typed."""
    unknown = sorted(set(data) - set(SECTIONS))
    if unknown:
        raise BmiError(f"{source}: unknown params section '{unknown[0]}'")
    missing = sorted(set(SECTIONS) - set(data))
    if missing:
        raise BmiError(f"{source}: missing params section '{missing[0]}'")
    try:
        configs = {name: from_dict(cls, data[name], name) for name, cls in SECTIONS.items()}
        _check_across_sections(configs)
    except BmiError as exc:
        raise BmiError(f"{source}: {exc}") from None
    return configs


def _check_across_sections(configs: dict[str, Any]) -> None:
    """Keys of one section that another's values bound: ``build_buffer``'s figure motions,
    the sampler's motion weights and the evaluation's beside motions name trained motions;
    the observed reference frames lie in the latent model's window."""
    prepare, retarget = configs["prepare"], configs["retarget"]
    trained = [*prepare.motions, *(s.name for s in prepare.extra_sources if s.use == "train")]
    if prepare.retargeted == "train":
        fetched = retarget.clips if configs["fetch_mocap"].mocap != "none" else []
        trained += [retarget.motion_prefix + clip
                    for clip in [*fetched, *(c.name for c in retarget.extra_clips)]]
    for name in configs["build_buffer"].phase_figure_motions:
        if name not in trained:
            raise BmiError(f"params key 'build_buffer.phase_figure_motions' entry {name!r} is "
                           f"no trained motion; the trained motions: {', '.join(trained)}")
    named = {"env.sampling.motion_weights": configs["env"].sampling.motion_weights,
             "evaluate.beside_motions": configs["evaluate"].beside_motions}
    for key, names in named.items():
        for name in names:
            if name not in trained:
                raise BmiError(f"params key '{key}' entry {name!r} is no trained motion; the "
                               f"trained motions: {', '.join(trained)}")
    model, frames = configs["train_latent"].model, configs["env"].observation.reference_frames
    if frames and model.target_frame + max(frames) >= model.window:
        raise BmiError(f"params key 'env.observation.reference_frames' entry {max(frames)} "
                       f"lies past the window: the target frame is {model.target_frame} of "
                       f"{model.window} (train_latent.model)")
