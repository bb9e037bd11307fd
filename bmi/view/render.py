"""Headless rendering of a pose sequence: an animated GIF and a PNG strip.

Run as ``python -m bmi.view.render POSES.npz OUT.gif`` with ``MUJOCO_GL`` set (``egl`` or
``osmesa``): MuJoCo picks its GL backend when it is first imported, so ``bmi view``
tries each backend in a fresh process. ``POSES.npz`` holds ``qpos (T, nq)`` and ``fps``,
and optionally a skeleton drawn beside the robot: ``points (T, K, 3)`` (world, m) and
``bones (B, 2)`` (pairs of point indices). A tracking camera follows the base.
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


SKELETON_RGBA = np.array([0.9, 0.5, 0.1, 1.0], dtype=np.float32)


def add_skeleton(scene: mujoco.MjvScene, points: np.ndarray, bones: np.ndarray) -> None:
    """Append a stick figure to ``scene``: a sphere per point ``(K, 3)``, a capsule per bone
    (as many as the scene has room for)."""
    eye = np.eye(3).ravel()
    for p in points:
        if scene.ngeom >= scene.maxgeom:
            return
        mujoco.mjv_initGeom(scene.geoms[scene.ngeom], mujoco.mjtGeom.mjGEOM_SPHERE,
                            np.array([0.03, 0, 0]), p, eye, SKELETON_RGBA)
        scene.ngeom += 1
    for a, b in bones:
        if scene.ngeom >= scene.maxgeom:
            return
        g = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), eye,
                            SKELETON_RGBA)
        mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_CAPSULE, 0.015, points[a], points[b])
        scene.ngeom += 1


def render(qpos: np.ndarray, fps: float, out: Path, width: int = 320, height: int = 240,
           every: int = 1, points: np.ndarray | None = None,
           bones: np.ndarray | None = None) -> tuple[Path, Path]:
    """Render every ``every``-th pose (and skeleton frame, if given); write ``out`` (GIF)
    and ``out`` with ``.png``."""
    model = load_model()
    data = mujoco.MjData(model)
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    camera.trackbodyid = model.body(BASE_BODY).id
    camera.distance, camera.elevation, camera.azimuth = 1.6, -10.0, 120.0
    if points is not None:
        camera.distance, camera.azimuth = 3.0, 150.0  # the skeleton stands to the left (+y)
    renderer = mujoco.Renderer(model, height=height, width=width)
    try:
        frames = []
        for t in range(0, len(qpos), every):
            data.qpos[:] = qpos[t]
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=camera)
            if points is not None and bones is not None:
                add_skeleton(renderer.scene, points[t], bones)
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
        points = npz.get("points")
        bones = npz.get("bones")
    gif, png = render(qpos, fps, out, every=every, points=points, bones=bones)
    print(f"wrote {gif} and {png}")


if __name__ == "__main__":
    main(sys.argv[1:])
