"""Contact clean-up on a synthetic gait: stance found, standing feet held flat and still."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from bmi.retarget.contacts import (
    flat_sole_clearance,
    floor_offsets,
    foot_heading,
    lock_feet,
    runs,
    stance_mask,
)
from bmi.retarget.scaling import Targets

DT = 0.02
SOLE_CENTRE = np.array([0.03, 0.0, -0.03])  # the robot's foot box, foot frame
SOLE_HALF = np.array([0.1, 0.02, 0.01])


def _gait(n: int = 100) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Left foot: stance on frames 0-39 and 60-99, a swing between at 2 m/s, 10 cm up.
    During stance it skates 1 mm per frame and sinks to -1 cm (what MoCap does); the
    right foot swings all the time (always up). Returns sole heights (T, 2), sole xy
    (T, 2, 2) and the ankle targets of the left foot (T, 3)."""
    t = np.arange(n)
    swing = (t >= 40) & (t < 60)
    x = np.where(t < 40, 0.001 * t, 0.0)
    x = np.where(swing, 0.04 + 0.04 * (t - 40), x)
    x = np.where(t >= 60, 0.84 + 0.001 * (t - 60), x)
    z = np.where(swing, 0.1 * np.sin(np.pi * (t - 40) / 20), -0.01)
    heights = np.stack([z, np.full(n, 0.2)], axis=1)
    xy = np.stack([np.stack([x, np.zeros(n)], 1), np.stack([2 * DT * t, np.ones(n)], 1)], 1)
    ankle = np.stack([x, np.zeros(n), z + 0.03], axis=1)
    return heights, xy, ankle


def test_stance_is_found_and_short_runs_dropped() -> None:
    heights, xy, _ = _gait()
    stance = stance_mask(heights, xy, DT, height=0.03, speed=1.0, min_frames=3, release=1.0)
    assert not stance[:, 1].any()  # the right foot is always up
    left = stance[:, 0]
    # frames 0-39 and 60-99 (the swing's first and last frames are slow and low: 39/40
    # and 59/60 are the speed's central differences of a 4 cm step, 1 m/s: not stance)
    assert left[:39].all() and left[61:].all() and not left[41:59].any()
    heights = np.full((20, 2), 0.2)
    heights[5:7, 0] = 0.0  # two low, still frames: shorter than min_frames
    assert not stance_mask(heights, np.zeros((20, 2, 2)), DT, 0.03, 1.0, 3, 1.0).any()
    assert stance_mask(heights, np.zeros((20, 2, 2)), DT, 0.03, 1.0, 2, 1.0)[5:7, 0].all()


def test_standing_feet_are_held_flat_still_and_on_the_floor() -> None:
    heights, xy, ankle = _gait()
    stance = stance_mask(heights, xy, DT, 0.03, 1.0, 3, 1.0)
    n = len(ankle)
    tilted = Rotation.from_rotvec(np.tile([0.1, 0.2, 0.3], (n, 1)))
    targets = Targets(np.zeros((n, 3)), Rotation.identity(n),
                      {"ankle": {"left": ankle, "right": ankle + np.array([0, 0.2, 0.3])}},
                      {"left": tilted, "right": tilted})
    out = lock_feet(targets, stance, SOLE_CENTRE, SOLE_HALF, blend_frames=2)
    held = out.points["ankle"]["left"][stance[:, 0]]
    runs = [np.flatnonzero(stance[:, 0] & (np.arange(n) < 50)),
            np.flatnonzero(stance[:, 0] & (np.arange(n) > 50))]
    for run in runs:
        pts = out.points["ankle"]["left"][run]
        np.testing.assert_allclose(pts, pts[:1].repeat(len(run), 0), atol=1e-12)  # still
        np.testing.assert_allclose(pts[0, :2], [ankle[run, 0].mean(), 0.0], atol=1e-12)
    # flat: the sole's lowest corner exactly on the floor, the heading kept (that of the
    # tilted foot's lateral axis on the ground plane, turned back by 90 degrees)
    np.testing.assert_allclose(held[:, 2], 0.04, atol=1e-12)
    lateral = tilted[0].apply([0.0, 1.0, 0.0])
    rot = out.foot_rot["left"][stance[:, 0]]
    yaw = np.arctan2(lateral[1], lateral[0]) - np.pi / 2
    np.testing.assert_allclose(rot.as_rotvec(), np.tile([0, 0, yaw], (len(held), 1)), atol=1e-9)
    # blended back over 2 frames, and swing targets are lifted out of the floor
    assert not np.allclose(out.points["ankle"]["left"][45], held[0])
    corner = out.points["ankle"]["left"][:, 2] - flat_sole_clearance(
        out.foot_rot["left"], SOLE_CENTRE, SOLE_HALF)
    assert corner.min() >= -1e-12
    # the input was not changed
    np.testing.assert_array_equal(targets.points["ankle"]["left"], ankle)


def test_floor_offsets_by_hand() -> None:
    """Frames 0 and 3 stand (soles at +2 cm and -1 cm): offsets -2 cm and +1 cm, linear
    between; frame 4 has no standing foot but a sole 3 cm under the floor: raised 3 cm."""
    soles = np.array([[0.02, 0.3], [0.2, 0.2], [0.2, 0.2], [-0.01, 0.2], [-0.03, 0.1]])
    stance = np.array([[True, False], [False, False], [False, False], [True, False],
                       [False, False]])
    np.testing.assert_allclose(floor_offsets(soles, stance),
                               [-0.02, -0.01, 0.0, 0.01, 0.03], atol=1e-12)


def _flat_targets(ankle: np.ndarray, rot: Rotation) -> Targets:
    n = len(ankle)
    return Targets(np.zeros((n, 3)), Rotation.identity(n),
                   {"ankle": {"left": ankle, "right": ankle + np.array([0.0, 0.2, 0.5])}},
                   {"left": rot, "right": rot})


def test_a_slow_shuffle_holds_each_stance_still_up_to_its_last_frame() -> None:
    """A shuffling foot never leaves the floor: 5 cm steps over 2 frames, 1 frame fast
    enough to break stance. Every stance frame of a run stays at that run's point: the
    next run's blend does not pull the previous run's last frame towards it."""
    x = np.concatenate([np.zeros(12), [0.025], np.full(12, 0.05), [0.075], np.full(12, 0.1)])
    n = len(x)
    heights = np.stack([np.full(n, -0.005), np.full(n, 0.3)], axis=1)  # right foot up
    xy = np.zeros((n, 2, 2))
    xy[:, 0, 0] = x
    stance = stance_mask(heights, xy, DT, 0.03, 1.0, 3, 1.0)
    # by hand: the central differences are 0.625 m/s beside each step's middle frame and
    # 1.25 m/s at it (frames 12 and 25): runs [0, 12), [13, 25), [26, 38)
    assert runs(stance[:, 0]) == [(0, 12), (13, 25), (26, 38)]
    ankle = np.stack([x, np.zeros(n), np.full(n, 0.03)], axis=1)
    out = lock_feet(_flat_targets(ankle, Rotation.identity(n)), stance, SOLE_CENTRE,
                    SOLE_HALF, blend_frames=2)
    held = out.points["ankle"]["left"]
    for a, b in runs(stance[:, 0]):
        np.testing.assert_allclose(held[a:b], held[a:a + 1].repeat(b - a, 0), atol=1e-12)
        np.testing.assert_allclose(held[a, 0], x[a:b].mean(), atol=1e-12)
    slide = np.linalg.norm(np.diff(held[:, :2], axis=0), axis=1)[stance[1:, 0] & stance[:-1, 0]]
    assert slide.max() < 1e-12


def test_a_foot_pivoting_in_place_turns_about_its_still_sole() -> None:
    """Turning in place: the human foot turns 90 degrees about its sole's centre over 30
    standing frames. The robot's held foot turns with it, flat, its sole's centre still."""
    n = 30
    yaw = np.linspace(0.0, np.pi / 2, n)
    rot = Rotation.from_euler("ZY", np.stack([yaw, np.full(n, 0.2)], 1))  # toes a bit down
    flat = Rotation.from_rotvec(np.stack([np.zeros(n), np.zeros(n), yaw], 1))
    centre = np.array([0.4, -0.1])
    ankle = np.column_stack([centre - flat.apply(SOLE_CENTRE)[:, :2], np.full(n, 0.04)])
    stance = np.zeros((n, 2), bool)
    stance[:, 0] = True
    out = lock_feet(_flat_targets(ankle, rot), stance, SOLE_CENTRE, SOLE_HALF, blend_frames=2)
    feet = out.foot_rot["left"]
    np.testing.assert_allclose(feet.as_rotvec()[:, 2], yaw, atol=1e-9)  # turns with it ...
    np.testing.assert_allclose(feet.as_rotvec()[:, :2], 0.0, atol=1e-9)  # ... flat
    sole = out.points["ankle"]["left"][:, :2] + feet.apply(SOLE_CENTRE)[:, :2]
    np.testing.assert_allclose(sole, centre[None].repeat(n, 0), atol=1e-12)  # still


def test_foot_heading_holds_while_the_toes_point_down() -> None:
    pitched = Rotation.from_euler("ZY", [[0.7, 1.5707], [0.7, 0.3], [-2.0, -1.2]])
    np.testing.assert_allclose(foot_heading(pitched), [0.7, 0.7, -2.0], atol=1e-6)


def test_stance_hysteresis_keeps_a_foot_near_the_threshold_standing() -> None:
    """Speeds 0.5, then alternating 1.2 / 0.9 m/s (around the 1 m/s threshold), then 2."""
    v = np.array([0.5] * 5 + [1.2, 0.9] * 4 + [2.0] * 5)
    xy = np.zeros((len(v), 2, 2))
    xy[:, 0, 0] = np.concatenate([[0.0], np.cumsum(v[:-1] * DT)])
    heights = np.stack([np.zeros(len(v)), np.full(len(v), 0.3)], axis=1)
    speed = np.linalg.norm(np.gradient(xy[:, 0], DT, axis=0), axis=1)
    plain = stance_mask(heights, xy, DT, 0.03, 1.0, 1, 1.0)[:, 0]
    np.testing.assert_array_equal(plain, speed < 1.0)
    sticky = stance_mask(heights, xy, DT, 0.03, 1.0, 1, 1.5)[:, 0]
    first = int(np.argmax(speed > 1.5))
    assert sticky[:first].all() and not sticky[first:].any()  # one run, to the fast part
