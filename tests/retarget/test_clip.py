"""Clips: bad frames are rejected with the file and frame; loops are seamless."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from bmi.errors import BmiError
from bmi.retarget.character import load_character
from bmi.retarget.clip import cycle_move, load_clip, sample_clip

C, S = math.cos(math.pi / 8), math.sin(math.pi / 8)
IDENTITY = [1.0, 0.0, 0.0, 0.0]


def _frame(x: float, knee: float = -0.5, dt: float = 0.1) -> list[float]:
    return [dt, x, 1.0, 0.0, *IDENTITY, *IDENTITY, knee]


def _write(path: Path, frames: list, loop: str = "wrap") -> Path:
    path.write_text(json.dumps({"Loop": loop, "Frames": frames}))
    return path


@pytest.mark.parametrize(("edit", "message"), [
    (lambda f: f[1].__setitem__(3, "x"), r"frame 1 is not a list of numbers"),
    (lambda f: f[2].pop(), r"frame 2 has 12 numbers, expected 13 .*a joint is missing"),
    (lambda f: f[1].__setitem__(9, float("nan")), r"frame 1: non-finite value .* number 9"),
    (lambda f: f[2].__setitem__(slice(4, 8), [0.0, 0.0, 0.0, 0.0]),
     r"frame 2: root quaternion is zero"),
    (lambda f: f[0].__setitem__(slice(8, 12), [0.0, 0.0, 0.0, 0.0]),
     r"frame 0: hip quaternion is zero"),
    (lambda f: f[1].__setitem__(0, 0.0), r"frame 1: duration 0.0"),
])
def test_bad_frames_are_named(tmp_path: Path, two_joint_character: Path, edit: object,
                              message: str) -> None:
    ch = load_character(two_joint_character)
    frames = [_frame(0.0), _frame(0.1), _frame(0.2), _frame(0.3, dt=0.0)]
    edit(frames)  # type: ignore[operator]
    path = _write(tmp_path / "bad.txt", frames)
    with pytest.raises(BmiError, match=rf"bad.txt: {message}"):
        load_clip(path, ch)


def test_not_json_and_bad_loop(tmp_path: Path, two_joint_character: Path) -> None:
    ch = load_character(two_joint_character)
    (tmp_path / "a.txt").write_text("[1, 2")
    with pytest.raises(BmiError, match="a.txt: not a JSON clip file"):
        load_clip(tmp_path / "a.txt", ch)
    with pytest.raises(BmiError, match="Loop must be 'wrap' or 'none'"):
        load_clip(_write(tmp_path / "b.txt", [_frame(0), _frame(1)], loop="pingpong"), ch)


def test_wrap_loop_advances_by_the_cycle_move(tmp_path: Path,
                                              two_joint_character: Path) -> None:
    """A clip that walks 0.3 m along x in 0.3 s and ends in its first pose: sampled past
    its end, cycle k is cycle 0 moved 0.3 k m, and the knee angle repeats."""
    ch = load_character(two_joint_character)
    frames = [_frame(0.0, -0.5), _frame(0.1, -1.0), _frame(0.2, -0.7), _frame(0.3, -0.5, 0.0)]
    clip = load_clip(_write(tmp_path / "walk.txt", frames), ch)
    move = cycle_move(clip)
    assert move.yaw == pytest.approx(0.0) and move.xy == pytest.approx([0.3, 0.0])
    t = np.array([0.0, 0.05, 0.3, 0.35, 0.6, 0.65])
    s = sample_clip(clip, t, close_s=0.1)
    np.testing.assert_allclose(s.root_pos[:, 0], [0.0, 0.05, 0.3, 0.35, 0.6, 0.65],
                               atol=1e-12)
    knee = s.local[2].as_rotvec()[:, 1]  # about -y: angle = -rotvec_y
    np.testing.assert_allclose(-knee, [-0.5, -0.75, -0.5, -0.75, -0.5, -0.75], atol=1e-9)


def test_none_loop_closes_over_close_s(tmp_path: Path, two_joint_character: Path) -> None:
    """A clip that ends elsewhere (Loop none) returns to its first pose over close_s."""
    ch = load_character(two_joint_character)
    frames = [_frame(0.0, -0.5), _frame(0.1, -1.0), _frame(0.2, -1.5, 0.0)]
    clip = load_clip(_write(tmp_path / "kick.txt", frames, loop="none"), ch)
    s = sample_clip(clip, np.array([0.2, 0.3, 0.4, 0.45]), close_s=0.2)
    knee = -s.local[2].as_rotvec()[:, 1]
    # 0.2: the last frame; 0.3: halfway back; 0.4 = the cycle's end: frame 0 again, moved
    np.testing.assert_allclose(knee, [-1.5, -1.0, -0.5, -0.75], atol=1e-9)
    np.testing.assert_allclose(s.root_pos[:, 0], [0.2, 0.2, 0.2, 0.25], atol=1e-12)


def test_the_shared_clips_loop_without_jumps(shared_mocap: Path) -> None:
    """Every shared clip, sampled at 50 Hz over three cycles: no joint moves more than
    0.35 m between frames (12 m/s is more than any limb reaches), seams included."""
    from bmi.retarget.character import forward_kinematics
    from bmi.retarget.fetch import CHARACTER_FILE, CLIPS, clip_filename

    ch = load_character(shared_mocap / CHARACTER_FILE)
    for name in CLIPS:
        clip = load_clip(shared_mocap / clip_filename(name), ch)
        s = sample_clip(clip, np.arange(0.0, 3 * clip.times[-1] + 0.6, 0.02), 0.3)
        pos, _ = forward_kinematics(ch, s.root_pos, s.root_rot, s.local)
        step = np.linalg.norm(np.diff(pos, axis=0), axis=-1).max()
        assert step < 0.35, (name, step)


def test_a_turning_loop_composes_its_cycle_moves(tmp_path: Path,
                                                 two_joint_character: Path) -> None:
    """A clip that walks 1 m along x while turning left by 90 deg (y up: about +y), its
    last pose its first: the cycle move is a 90 deg turn then (1, 0). By hand, after two
    cycles the root is at (1, 1) (the move applied twice to the origin), heading 180 deg."""
    from bmi.retarget.clip import heading

    ch = load_character(two_joint_character)

    def frame(x: float, theta: float, dt: float) -> list[float]:
        return [dt, x, 1.0, 0.0, math.cos(theta / 2), 0.0, math.sin(theta / 2), 0.0,
                *IDENTITY, -0.5]

    frames = [frame(0.0, 0.0, 0.5), frame(0.5, math.pi / 4, 0.5), frame(1.0, math.pi / 2, 0.0)]
    clip = load_clip(_write(tmp_path / "turn.txt", frames), ch)
    move = cycle_move(clip)
    assert move.yaw == pytest.approx(math.pi / 2) and move.xy == pytest.approx([1.0, 0.0])
    s = sample_clip(clip, np.array([1.0, 2.0]), close_s=0.1)
    np.testing.assert_allclose(s.root_pos[:, :2], [[1.0, 0.0], [1.0, 1.0]], atol=1e-9)
    np.testing.assert_allclose(np.cos(heading(s.root_rot)), [0.0, -1.0], atol=1e-9)
