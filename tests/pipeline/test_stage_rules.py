"""The number-deciding rules of the evaluate and report stages, by hand: one episode's
metrics, the means over episodes, Table 1's rows and the fidelity table's ratios."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bmi.config import EvaluateConfig, from_dict
from bmi.eval.evaluation import episode_metrics, finite_mean, motion_summary, table1_entries
from bmi.eval.mcap_log import EpisodeArrays
from bmi.eval.rollout import Episode
from bmi.eval.tables import fidelity_table, table1
from bmi.motion.metrics import whole_episode_pct
from tests.conftest import profile


def _cfg() -> EvaluateConfig:
    return from_dict(EvaluateConfig, profile("smoke")["evaluate"] | {
        "kick_height": 0.1, "jump_height": 0.05, "saturation": 0.5}, "evaluate")


def _episode(steps: int, fell: bool, tracking: list[bool]) -> Episode:
    state = np.zeros((steps, 27))
    target = np.zeros((steps, 27))
    target[:, 0] = 2.0  # base velocity error 2 m/s on every step
    state[:, 9 + 3] = np.linspace(-1.0, 1.0, steps)  # left knee (a leg joint) swings
    torque = np.zeros((steps, 18))
    torque[0, 3] = 1e4  # one saturated joint-step of 18 x steps
    arrays = EpisodeArrays(
        qpos=np.zeros((steps, 25)), qvel=np.zeros((steps, 24)), torque=torque, state=state,
        target=target, action=np.zeros((steps, 18)), pd_target=np.zeros((steps, 18)),
        contacts=np.zeros((steps, 3), bool), latent=np.zeros((steps, 4, 2)),
        reward=np.zeros(steps), terms=np.zeros((steps, 1)), term_names=("torque",), dt=0.02)
    return Episode("kick", 0, arrays, fell, np.array(tracking))


def test_one_episodes_metrics_by_hand() -> None:
    ep = _episode(4, fell=True, tracking=[False, True, True, False])
    # feet: right foot kicks above 0.1 on steps 1-2 (peak 0.3); both feet up on step 2
    heights = np.array([[0.0, 0.05], [0.0, 0.2], [0.06, 0.3], [0.0, 0.0]])
    data_target = np.zeros((2, 27))  # the dataset's frames end after 2 steps
    m = episode_metrics(ep, heights, _cfg(), foot=1, data_target=data_target)
    assert m["alive_s"] == pytest.approx(0.08) and m["survived"] == 0.0
    assert m["ref_base_vel_error"] == pytest.approx(2.0)
    assert m["ref_state_mse"] == pytest.approx((4.0 + np.mean(ep.arrays.state[:, 12] ** 2))
                                               / 27)
    # against the dataset: its 2 frames only (state zero there but for the knee)
    assert m["data_base_vel_error"] == 0.0
    assert m["data_joint_rmse"] == pytest.approx(math.sqrt((1.0 + 1 / 9) / 2 / 18))
    assert m["torque_saturation_pct"] == pytest.approx(100.0 / 72)
    assert m["kick_time_pct"] == 50.0 and m["kick_height"] == pytest.approx(0.3)
    assert m["kick_count"] == 1.0 and m["standing_foot_height"] == pytest.approx(0.03)
    assert m["jump_time_pct"] == 25.0 and m["kick_foot_peak"] == pytest.approx(0.3)
    assert m["leg_amplitude"] == pytest.approx(np.std(ep.arrays.state[:, 12]) / 10)
    assert m["tracking_failure"] == 1.0 and m["tracking_failure_pct"] == 50.0


def test_an_episode_past_the_datasets_end_has_no_dataset_error() -> None:
    ep = _episode(3, fell=False, tracking=[False] * 3)
    m = episode_metrics(ep, np.zeros((3, 2)), _cfg(), 0, np.zeros((0, 27)))
    assert math.isnan(m["data_state_mse"]) and m["survived"] == 1.0
    assert m["tracking_failure"] == 0.0 and math.isnan(m["kick_height"])


def test_means_skip_undefined_values_and_table1_reads_kick_and_jump() -> None:
    rows = [{"x": 1.0}, {"x": math.nan}, {"x": 4.0}]
    assert finite_mean(rows, "x") == 2.5
    assert math.isnan(finite_mean([{"x": math.nan}], "x"))
    per_motion = {"kick": {"kick_time_pct": 30.0, "kick_height": 0.2, "jump_time_pct": 1.0},
                  "jump": {"kick_time_pct": 5.0, "kick_height": 0.1, "jump_time_pct": 20.0}}
    per_motion["kick"] |= {"kick_time_episode_pct": 7.5, "survival_rate": 0.25}
    per_motion["jump"] |= {"jump_time_episode_pct": 20.0, "survival_rate": 1.0}
    assert table1_entries(per_motion) == {
        "kick_time_pct": 30.0, "kick_height": 0.2, "jump_time_pct": 20.0,
        "kick_time_episode_pct": 7.5, "jump_time_episode_pct": 20.0, "kick_survival": 0.25,
        "jump_survival": 1.0}
    assert set(table1_entries({"run": per_motion["kick"]}).values()) == {None}


def test_whole_episode_kick_time_and_kick_survival_by_hand() -> None:
    """Kicks 2 s of its first 5 s and falls at 5 s of a 20 s episode: 40 % while alive,
    10 % of the whole episode; a second episode kicks 1 s of 20 s and survives: 5 %."""
    dt, cfg = 0.02, _cfg()
    cfg = type(cfg)(**{**cfg.__dict__, "episode_length_s": 20.0})
    rows = []
    for alive_s, kick_s, fell in ((5.0, 2.0, True), (20.0, 1.0, False)):
        steps, kick = round(alive_s / dt), round(kick_s / dt)
        ep = _episode(steps, fell=fell, tracking=[False] * steps)
        heights = np.zeros((steps, 2))
        heights[:kick, 1] = 0.3  # the right foot above 0.1 m
        rows.append(episode_metrics(ep, heights, cfg, foot=1, data_target=np.zeros((0, 27))))
    assert rows[0]["kick_time_pct"] == pytest.approx(40.0)
    assert rows[0]["kick_time_episode_pct"] == pytest.approx(10.0)
    assert rows[1]["kick_time_pct"] == pytest.approx(5.0)
    assert rows[1]["kick_time_episode_pct"] == pytest.approx(5.0)
    summary = motion_summary(rows, [_episode(3, fell=False, tracking=[False] * 3)])
    assert summary["kick_time_pct"] == pytest.approx(22.5)  # the paper's, while alive
    assert summary["kick_time_episode_pct"] == pytest.approx(7.5)
    assert summary["survival_rate"] == 0.5
    entries = table1_entries({"kick": summary, "jump": summary})
    assert entries["kick_survival"] == 0.5 and entries["kick_time_episode_pct"] == 7.5
    assert whole_episode_pct(float("nan"), 0, 1000) == 0.0  # fell at once: never kicked
    with pytest.raises(ValueError, match="positive length"):
        whole_episode_pct(10.0, 5, 0)


def _result(kick: float, jump: float) -> dict:
    motions = {"kick": {"kick_time_pct": kick, "kick_height": kick / 100,
                        "jump_time_pct": 0.0, "leg_amplitude": 0.2, "kick_foot_peak": 0.4},
               "jump": {"kick_time_pct": 0.0, "kick_height": math.nan,
                        "jump_time_pct": jump, "leg_amplitude": 0.1, "kick_foot_peak": 0.1}}
    decoded = {m: v | {"kick_time_pct": v["kick_time_pct"] + 1} for m, v in motions.items()}
    return {"motions": motions, "decoded": decoded}


def test_table1_rows_come_from_each_source() -> None:
    results = {"fld": _result(10.0, 5.0), "scae": _result(20.0, 6.0), "bmi": _result(30.0, 7.0),
               "control": _result(25.0, 6.5), "bmi_scae_refs": _result(35.0, 8.0)}
    results["bmi"]["motions"]["kick"] |= {"kick_time_episode_pct": 12.0, "survival_rate": 0.4}
    reference = {"kick": {"kick_time_pct": 35.0, "kick_height": 0.33, "jump_time_pct": 0.0,
                          "survival_rate": 1.0},
                 "jump": {"kick_time_pct": 0.0, "kick_height": 0.0, "jump_time_pct": 32.0}}
    t = table1(reference, results).set_index("policy")
    assert list(t.index) == ["reference", "decoded_fld", "decoded_scae", "decoded_bmi",
                             "fld", "scae", "control", "bmi", "bmi_scae_refs"]
    assert t.loc["bmi", "kick_time_episode_pct"] == 12.0 and t.loc["bmi", "kick_survival"] == 0.4
    assert t.loc["control", "kick_time_pct"] == 25.0
    assert t.loc["bmi_scae_refs", "jump_time_pct"] == 8.0
    # a reference never falls: whole-episode time = its time, no survival figure
    assert t.loc["reference", "kick_time_episode_pct"] == 35.0
    assert t.loc["decoded_scae", "kick_time_episode_pct"] == 21.0
    assert t.loc["reference", "kick_survival"] is None or math.isnan(
        t.loc["reference", "kick_survival"])
    assert t.loc["reference", "kick_time_pct"] == 35.0
    assert t.loc["reference", "jump_time_pct"] == 32.0  # from the jump motion
    assert t.loc["bmi", "kick_time_pct"] == 30.0 and t.loc["bmi", "jump_time_pct"] == 7.0
    assert t.loc["decoded_scae", "kick_time_pct"] == 21.0
    assert t.loc["scae", "kick_height_m"] == pytest.approx(0.2)
    assert t.loc["bmi", "paper_kick_time_pct"] == 71.3  # the paper's own numbers beside
    assert math.isnan(t.loc["decoded_bmi", "paper_kick_time_pct"])

    ref = {"kick": {"leg_amplitude": 0.4, "kick_foot_peak": 0.5, "kick_time_pct": 35.0,
                    "jump_time_pct": 0.0},
           "jump": {"leg_amplitude": 0.0, "kick_foot_peak": 0.1, "kick_time_pct": 0.0,
                    "jump_time_pct": 32.0}}
    f = fidelity_table(ref, ref, results).set_index(["motion", "source"])
    assert f.loc[("kick", "fld"), "leg_amplitude_ratio"] == pytest.approx(0.5)  # 0.2 / 0.4
    assert f.loc[("kick", "dataset"), "leg_amplitude_ratio"] == 1.0
    assert math.isnan(f.loc[("jump", "bmi"), "leg_amplitude_ratio"])  # a zero base: no ratio
    assert f.loc[("kick", "decoded_bmi"), "kick_time_pct"] == 31.0


def test_the_evaluation_env_is_the_training_env_without_randomisation() -> None:
    from bmi.config import EnvConfig
    from bmi.eval.evaluation import eval_env_config

    env = from_dict(EnvConfig, profile("cpu")["env"], "env")
    ev = from_dict(EvaluateConfig, profile("cpu")["evaluate"] | {"episode_length_s": 7.0},
                   "evaluate")
    cfg = eval_env_config(env, ev, 26)
    assert cfg.num_envs == 26 and cfg.episode_length_s == 7.0
    dr = cfg.domain_rand
    assert dr.push_interval_s == 0.0 and dr.added_base_mass == (0.0, 0.0)
    assert dr.observation_noise is ev.observation_noise is False
    assert env.domain_rand.push_interval_s > 0 and env.domain_rand.observation_noise
    # everything else as trained: rewards, terminations, observation scales
    assert (cfg.rewards, cfg.termination, cfg.observation) == (
        env.rewards, env.termination, env.observation)
