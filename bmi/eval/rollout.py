"""Evaluation rollouts: every motion's episodes at once, one environment per episode.

Episode e of motion m tracks the reference decoded from one of m's buffer windows
(``bmi.latent.buffer.pick_rows``: evenly spaced over that motion's windows), starting at
the window's own encoded phase, so the reference starts at the dataset frame of the
window's target frame and the robot can also be compared with the dataset frames that
follow (``dataset_targets``). The policy is deterministic (the actor's mean). An
episode ends at its first fall (or a diverged simulation) or at the time limit;
``TrackingEnv.step`` then restarts that environment on a new reference, but nothing after
the end is recorded. Tracking failures end no evaluation episode (the environment is
built with ``end_on_tracking=False``): each step records whether the tracking
terminations would have fired.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from bmi.data.prepared_dataset import PreparedDataset
from bmi.env.tracking_env import TrackingEnv
from bmi.eval.mcap_log import EpisodeArrays
from bmi.latent.buffer import LatentBuffer


@dataclass(frozen=True)
class Episode:
    """One evaluated episode: its arrays (the steps it was alive) and how it ended.

    ``tracking_failed``: ``(T,)`` bool, the steps at which a tracking termination fired.
    """

    motion: str
    row: int
    arrays: EpisodeArrays
    fell: bool
    tracking_failed: np.ndarray


def run_episodes(env: TrackingEnv, policy: torch.nn.Module, rows: list[int],
                 motions: list[str], added_mass: float) -> list[Episode]:
    """Roll out one episode per environment (``len(rows) == env.num_envs``)."""
    n, steps = env.num_envs, int(env.max_episode_length)
    buffer = env.references.buffer
    env.set_added_base_mass(torch.full((n,), float(added_mass), dtype=torch.float64))
    rows_t = torch.tensor(rows)
    env.restart(torch.arange(n), rows_t, buffer.params.phase[rows_t])
    obs = env.get_observations()
    record: dict[str, list[np.ndarray]] = {k: [] for k in (
        "qpos", "qvel", "torque", "state", "target", "action", "pd_target", "contacts",
        "latent", "reward", "terms", "tracking")}
    alive = np.ones(n, dtype=bool)
    length = np.full(n, steps)
    fell = np.zeros(n, dtype=bool)
    for t in range(steps):
        target = env.target.cpu().numpy().copy()
        with torch.inference_mode():
            action = policy(obs)
        obs, reward, dones, extras = env.step(action)
        phys, tracked = env.post_physics, env.tracked
        for name in ("qpos", "qvel", "torque", "contacts", "pd_target", "action"):
            record[name].append(getattr(phys, name).numpy())
        record["state"].append(tracked.state.cpu().numpy())
        record["target"].append(target)
        record["latent"].append(torch.stack([tracked.phase, tracked.frequency,
                                             tracked.amplitude, tracked.offset], 1).cpu().numpy())
        record["reward"].append(reward.cpu().numpy())
        record["terms"].append(env.last_terms.cpu().numpy())
        record["tracking"].append(env.tracking_failed.cpu().numpy().copy())
        ended = dones.cpu().numpy() & alive
        fell |= ended & ~extras["time_outs"].cpu().numpy()
        length[ended] = t + 1
        alive &= ~ended
        if not alive.any():
            break
    stacked = {k: np.stack(v, axis=1) for k, v in record.items()}  # (N, T, ...)
    names = tuple(term.name for term in env.terms)
    tracking = stacked.pop("tracking")
    return [Episode(motions[i], rows[i], EpisodeArrays(
        **{k: stacked[k][i, :length[i]] for k in stacked}, term_names=names, dt=env.dt),
        bool(fell[i]), tracking[i, :length[i]]) for i in range(n)]


def dataset_targets(data: PreparedDataset, buffer: LatentBuffer, row: int, target_frame: int,
                    steps: int) -> np.ndarray:
    """The dataset's latent states from window ``row``'s target frame on: ``(<= steps, 27)``.

    Step t of an episode is compared with frame ``start + target_frame + t`` of the
    window's trajectory (the frame whose reference the policy tracked), while that
    trajectory lasts.
    """
    start = int(buffer.start_frame[row])
    frames = data.frames
    first = start + target_frame
    same = ((frames["trajectory"].to_numpy() == frames["trajectory"].iloc[start])
            & (frames["motion_id"].to_numpy() == frames["motion_id"].iloc[start]))
    stop = first
    while stop < len(frames) and stop - first < steps and same[stop]:
        stop += 1
    return data.latent[first:stop]
