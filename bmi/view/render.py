"""Headless rendering of a pose sequence: an animated GIF and a PNG strip.

Run as ``python -m bmi.view.render POSES.npz OUT.gif`` with ``MUJOCO_GL`` set (``egl`` or
``osmesa``): MuJoCo picks its GL backend when it is first imported, so ``bmi view``
tries each backend in a fresh process. ``POSES.npz`` holds ``qpos (T, nq)`` and ``fps``.
A tracking camera follows the base.
"""

from __future__ import annotations

import sys
from pathlib import Path

import mujoco
import numpy as np
from PIL import Image

from bmi.io import atomic_path
from bmi.robot.constants import BASE_BODY
from bmi.robot.kinematics import load_model

STRIP_FRAMES = 8


def render(qpos: np.ndarray, fps: float, out: Path, width: int = 320, height: int = 240,
           every: int = 1) -> tuple[Path, Path]:
    """Render every ``every``-th pose; write ``out`` (GIF) and ``out`` with ``.png``."""
    model = load_model()
    data = mujoco.MjData(model)
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    camera.trackbodyid = model.body(BASE_BODY).id
    camera.distance, camera.elevation, camera.azimuth = 1.6, -10.0, 120.0
    renderer = mujoco.Renderer(model, height=height, width=width)
    try:
        frames = []
        for pose in qpos[::every]:
            data.qpos[:] = pose
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=camera)
            frames.append(renderer.render().copy())
    finally:
        renderer.close()
    images = [Image.fromarray(f) for f in frames]
    with atomic_path(out) as tmp:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                       duration=max(20, round(1000 * every / fps)), loop=0)
    picks = np.linspace(0, len(frames) - 1, min(STRIP_FRAMES, len(frames))).round().astype(int)
    strip = np.concatenate([frames[i] for i in picks], axis=1)
    png = out.with_suffix(".png")
    with atomic_path(png) as tmp:
        Image.fromarray(strip).save(tmp, format="PNG")
    return out, png


def main(argv: list[str]) -> None:
    poses, out = Path(argv[0]), Path(argv[1])
    every = int(argv[2]) if len(argv) > 2 else 1
    with np.load(poses) as npz:
        qpos, fps = npz["qpos"], float(npz["fps"])
    gif, png = render(qpos, fps, out, every=every)
    print(f"wrote {gif} and {png}")


if __name__ == "__main__":
    main(sys.argv[1:])
