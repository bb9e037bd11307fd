"""``bmi play``: an exported controller tracking one motion, with its survival and error.

Torch-free: numpy, MuJoCo and onnxruntime (``bmi.export.controller``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from bmi.export.controller import EpisodeResult, ExportedController


def summary(results: list[EpisodeResult], dt: float) -> dict[str, float]:
    """Survival rate, mean time alive (s), state MSE and joint RMSE (rad) against the
    targets, over the episodes."""
    return {"episodes": len(results),
            "survival_rate": float(np.mean([not r.fell for r in results])),
            "mean_time_alive_s": float(np.mean([len(r.state) * dt for r in results])),
            "state_mse": float(np.mean([r.state_mse for r in results])),
            "joint_rmse": float(np.mean([r.joint_rmse for r in results]))}


def play(folder: Path, motion: str, episodes: int, seconds: float | None) -> int:
    """Play ``episodes`` episodes of ``motion``; print one line each and the summary."""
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
    return 0
