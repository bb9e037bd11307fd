"""Does a decoded reference fly and turn as its motion does? Kinematic checks, nothing
simulated.

Each motion's references are the ones evaluation tracks (``pick_rows``, each from its
window's own encoded phase; ``decode_sequences``), rebuilt step by step as the
environment rebuilds them (``bmi.eval.stand_through.reference_heights``: base height in
contact or in ballistic flight, heading turned by the decoded angular velocity). Per
motion:

- ``flight_share``: the share of steps at which the reference's base is more than
  ``FLIGHT_LIFT`` above where its pose would stand on the floor (``grounded_heights``);
  the environment restarts a reference on the floor, so a restart at such a step starts
  on the ground, not in the air (for starts spread evenly over the phases, this is also
  the share of restarts that lose their flight);
- ``apex_m``: the median over the references of their highest lift;
- ``flight_acceleration``: the median, over the flight steps, of the decoded base's
  world vertical acceleration (the central difference of the decoded vertical velocity):
  a reference that flies as a body flies has -9.81 m/s^2 (the rebuilt base height is
  ballistic by construction; this asks whether the decoder's velocity is);
- ``yaw_rate``: the mean absolute decoded yaw rate (base-frame z, rad/s), and
  ``turn_rate``: the median over references of the heading turned over the episode, per
  second (rad/s); ``restart_yaw_rate``: the mean absolute yaw rate of the robot's start
  (the reset gives it the target's angular velocity: a start mid-spin spins).

``dataset_flight`` measures the dataset's trajectories the same way where it can: in
flight when both soles are above ``FLIGHT_LIFT``, the apex that lowest sole's highest
height, the vertical acceleration the second difference of the base height, the yaw rate
its stored base-frame one, the heading turned that of its base orientations.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
import torch

from bmi.data.prepared_dataset import PreparedDataset
from bmi.env.reset import reference_state
from bmi.errors import BmiError
from bmi.eval.dataset_metrics import dataset_qpos
from bmi.eval.stand_through import RESET_CLEARANCE, grounded_heights, reference_heights
from bmi.latent.buffer import LatentBuffer, pick_rows
from bmi.latent.checkpoint import LatentCheckpoint
from bmi.latent.model import LatentParams
from bmi.latent.sequence import decode_sequences
from bmi.motion import layout
from bmi.motion.metrics import foot_heights
from bmi.motion.rotations import heading, quat_from_gravity, quat_rotate, wrap_angle

FLIGHT_LIFT = 0.01
"""m: a reference base this far above its grounded height is in flight."""


def flight_figures(model: mujoco.MjModel, targets: torch.Tensor, dt: float) -> dict[str, Any]:
    """The checks of the module docstring on decoded ``targets (E, T, 27)``."""
    e, t, _ = targets.shape
    track = reference_heights(model, targets.float(), dt)
    lift = track.heights[..., 0] - grounded_heights(model, targets.float())[..., 0]
    flying = lift > FLIGHT_LIFT
    t64 = targets.double()
    quat = quat_from_gravity(t64[..., layout.GRAVITY].reshape(-1, 3))
    v_z = quat_rotate(quat, t64[..., layout.LIN_VEL].reshape(-1, 3))[:, 2].view(e, t)
    accel = (v_z[:, 2:] - v_z[:, :-2]) / (2 * dt)
    inner = flying[:, 1:-1]
    turned = wrap_angle(torch.diff(track.heading.double(), dim=1)).sum(dim=1)
    _, qvel = reference_state(model, t64[:, 0], RESET_CLEARANCE)
    return {"flight_share": float(flying.float().mean()),
            "apex_m": float(lift.amax(dim=1).median()),
            "flight_acceleration": float(accel[inner].median()) if inner.any() else None,
            "yaw_rate": float(t64[..., layout.ANG_VEL][..., 2].abs().mean()),
            "turn_rate": float(turned.abs().median()) / ((t - 1) * dt),
            "restart_yaw_rate": float(qvel[:, 5].abs().mean()),
            "references": e, "steps": t}


def dataset_flight(model: mujoco.MjModel, data: PreparedDataset, motion: str
                   ) -> dict[str, Any]:
    """The dataset's own figures for ``motion`` (see the module docstring)."""
    lifts, accels, turns, flying = [], [], [], []
    frames = data.frames
    rows = (frames["motion"] == motion).to_numpy()
    if not rows.any():
        raise BmiError(f"the prepared dataset holds no motion {motion}")
    soles = foot_heights(model, dataset_qpos(data))
    for traj in sorted(frames.loc[rows, "trajectory"].unique()):
        sel = rows & (frames["trajectory"] == traj).to_numpy()
        lift = soles[sel].min(axis=1)
        up = lift > FLIGHT_LIFT
        z = data.full[sel, 2]
        accel = (z[2:] - 2 * z[1:-1] + z[:-2]) / data.dt ** 2
        quat = torch.from_numpy(data.full[sel, 3:7]).double()  # w first, as dataset_qpos
        yaw = heading(quat)
        turns.append(abs(float(wrap_angle(torch.diff(yaw)).sum())) / ((sel.sum() - 1) * data.dt))
        lifts.append(float(lift.max()))
        accels.extend(accel[up[1:-1]].tolist())
        flying.append(up)
    return {"flight_share": float(np.concatenate(flying).mean()),
            "apex_m": float(np.median(lifts)),
            "flight_acceleration": float(np.median(accels)) if accels else None,
            "yaw_rate": float(np.abs(data.full[rows, 12]).mean()),
            "turn_rate": float(np.median(turns)), "restart_yaw_rate": None,
            "references": len(turns), "steps": int(rows.sum() // max(len(turns), 1))}


def reference_flight(model: mujoco.MjModel, checkpoint: LatentCheckpoint,
                     buffer: LatentBuffer, motions: list[str], episodes: int, steps: int,
                     dt: float, data: PreparedDataset | None = None
                     ) -> dict[str, dict[str, Any]]:
    """Per motion of ``motions`` (each in the buffer): ``decoded``, the
    ``flight_figures`` of its decoded references, and with ``data``, ``dataset``, the
    ``dataset_flight`` of its trajectories."""
    out = {}
    for motion in motions:
        rows = torch.tensor(pick_rows(buffer, motion, episodes))
        start = LatentParams(*(p[rows] for p in buffer.params))
        with torch.no_grad():
            targets = decode_sequences(checkpoint, start, steps, dt).float().cpu()
        out[motion] = {"decoded": flight_figures(model, targets, dt)}
        if data is not None:
            out[motion]["dataset"] = dataset_flight(model, data, motion)
    return out
