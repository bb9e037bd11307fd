"""DeepMimic clips: reading and checking one, and sampling it as a loop at any rate.

A clip file is JSON ``{"Loop": "wrap" | "none", "Frames": [[...], ...]}``; each frame is
its duration (s), the root position (3) and quaternion (w, x, y, z), then every joint's
numbers in the character's order (a quaternion w, x, y, z per spherical joint, an angle
in rad per revolute one). The character is y up; :func:`load_clip` converts to z up.

Looping (:func:`sample_clip`): every clip is played as a loop whose root advances each
cycle by the planar move ``delta`` (heading about z and ground-plane offset) from the
first frame to the last, and each cycle ends exactly in the first pose moved by
``delta``, so the seams are continuous. A ``wrap`` clip's last frame is meant to be that
pose, but is not quite (the spinkick's and the cartwheel's differ by up to 0.3 m at a
wrist): the difference is blended in over the cycle's last ``close_s`` seconds. A
``none`` clip (the kick) does not return to its start: it is closed by interpolating
from its last frame to its first pose (moved) over ``close_s`` more seconds.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from bmi.errors import BmiError
from bmi.retarget.character import (
    DOFS,
    REVOLUTE_AXIS,
    Y_UP_TO_Z_UP,
    Character,
    convert_rotation,
)

MIN_QUAT_NORM = 1e-6


@dataclass(frozen=True)
class Clip:
    """One clip in our frame (z up). ``times (N,)`` from 0, s; ``root_pos (N, 3)``;
    ``root_rot``, N rotations; ``local[j]``: joint j's N rotations relative to its parent
    (None for the root and fixed joints)."""

    name: str
    loop: str
    times: np.ndarray
    root_pos: np.ndarray
    root_rot: Rotation
    local: list[Rotation | None]


def _layout(character: Character) -> str:
    parts = ["duration 1", "root position 3", "root quaternion 4"]
    parts += [f"{n} {DOFS[t]}" for n, t in zip(character.names[1:], character.types[1:],
                                                strict=True) if DOFS[t]]
    return ", ".join(parts)


def _quat(values: np.ndarray, path: Path, frame: int, what: str) -> np.ndarray:
    norm = float(np.linalg.norm(values))
    if norm < MIN_QUAT_NORM:
        raise BmiError(f"{path}: frame {frame}: {what} quaternion is zero ({values.tolist()})")
    return values / norm


def parse_clip(doc: object, path: Path, character: Character) -> Clip:
    """Check a loaded clip document and convert it (raises ``BmiError`` naming the file and
    the first bad frame)."""
    if not isinstance(doc, dict) or "Frames" not in doc:
        raise BmiError(f"{path}: not a DeepMimic clip (needs a 'Frames' list)")
    loop = doc.get("Loop", "wrap")
    if loop not in ("wrap", "none"):
        raise BmiError(f"{path}: Loop must be 'wrap' or 'none', found {loop!r}")
    frames = doc["Frames"]
    if not isinstance(frames, list) or len(frames) < 2:
        raise BmiError(f"{path}: needs at least 2 frames")
    size = character.frame_size
    rows = []
    for k, f in enumerate(frames):
        if not isinstance(f, list) or not all(isinstance(v, int | float) and
                                              not isinstance(v, bool) for v in f):
            raise BmiError(f"{path}: frame {k} is not a list of numbers")
        if len(f) != size:
            raise BmiError(f"{path}: frame {k} has {len(f)} numbers, expected {size} "
                           f"({_layout(character)}); a joint is missing or extra")
        row = np.asarray(f, dtype=np.float64)
        bad = np.flatnonzero(~np.isfinite(row))
        if len(bad):
            raise BmiError(f"{path}: frame {k}: non-finite value (NaN or inf) at number "
                           f"{int(bad[0])}")
        if row[0] < 0:
            raise BmiError(f"{path}: frame {k}: negative duration {row[0]}")
        rows.append(row)
    data = np.stack(rows)
    durations = data[:-1, 0]
    if durations.min() <= 0:
        k = int(np.argmin(durations))
        raise BmiError(f"{path}: frame {k}: duration {durations[k]} (every frame but the last "
                       "needs one > 0)")
    times = np.concatenate([[0.0], np.cumsum(durations)])
    root_q = np.stack([_quat(r[4:8], path, k, "root") for k, r in enumerate(data)])
    local: list[Rotation | None] = [None]
    col = 8
    for name, kind in zip(character.names[1:], character.types[1:], strict=True):
        if kind == "spherical":
            q = np.stack([_quat(r[col:col + 4], path, k, name) for k, r in enumerate(data)])
            local.append(convert_rotation(Rotation.from_quat(q, scalar_first=True)))
        elif kind == "revolute":
            local.append(Rotation.from_rotvec(data[:, col:col + 1] * REVOLUTE_AXIS))
        else:
            local.append(None)
        col += DOFS[kind]
    return Clip(path.stem.removeprefix("humanoid3d_"), loop, times,
                data[:, 1:4] @ Y_UP_TO_Z_UP.T,
                convert_rotation(Rotation.from_quat(root_q, scalar_first=True)), local)


def load_clip(path: str | Path, character: Character) -> Clip:
    """Read and check one clip file (see :func:`parse_clip`)."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
    except FileNotFoundError:
        raise BmiError(f"{path}: clip file not found") from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise BmiError(f"{path}: not a JSON clip file ({exc})") from None
    return parse_clip(doc, path, character)


def heading(rot: Rotation) -> np.ndarray:
    """Yaw about z of each rotation's forward (x) axis, rad. ``(N,)``."""
    fwd = rot.apply(np.array([1.0, 0.0, 0.0]))
    return np.arctan2(fwd[..., 1], fwd[..., 0])


@dataclass(frozen=True)
class PlanarMove:
    """A turn by ``yaw`` about z then a ground-plane shift ``xy``."""

    yaw: float
    xy: np.ndarray

    def power(self, k: int) -> PlanarMove:
        """This move applied ``k`` times."""
        yaw, xy = 0.0, np.zeros(2)
        for _ in range(k):
            c, s = math.cos(self.yaw), math.sin(self.yaw)
            xy = np.array([c * xy[0] - s * xy[1], s * xy[0] + c * xy[1]]) + self.xy
            yaw += self.yaw
        return PlanarMove(yaw, xy)

    def apply(self, pos: np.ndarray, rot: Rotation) -> tuple[np.ndarray, Rotation]:
        turn = Rotation.from_rotvec(np.array([0.0, 0.0, self.yaw]))
        out = turn.apply(pos)
        out[..., :2] += self.xy
        return out, turn * rot


def cycle_move(clip: Clip) -> PlanarMove:
    """The planar move taking the first frame's root to the last one's."""
    yaw0, yaw1 = heading(clip.root_rot[[0, -1]])
    yaw = float(yaw1 - yaw0)
    c, s = math.cos(yaw), math.sin(yaw)
    p0 = clip.root_pos[0, :2]
    return PlanarMove(yaw, clip.root_pos[-1, :2] - np.array([c * p0[0] - s * p0[1],
                                                             s * p0[0] + c * p0[1]]))


@dataclass(frozen=True)
class Sampled:
    """A clip sampled at times ``t (T,)``: root ``pos (T, 3)`` and ``rot``; ``local``."""

    t: np.ndarray
    root_pos: np.ndarray
    root_rot: Rotation
    local: list[Rotation | None]


def cycle_keys(clip: Clip, close_s: float) -> tuple[np.ndarray, list[int], float]:
    """Key times of one loop cycle, which frame each key shows, and the cycle length.

    A ``none`` clip gets one more key, frame 0 (moved by the cycle's planar move)."""
    if clip.loop == "wrap":
        return clip.times.copy(), list(range(len(clip.times))), float(clip.times[-1])
    times = np.concatenate([clip.times, [clip.times[-1] + close_s]])
    return times, [*range(len(clip.times)), 0], float(times[-1])


def _turn(rot: Rotation, delta: Rotation, w: np.ndarray) -> Rotation:
    """``rot * delta ** w`` per sample (``w`` in [0, 1])."""
    return rot * Rotation.from_rotvec(w[:, None] * delta.as_rotvec()[None, :])


def sample_clip(clip: Clip, t: np.ndarray, close_s: float) -> Sampled:
    """The looped clip at times ``t`` (s, any, >= 0): interpolated keys (positions linearly,
    rotations by slerp), each cycle's root moved by the cycle's planar move."""
    times, frames, period = cycle_keys(clip, close_s)
    move = cycle_move(clip)
    end_pos, end_rot = move.apply(clip.root_pos[[0]], clip.root_rot[[0]])
    if clip.loop == "wrap":
        key_pos, key_rot = clip.root_pos, clip.root_rot
    else:
        key_pos = np.concatenate([clip.root_pos, end_pos])
        key_rot = Rotation.concatenate([clip.root_rot, end_rot])
    cycle = np.floor(t / period).astype(int)
    tau = np.clip(t - cycle * period, 0.0, period)
    i = np.clip(np.searchsorted(times, tau, side="right") - 1, 0, len(times) - 2)
    w = ((tau - times[i]) / (times[i + 1] - times[i]))[:, None]
    pos = (1 - w) * key_pos[i] + w * key_pos[i + 1]
    rot = Slerp(times, key_rot)(tau)
    local = [None if r is None else Slerp(times, r[frames])(tau) for r in clip.local]
    if clip.loop == "wrap":  # blend the last frame's mismatch in over the last close_s
        ramp = np.clip((tau - (period - close_s)) / close_s, 0.0, 1.0)
        pos = pos + ramp[:, None] * (end_pos[0] - clip.root_pos[-1])
        rot = _turn(rot, clip.root_rot[-1].inv() * end_rot[0], ramp)
        local = [None if r is None else _turn(r, src[-1].inv() * src[0], ramp)
                 for r, src in zip(local, clip.local, strict=True)]
    out_pos = pos.copy()
    quats = rot.as_quat()
    for k in np.unique(cycle):
        sel = cycle == k
        p, r = move.power(int(k)).apply(pos[sel], Rotation.from_quat(quats[sel]))
        out_pos[sel] = p
        quats[sel] = r.as_quat()
    out_rot = Rotation.from_quat(quats)
    return Sampled(t, out_pos, out_rot, local)
