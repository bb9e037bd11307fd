"""Show a pose sequence: MuJoCo's viewer with a display, files without one.

Headless, each GL backend (``MUJOCO_GL`` if set, else ``egl`` then ``osmesa``) is tried in
a fresh process (``bmi.view.render``); when none loads, the replay is skipped with one
message saying what to install (Debian: ``libegl1 libegl-mesa0`` or ``libosmesa6``).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

BACKENDS = ("egl", "osmesa")


def has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def interactive(qpos: np.ndarray, fps: float,
                skeleton: tuple[np.ndarray, np.ndarray] | None = None) -> None:
    """Loop the poses (and ``skeleton``, see :func:`headless`) in MuJoCo's passive viewer
    at real time until it is closed."""
    import mujoco
    import mujoco.viewer

    from bmi.robot.kinematics import load_model
    from bmi.view.render import add_skeleton

    model = load_model()
    data = mujoco.MjData(model)
    with mujoco.viewer.launch_passive(model, data) as viewer:
        while viewer.is_running():
            for t, pose in enumerate(qpos):
                if not viewer.is_running():
                    break
                data.qpos[:] = pose
                mujoco.mj_forward(model, data)
                if skeleton is not None:
                    viewer.user_scn.ngeom = 0
                    add_skeleton(viewer.user_scn, skeleton[0][t], skeleton[1])
                viewer.sync()
                time.sleep(1.0 / fps)


def headless(qpos: np.ndarray, fps: float, out: Path, every: int = 1,
             skeleton: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[bool, str]:
    """Render to ``out`` (GIF) and its PNG strip; ``skeleton``: ``(points (T, K, 3),
    bones (B, 2))`` drawn beside the robot. Returns (written, message)."""
    chosen = os.environ.get("MUJOCO_GL")
    backends = (chosen,) if chosen else BACKENDS
    failures = []
    with tempfile.TemporaryDirectory() as tmp:
        poses = Path(tmp) / "poses.npz"
        extra = {} if skeleton is None else {"points": skeleton[0], "bones": skeleton[1]}
        np.savez(poses, qpos=qpos, fps=fps, **extra)
        for backend in backends:
            proc = subprocess.run(
                [sys.executable, "-m", "bmi.view.render", str(poses), str(out), str(every)],
                env=os.environ | {"MUJOCO_GL": backend, "PYOPENGL_PLATFORM": backend},
                capture_output=True, text=True, check=False)
            if proc.returncode == 0:
                return True, proc.stdout.strip()
            lines = (proc.stderr.strip() or proc.stdout.strip() or "failed").splitlines()
            failures.append(f"{backend}: {lines[-1]}")
    return False, ("skipped: no OpenGL backend could be loaded for headless rendering ("
                   + "; ".join(failures) + "). Install Debian's libegl1 libegl-mesa0 "
                   "(MUJOCO_GL=egl) or libosmesa6 (MUJOCO_GL=osmesa).")
