"""Reward terms (paper appendix, reward tables), each a small function of one step.

Every term maps a :class:`StepData` and its keyword parameters to ``(N,)`` values; a
configured :class:`RewardTerm` multiplies them by its weight, the environment then by
the policy step ``dt`` (legged_gym's convention, which FLD and BMI inherit: the tables'
weights are per second) and sums the terms.
``TERMS`` is the registry the ``env.rewards`` params section names terms from.

Tracking terms are ``exp(-|target - actual|^2 / tolerance)`` over one part of the 27-d
latent state (the paper's ``exp(-sigma |.|^2)`` with ``sigma = 1 / tolerance``: its sigma
multiplies, while legged_gym's and mjlab's divide, so the params name the divisor); the
target is the decoded reference state (see ``bmi.env.latent_references``). Their squared errors
are functions of their own (``TRACKING_ERRORS``), so that an adaptive tolerance
(``bmi.env.adaptive_tolerance``) can follow them.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import torch

from bmi.config import RewardTermConfig
from bmi.errors import BmiError
from bmi.motion import layout
from bmi.motion.rotations import wrap_angle


@dataclass(frozen=True)
class StepData:
    """What the reward terms see after one policy step. Shapes ``(N, ...)``.

    ``state`` and ``target`` are 27-d latent states (base-frame velocities, projected
    gravity, joint positions); velocities and torques are per joint, model order; body
    heights are those of ``bmi.robot.kinematics.TRACKED_BODIES`` (base, feet, hands), the
    robot's and its target's (``bmi.env.reference_bodies``); headings (rad) are the base's
    yaw since the episode's start, the robot's and its target's (the reference's turned
    by its own angular velocity, ``bmi.env.reference_bodies``).
    """

    state: torch.Tensor  # (N, 27)
    target: torch.Tensor  # (N, 27)
    action: torch.Tensor  # (N, 18)
    last_action: torch.Tensor  # (N, 18)
    joint_vel: torch.Tensor  # (N, 18)
    last_joint_vel: torch.Tensor  # (N, 18)
    torque: torch.Tensor  # (N, 18), applied during the last physics step
    body_heights: torch.Tensor  # (N, 5) m
    target_body_heights: torch.Tensor  # (N, 5) m
    heading: torch.Tensor  # (N,) rad
    target_heading: torch.Tensor  # (N,) rad
    dt: float  # policy step, s


def _sq(actual: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    return (target - actual).square().sum(-1)


def _joints(d: StepData, index: tuple[int, ...]) -> torch.Tensor:
    q, q_hat = d.state[:, layout.JOINT_POS], d.target[:, layout.JOINT_POS]
    idx = list(index)
    return _sq(q[:, idx], q_hat[:, idx])


# ---------------------------------------------------------------- tracking errors
def lin_vel_error(d: StepData) -> torch.Tensor:
    """``|v_hat - v|^2``, base linear velocity, base frame."""
    return _sq(d.state[:, layout.LIN_VEL], d.target[:, layout.LIN_VEL])


def ang_vel_error(d: StepData) -> torch.Tensor:
    """``|w_hat - w|^2``, base angular velocity, base frame."""
    return _sq(d.state[:, layout.ANG_VEL], d.target[:, layout.ANG_VEL])


XY, Z = slice(0, 2), slice(2, 3)
"""The horizontal and the vertical axes of a base-frame vector."""


def lin_vel_xy_error(d: StepData) -> torch.Tensor:
    """``|v_hat - v|^2`` over the base frame's x and y axes."""
    return _sq(d.state[:, layout.LIN_VEL][:, XY], d.target[:, layout.LIN_VEL][:, XY])


def lin_vel_z_error(d: StepData) -> torch.Tensor:
    """``(v_hat_z - v_z)^2``, the base frame's z axis (up, for an upright base)."""
    return _sq(d.state[:, layout.LIN_VEL][:, Z], d.target[:, layout.LIN_VEL][:, Z])


def ang_vel_xy_error(d: StepData) -> torch.Tensor:
    """``|w_hat - w|^2`` over the base frame's x and y axes (roll and pitch rates)."""
    return _sq(d.state[:, layout.ANG_VEL][:, XY], d.target[:, layout.ANG_VEL][:, XY])


def ang_vel_z_error(d: StepData) -> torch.Tensor:
    """``(w_hat_z - w_z)^2``, the base frame's z axis (the yaw rate, for an upright base)."""
    return _sq(d.state[:, layout.ANG_VEL][:, Z], d.target[:, layout.ANG_VEL][:, Z])


def gravity_error(d: StepData) -> torch.Tensor:
    """``|g_hat - g|^2``, projected gravity."""
    return _sq(d.state[:, layout.GRAVITY], d.target[:, layout.GRAVITY])


def joint_pos_leg_error(d: StepData) -> torch.Tensor:
    """``|q_hat - q|^2`` over the 10 leg joints."""
    return _joints(d, layout.LEG_INDEX)


def joint_pos_arm_error(d: StepData) -> torch.Tensor:
    """``|q_hat - q|^2`` over the 8 arm joints."""
    return _joints(d, layout.ARM_INDEX)


def joint_pos_leg_l_error(d: StepData) -> torch.Tensor:
    """``|q_hat - q|^2`` over the 5 left leg joints (FLD's split)."""
    return _joints(d, layout.LEG_L_INDEX)


def joint_pos_leg_r_error(d: StepData) -> torch.Tensor:
    """``|q_hat - q|^2`` over the 5 right leg joints."""
    return _joints(d, layout.LEG_R_INDEX)


def joint_pos_arm_l_error(d: StepData) -> torch.Tensor:
    """``|q_hat - q|^2`` over the 4 left arm joints."""
    return _joints(d, layout.ARM_L_INDEX)


def joint_pos_arm_r_error(d: StepData) -> torch.Tensor:
    """``|q_hat - q|^2`` over the 4 right arm joints."""
    return _joints(d, layout.ARM_R_INDEX)


FEET = slice(1, 3)
"""The feet's columns of ``StepData.body_heights`` (``TRACKED_BODIES``)."""


def body_height_error(d: StepData) -> torch.Tensor:
    """``mean_b (z_b - z_b ref)^2`` over the base, the feet and the hands, m^2."""
    return (d.body_heights - d.target_body_heights).square().mean(-1)


def foot_height_error(d: StepData) -> torch.Tensor:
    """``mean_b (z_b - z_b ref)^2`` over the two feet, m^2."""
    return (d.body_heights[:, FEET] - d.target_body_heights[:, FEET]).square().mean(-1)


def base_height_error(d: StepData) -> torch.Tensor:
    """``(z - z_ref)^2`` of the base, m^2: the reference's in contact or in flight."""
    return (d.body_heights[:, 0] - d.target_body_heights[:, 0]).square()


def heading_error(d: StepData) -> torch.Tensor:
    """``wrap(psi - psi_ref)^2``, the heading's error in rad^2 (at most pi^2)."""
    return wrap_angle(d.heading - d.target_heading).square()


TRACKING_ERRORS: dict[str, Callable[[StepData], torch.Tensor]] = {
    "track_lin_vel": lin_vel_error, "track_ang_vel": ang_vel_error,
    "track_lin_vel_xy": lin_vel_xy_error, "track_lin_vel_z": lin_vel_z_error,
    "track_ang_vel_xy": ang_vel_xy_error, "track_ang_vel_z": ang_vel_z_error,
    "track_gravity": gravity_error,
    "track_joint_pos_leg": joint_pos_leg_error, "track_joint_pos_arm": joint_pos_arm_error,
    "track_joint_pos_leg_l": joint_pos_leg_l_error,
    "track_joint_pos_leg_r": joint_pos_leg_r_error,
    "track_joint_pos_arm_l": joint_pos_arm_l_error,
    "track_joint_pos_arm_r": joint_pos_arm_r_error,
    "track_body_height": body_height_error, "track_foot_height": foot_height_error,
    "track_base_height": base_height_error, "track_heading": heading_error,
}
"""Tracking term name -> its squared error ``(N,)``; the term is ``exp(-error / tolerance)``."""


# ---------------------------------------------------------------- tracking (r^T)
TermFn = Callable[..., torch.Tensor]


def gaussian(error: torch.Tensor, tolerance: float) -> torch.Tensor:
    """``exp(-error / tolerance)`` for squared errors ``error``; computed as
    ``exp(-(1 / tolerance) error)``, the paper's form with its ``sigma = 1 / tolerance``."""
    return torch.exp(-(1.0 / tolerance) * error)


def _tracking_term(name: str, error: Callable[[StepData], torch.Tensor]) -> TermFn:
    """The tracking term ``name(d, tolerance) = exp(-error(d) / tolerance)``."""
    def term(d: StepData, tolerance: float) -> torch.Tensor:
        return gaussian(error(d), tolerance)

    term.__name__ = term.__qualname__ = name
    term.__doc__ = f"``exp(-{error.__name__}(d) / tolerance)``."
    return term


track_lin_vel = _tracking_term("track_lin_vel", lin_vel_error)
track_ang_vel = _tracking_term("track_ang_vel", ang_vel_error)
track_gravity = _tracking_term("track_gravity", gravity_error)
track_joint_pos_leg = _tracking_term("track_joint_pos_leg", joint_pos_leg_error)
track_joint_pos_arm = _tracking_term("track_joint_pos_arm", joint_pos_arm_error)
track_joint_pos_leg_l = _tracking_term("track_joint_pos_leg_l", joint_pos_leg_l_error)
track_joint_pos_leg_r = _tracking_term("track_joint_pos_leg_r", joint_pos_leg_r_error)
track_joint_pos_arm_l = _tracking_term("track_joint_pos_arm_l", joint_pos_arm_l_error)
track_joint_pos_arm_r = _tracking_term("track_joint_pos_arm_r", joint_pos_arm_r_error)
track_body_height = _tracking_term("track_body_height", body_height_error)
track_foot_height = _tracking_term("track_foot_height", foot_height_error)
track_lin_vel_xy = _tracking_term("track_lin_vel_xy", lin_vel_xy_error)
track_lin_vel_z = _tracking_term("track_lin_vel_z", lin_vel_z_error)
track_ang_vel_xy = _tracking_term("track_ang_vel_xy", ang_vel_xy_error)
track_ang_vel_z = _tracking_term("track_ang_vel_z", ang_vel_z_error)
track_base_height = _tracking_term("track_base_height", base_height_error)
track_heading = _tracking_term("track_heading", heading_error)


# ---------------------------------------------------------------- regularisation (r^R)
def action_rate(d: StepData) -> torch.Tensor:
    """``|a' - a|^2``."""
    return (d.last_action - d.action).square().sum(-1)


def joint_acc(d: StepData) -> torch.Tensor:
    """``|(qdot' - qdot) / dt|^2``, dt the policy step."""
    return ((d.last_joint_vel - d.joint_vel) / d.dt).square().sum(-1)


def torque(d: StepData) -> torch.Tensor:
    """``|T|^2``, the joint torques applied in the last physics step."""
    return d.torque.square().sum(-1)


TERMS: dict[str, TermFn] = {f.__name__: f for f in (
    track_lin_vel, track_ang_vel, track_gravity, track_joint_pos_leg, track_joint_pos_arm,
    track_joint_pos_leg_l, track_joint_pos_leg_r, track_joint_pos_arm_l, track_joint_pos_arm_r,
    track_body_height, track_foot_height, track_lin_vel_xy, track_lin_vel_z,
    track_ang_vel_xy, track_ang_vel_z, track_base_height, track_heading,
    action_rate, joint_acc, torque)}
"""Every reward term by its params name. The paper's layout tracks the joints in two
terms (legs, arms); FLD's and BMI's code in four (left/right leg, left/right arm). The
rest are not the paper's. The body-, foot- and base-height terms reward the heights the
tracking terminations test, the base's in contact or in flight (BeyondMimic's
body-position width, 0.3 m, is a tolerance of 0.09 m^2; ProtoMotions' root height
exp(-100 x) one of 0.01 m^2); the heading term the base's yaw (BeyondMimic's anchor
orientation width 0.4 rad: a tolerance of 0.16 rad^2); the ``_xy`` / ``_z`` velocity terms
split a velocity term's axes, each with its own tolerance (BeyondMimic's angular-velocity
width 3.14 rad/s: a tolerance of 9.86)."""


@dataclass(frozen=True)
class RewardTerm:
    """A configured term: ``weight * fn(step, **params)``."""

    name: str
    fn: TermFn
    weight: float
    params: Mapping[str, float]

    @property
    def tracking(self) -> bool:
        """Whether this is a tracking term ``exp(-error / tolerance)``."""
        return self.name in TRACKING_ERRORS

    def error(self, d: StepData) -> torch.Tensor:
        """A tracking term's squared error ``(N,)``."""
        return TRACKING_ERRORS[self.name](d)

    def evaluate(self, d: StepData, tolerance: float | None = None
                 ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """``(weight * term (N,), squared error (N,))``; the error is None for a term that
        tracks nothing. ``tolerance``: a tracking term's current one (an adaptive
        tolerance's), default its params'."""
        if not self.tracking:
            return self.weight * self.fn(d, **self.params), None
        error = self.error(d)
        tol = self.params["tolerance"] if tolerance is None else tolerance
        return self.weight * gaussian(error, tol), error

    def __call__(self, d: StepData) -> torch.Tensor:
        return self.evaluate(d)[0]


def build_terms(config: Mapping[str, RewardTermConfig]) -> list[RewardTerm]:
    """The configured terms, in params order; unknown names or parameters are errors."""
    terms = []
    for name, cfg in config.items():
        if name not in TERMS:
            raise BmiError(f"unknown reward term '{name}' in params key 'env.rewards' "
                           f"(known: {', '.join(TERMS)})")
        fn = TERMS[name]
        expected = list(inspect.signature(fn).parameters)[1:]
        if sorted(cfg.params) != sorted(expected):
            raise BmiError(f"params key 'env.rewards.{name}.params' must have exactly "
                           f"{expected or 'no keys'}, got {sorted(cfg.params) or 'none'}")
        if "tolerance" in cfg.params and not cfg.params["tolerance"] > 0:
            raise BmiError(f"params key 'env.rewards.{name}.params.tolerance' must be > 0, "
                           f"got {cfg.params['tolerance']}")
        terms.append(RewardTerm(name, fn, cfg.weight, dict(cfg.params)))
    return terms
