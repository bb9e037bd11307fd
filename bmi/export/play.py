"""``bmi play``: an exported controller tracking one motion, with its survival and error.

Torch-free: numpy, MuJoCo and onnxruntime (``bmi.export.controller``), and the
evaluation's MCAP writer (``bmi.eval.mcap_log``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bmi.eval.mcap_log import EpisodeArrays, write_episode
from bmi.export.controller import EpisodeResult, ExportedController


def summary(results: list[EpisodeResult], dt: float) -> dict[str, float]:
    """Survival rate, mean time alive (s), state MSE and joint RMSE (rad) against the
    targets, over the episodes."""
    return {"episodes": len(results),
            "survival_rate": float(np.mean([not r.fell for r in results])),
            "mean_time_alive_s": float(np.mean([len(r.state) * dt for r in results])),
            "state_mse": float(np.mean([r.state_mse for r in results])),
            "joint_rmse": float(np.mean([r.joint_rmse for r in results]))}


def episode_arrays(r: EpisodeResult, dt: float) -> EpisodeArrays:
    """A played episode as the evaluation's MCAP writer takes it (no reward terms)."""
    return EpisodeArrays(r.qpos, r.qvel, r.torque, r.state, r.target, r.action, r.pd_target,
                         r.contacts, r.latent, np.zeros(len(r.qpos)),
                         np.zeros((len(r.qpos), 0)), (), dt)


def play(folder: Path, motion: str, episodes: int, seconds: float | None,
         mcap: Path | None = None) -> int:
    """Play ``episodes`` episodes of ``motion``; print one line each and the summary;
    write the first episode to ``mcap`` (Foxglove MCAP, the evaluation's topics but
    ``/reward``)."""
    controller = ExportedController(folder)
    try:
        results = []
        for row in controller.rows(motion, episodes):
            r = controller.run_episode(row, seconds)
            results.append(r)
            print(f"{motion} row {row}: {'fell' if r.fell else 'stood'} after "
                  f"{len(r.state) * controller.dt:.2f} s, state MSE {r.state_mse:.4f}, "
                  f"joint RMSE {r.joint_rmse:.4f} rad")
    finally:
        controller.close()
    s = summary(results, controller.dt)
    print(f"{motion}: survival {s['survival_rate']:.2f} over {s['episodes']} episodes, "
          f"mean time alive {s['mean_time_alive_s']:.2f} s, state MSE {s['state_mse']:.4f}, "
          f"joint RMSE {s['joint_rmse']:.4f} rad")
    if mcap is not None:
        write_episode(mcap, controller.model, episode_arrays(results[0], controller.dt),
                      {"source": "bmi play", "export": str(folder), "motion": motion,
                       "row": str(results[0].row)})
        print(f"{mcap}: the episode of row {results[0].row}")
    return 0
