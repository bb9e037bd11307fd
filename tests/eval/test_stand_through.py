"""The stand-through instrument (``bmi.eval.stand_through``) against hand-computed cases,
and ``tools/stand_through.py`` end to end on the tiny latent model."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from bmi.config import BodyHeightConfig, Invalid
from bmi.env.rewards import build_terms
from bmi.errors import BmiError
from bmi.eval.stand_through import (
    CAUSES,
    RESET_CLEARANCE,
    ReferenceTrack,
    RobotSteps,
    causes,
    episode_figures,
    first_step,
    follower,
    grounded,
    legs_down,
    no_spin,
    reference_heights,
    share,
    stand_through,
    stander,
    step_rewards,
)
from bmi.motion import layout
from bmi.robot.kinematics import default_joint_pos, load_model, pose_heights
from tests.conftest import ROOT, profile_text
from tests.env.conftest import env_config, tiny_buffer, tiny_checkpoint, write_latent_files

DT = 0.02


def _upright(e: int, t: int) -> torch.Tensor:
    """Targets ``(e, t, 27)``: the default pose, upright, at rest."""
    x = torch.zeros(e, t, layout.STATE_DIM)
    x[..., layout.GRAVITY] = torch.tensor([0.0, 0.0, -1.0])
    x[..., layout.JOINT_POS] = torch.from_numpy(default_joint_pos()).float()
    return x


def test_thresholds_per_body_follow_the_tracked_bodies_and_refuse_bad_values() -> None:
    from bmi.env.terminations import body_thresholds

    assert body_thresholds(BodyHeightConfig(0.1, 0.2, 0.3)).tolist() == pytest.approx(
        [0.1, 0.2, 0.2, 0.3, 0.3])
    with pytest.raises(Invalid, match=r"'feet' must be in \(0, 2\], got 0.0"):
        BodyHeightConfig(0.25, 0.0, 0.25)


def test_first_step_is_the_first_true_or_the_length() -> None:
    fired = torch.tensor([[False, True, True], [False, False, False], [True, False, False]])
    assert first_step(fired).tolist() == [1, 3, 0]


def test_episode_figures_by_hand() -> None:
    # two episodes, four steps, two terms; episode 0 ended by the feet at step 1
    rewards = torch.tensor([[[1.0, 0.5], [1.0, -2.0], [1.0, 0.0], [1.0, 0.0]],
                            [[0.5, 0.0], [0.5, 0.0], [0.5, 0.0], [0.5, 0.0]]])
    none = torch.zeros(2, 4, dtype=torch.bool)
    feet = none.clone()
    feet[0, 1:] = True
    fired = {c: (feet if c == "feet_height" else none) for c in CAUSES}
    got = episode_figures(rewards, fired, DT, clip_at_zero=True)
    # episode 0: steps 0 and 1 paid, step 1 clipped to 0: 1.5 * dt; episode 1: 4 * 0.5 * dt
    assert got["return_per_episode"] == pytest.approx([1.5 * DT, 2.0 * DT])
    assert got["return"] == pytest.approx(1.75 * DT)
    assert got["end"] == {"ended": 0.5, "median_s": pytest.approx(DT)}
    assert got["ended_by"]["feet_height"] == 0.5 and got["ended_by"]["gravity_z"] == 0.0
    assert got["causes"]["base_height"] == {"ended": 0.0, "median_s": None}
    unclipped = episode_figures(rewards, fired, DT, clip_at_zero=False)
    assert unclipped["return_per_episode"][0] == pytest.approx(0.5 * DT)
    assert share(got, {"return": 2.0 * DT, "return_per_episode": [3 * DT, 1 * DT]}) == {
        "mean": pytest.approx(0.875), "max": pytest.approx(2.0)}


def test_the_follower_earns_every_tracking_weight_and_the_stander_is_the_default_pose() -> None:
    model = load_model()
    targets = _upright(1, 5)
    targets[0, :, layout.LIN_VEL] = torch.tensor([1.0, 0.0, 0.0])  # walking forward at 1 m/s
    heights = torch.rand(1, 5, 5)
    base = torch.full((1, 5), 0.7)
    track = ReferenceTrack(heights, base, torch.linspace(0.0, 1.0, 5)[None])
    cfg = env_config()
    terms = build_terms(cfg.rewards)
    follow = follower(targets, track, DT, cfg.action_scale, reference_offset=False)
    assert torch.equal(follow.state, targets) and torch.equal(follow.body_heights, heights)
    assert torch.equal(follow.heading, track.heading)
    assert follow.action.abs().max() == 0  # default pose: PD target = default, action 0
    r = step_rewards(terms, follow, targets, track, DT)
    names = [t.name for t in terms]
    for k, term in enumerate(terms):
        if term.tracking:
            assert r[..., k] == pytest.approx(torch.full((1, 5), term.weight))
    stand = stander(model, base)
    assert stand.state[0, 0, layout.GRAVITY].tolist() == [0.0, 0.0, -1.0]
    qpos = torch.zeros(1, model.nq, dtype=torch.float64)
    qpos[0, 3], qpos[0, 7:] = 1.0, torch.from_numpy(default_joint_pos())
    expected = pose_heights(model, qpos)[1][0].float() + 0.7
    assert stand.body_heights[0, 3] == pytest.approx(expected, abs=1e-6)
    r = step_rewards(terms, stand, targets, track, DT)
    lin = names.index("track_lin_vel")
    tol = cfg.rewards["track_lin_vel"].params["tolerance"]
    # standing still against 1 m/s: exp(-1 / tolerance) times the weight
    assert r[0, :, lin] == pytest.approx(torch.full((5,), math.exp(-1.0 / tol)))


def test_the_legs_down_robot_keeps_its_legs_and_base_still_and_follows_the_rest() -> None:
    model = load_model()
    targets = _upright(2, 4)
    targets[..., layout.LIN_VEL] = torch.tensor([0.5, 0.0, 0.2])
    arm = layout.JOINT_POS.start + layout.ARM_INDEX[0]
    leg = layout.JOINT_POS.start + layout.LEG_INDEX[0]
    targets[..., arm] += 0.3
    targets[..., leg] += 0.4
    robot = legs_down(model, targets, DT, 0.5, reference_offset=False)
    default = torch.from_numpy(default_joint_pos()).float()
    assert robot.state[..., layout.LIN_VEL].abs().max() == 0
    assert robot.state[..., leg] == pytest.approx(
        torch.full((2, 4), float(default[layout.LEG_INDEX[0]])))
    assert torch.equal(robot.state[..., arm], targets[..., arm])
    # PD targets at its joints: the arm's offset over the action scale, the legs' 0
    assert robot.action[..., layout.ARM_INDEX[0]] == pytest.approx(torch.full((2, 4), 0.6))
    assert robot.action[..., layout.LEG_INDEX[0]].abs().max() == 0
    # its base stays on the floor: 2 mm above it at the start (the reset's clearance), then
    # with its lowest foot at 0
    floor = float(robot.body_heights[0, 1, 0])
    assert float(robot.body_heights[0, 0, 0]) == pytest.approx(floor + RESET_CLEARANCE)
    assert robot.body_heights[:, 1:, 0] == pytest.approx(torch.full((2, 3), floor), abs=1e-6)


def test_the_grounded_follower_keeps_its_feet_down_where_the_reference_flies() -> None:
    model = load_model()
    targets = _upright(1, 12)
    targets[0, :3, layout.LIN_VEL] = torch.tensor([0.3, 0.0, 1.5])  # take-off at 1.5 m/s
    track = reference_heights(model, targets, DT)
    # the reference flies: 1.5 m/s less g dt each step, ballistic until it lands
    assert track.base[0, 1] - track.base[0, 0] == pytest.approx((1.5 - 9.81 * DT) * DT,
                                                                  abs=1e-6)
    assert track.base[0, 1:6].min() > track.base[0, 0]
    robot = grounded(model, targets, track, DT, 0.5, reference_offset=False)
    assert torch.equal(robot.state, targets.float()) and torch.equal(robot.heading,
                                                                      track.heading)
    # its base stays where the pose stands on the floor, 2 mm above it, at every step
    assert robot.body_heights[0, :, 0] == pytest.approx(
        torch.full((12,), float(track.base[0, 0])), abs=1e-6)
    cfg = env_config()
    rewards = step_rewards(build_terms({"track_base_height": cfg.rewards["track_gravity"].
                                        __class__(1.0, {"tolerance": 0.01})}), robot,
                           targets, track, DT)
    lift = track.base[0] - robot.body_heights[0, :, 0]
    assert rewards[0, :, 0] == pytest.approx(torch.exp(-lift.square() / 0.01), abs=1e-6)


def test_the_no_spin_follower_holds_its_heading_and_is_ended_past_the_threshold() -> None:
    model = load_model()
    targets = _upright(1, 30)
    targets[0, :, layout.ANG_VEL] = torch.tensor([0.5, 0.0, 2.0])  # yaw at 2 rad/s
    track = reference_heights(model, targets, DT)
    # (the roll rate tilts the step's rotation axis: a heading step a millionth off 0.04)
    assert track.heading[0] == pytest.approx(0.04 * torch.arange(30.0), abs=1e-4)
    robot = no_spin(targets, track, DT, 0.5, reference_offset=False)
    assert robot.heading.abs().max() == 0
    # upright, the base z axis is the vertical: the yaw rate goes, the roll rate stays
    assert robot.state[0, :, layout.ANG_VEL] == pytest.approx(
        torch.tensor([0.5, 0.0, 0.0]).expand(30, 3), abs=1e-6)
    assert torch.equal(robot.body_heights, track.heights)
    cfg = env_config()
    tracking = dataclasses.replace(cfg.termination.tracking, heading_error=0.5)
    cfg = dataclasses.replace(cfg, termination=dataclasses.replace(cfg.termination,
                                                                   tracking=tracking))
    fired = causes(robot, targets, track, cfg, tracking.height_error)
    # 0.04 rad a step: past 0.5 rad first at step 13 (0.52 rad); the follower never
    assert first_step(fired["heading"]).tolist() == [13]
    follow = follower(targets, track, DT, 0.5, reference_offset=False)
    assert not causes(follow, targets, track, cfg, tracking.height_error)["heading"].any()


def test_a_raised_foot_ends_the_stander_only_past_its_threshold() -> None:
    cfg = env_config()
    targets = _upright(1, 6)
    stand_heights = torch.full((1, 6, 5), 0.1)
    stand_heights[..., 0] = 0.7  # the base well above the fall height
    target_heights = stand_heights.clone()
    target_heights[0, 3:, 1] += 0.4  # the reference lifts its left foot 0.4 m at step 3
    robot = RobotSteps(targets, torch.zeros(1, 6, 18), torch.zeros(1, 6, 18), stand_heights,
                       torch.zeros(1, 6))
    track = ReferenceTrack(target_heights, target_heights[..., 0], torch.zeros(1, 6))
    loose = causes(robot, targets, track, cfg, BodyHeightConfig(0.5, 0.5, 0.5))
    tight = causes(robot, targets, track, cfg, BodyHeightConfig(0.5, 0.25, 0.5))
    assert not any(v.any() for v in loose.values())
    assert first_step(tight["feet_height"]).tolist() == [3]
    assert not tight["base_height"].any() and not tight["hands_height"].any()


def test_stand_through_on_the_tiny_model(tmp_path: Path) -> None:
    ckpt = tiny_checkpoint()
    out = stand_through(load_model(), ckpt, tiny_buffer(ckpt), env_config(),
                        {"0.5": BodyHeightConfig(0.5, 0.5, 0.5)}, 3, 20, DT)
    assert set(out) == {"run", "jog"}
    run = out["run"]
    assert run["episodes"] == 3 and run["steps"] == 20
    follow = run["robots"]["follow"]
    assert follow["thresholds"]["0.5"]["end"]["ended"] == 0.0
    assert follow["total"] == pytest.approx(5.0, abs=1e-3)  # five tracking terms, weight 1
    assert 0.0 < run["share"]["stand"]["0.5"]["mean"] <= 1.0
    assert 0.0 < run["share"]["legs_down"]["0.5"]["max"] <= 1.0 + 1e-6
    assert "return_per_episode" not in follow["thresholds"]["0.5"]
    with pytest.raises(BmiError, match="holds no motion kick"):
        stand_through(load_model(), ckpt, tiny_buffer(ckpt), env_config(),
                      {"0.5": BodyHeightConfig(0.5, 0.5, 0.5)}, 3, 20, DT, motions=["kick"])


def test_the_tool_writes_json_and_a_block_that_checks(tmp_path: Path) -> None:
    files = write_latent_files(tmp_path)
    params = tmp_path / "params.yaml"
    params.write_text(profile_text("smoke"))
    doc = tmp_path / "docs/results.md"
    doc.parent.mkdir()
    doc.write_text("intro\n<!-- stand-through: begin (generated by tools/stand_through.py) -->"
                   "\n<!-- stand-through: end -->\nafter\n")
    tool = [sys.executable, str(ROOT / "tools/stand_through.py")]
    run = subprocess.run([*tool, "--params", str(params), "--model", str(files["model"]),
                          "--buffer", str(files["buffer"]), "--episodes", "2",
                          "--episode-length-s", "0.4", "--out", str(tmp_path / "out"),
                          "--thresholds", "tight=0.25,0.25,0.25", "--readme", str(doc)],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    data = json.loads((tmp_path / "out/stand_through.json").read_text())
    assert set(data["motions"]) == {"run", "jog"} and list(data["thresholds"]) == ["tight"]
    text = doc.read_text()
    assert "| run |" in text and "At tight:" in text and text.endswith("after\n")
    assert (tmp_path / "docs/data/results-stand-through.json").is_file()
    check = [*tool, "--check", "--readme", str(doc)]
    assert subprocess.run(check, capture_output=True).returncode == 0
    doc.write_text(text.replace("| run |", "| walk |"))
    edited = subprocess.run(check, capture_output=True, text=True)
    assert edited.returncode == 1 and "differs from its data" in edited.stderr
    bad = subprocess.run([*tool, "--params", str(params), "--model", str(files["model"]),
                          "--buffer", str(files["buffer"]), "--out", str(tmp_path / "bad"),
                          "--thresholds", "x=0.25,feet,0.25"], capture_output=True, text=True)
    assert bad.returncode == 1
    assert bad.stderr.strip() == ("error: --thresholds 'x=0.25,feet,0.25': BASE, FEET and "
                                  "HANDS must be numbers (m)")
    assert not (tmp_path / "bad").exists()


@pytest.mark.parametrize(("doc", "block"), [("results.md", "stand-through"),
                                            ("flight.md", "flight stand-through")])
def test_the_committed_block_renders_its_data(doc: str, block: str) -> None:
    run = subprocess.run([sys.executable, str(ROOT / "tools/stand_through.py"), "--check",
                          "--block", block, "--readme", str(ROOT / "docs" / doc)],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr


def test_reward_sets_and_robots_by_name_in_the_tool(tmp_path: Path) -> None:
    files = write_latent_files(tmp_path)
    params = tmp_path / "params.yaml"
    params.write_text(profile_text("smoke"))
    tool = [sys.executable, str(ROOT / "tools/stand_through.py"), "--model",
            str(files["model"]), "--buffer", str(files["buffer"]), "--episodes", "2",
            "--episode-length-s", "0.2", "--out", str(tmp_path / "out")]
    run = subprocess.run([*tool, "--robots", "grounded,no_spin", "--motions", "run",
                          "--reward-set", f"a={params}", "--reward-set", f"b={params}"],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    data = json.loads((tmp_path / "out/stand_through.json").read_text())
    assert list(data["sets"]) == ["a", "b"]
    assert set(data["sets"]["a"]["motions"]["run"]["share"]) == {"grounded", "no_spin"}
    assert "### Reward set: a" in run.stdout and "grounded follower: ended" in run.stdout
    for bad, message in ((["--robots", "flyer"], "--robots 'flyer': expected"),
                         (["--reward-set", "nolabel"], "expected LABEL=PARAMS"),
                         (["--reward-set", f"a={params}", "--reward-set", f"a={params}"],
                          "the label 'a' is given twice")):
        proc = subprocess.run([*tool, *bad], capture_output=True, text=True, timeout=300)
        assert proc.returncode == 1 and message in proc.stderr, proc.stderr
