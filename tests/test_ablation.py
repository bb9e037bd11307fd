"""benchmarks/ablation.py: its levers apply to the cpu profile, and its bookkeeping."""

from __future__ import annotations

import importlib.util

import pytest
import yaml

from tests.conftest import ROOT

_spec = importlib.util.spec_from_file_location("ablation", ROOT / "benchmarks/ablation.py")
ab = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(ab)


def test_every_lever_applies_to_the_cpu_profile_and_sampling_is_the_profile() -> None:
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    for name, overrides in ab.LEVERS.items():
        lever = ab.apply_overrides(params, overrides)
        for dotted, value in overrides.items():
            node = lever
            for key in dotted.split("."):
                node = node[key]
            assert node == value, name
    assert ab.apply_overrides(params, ab.LEVERS["sampling"]) == params
    previous = ab.apply_overrides(params, ab.LEVERS["previous"])
    assert previous["env"]["observation"]["joint_vel_noise"] == 0.75
    assert params["env"]["observation"]["joint_vel_noise"] == 0.075  # not mutated
    with pytest.raises(KeyError, match="env.observation.joint_vel_nois"):
        ab.apply_overrides(params, {"env.observation.joint_vel_nois": 1.0})
    with pytest.raises(KeyError, match="no section"):
        ab.apply_overrides(params, {"envv.num_envs": 1})


def test_summary_averages_the_nine_normal_motions() -> None:
    motions = {m: {"survival_rate": 0.0, "kick_foot_peak": 0.1} for m in
               (*ab.NORMAL_MOTIONS, "kick", "jump", "spinkick", "crossover")}
    motions["run"]["survival_rate"] = 0.9  # 0.9 / 9
    motions["kick"]["survival_rate"] = 1.0  # not a normal motion
    metrics = {"motions": motions, "mean": {"survival_rate": 0.2},
               "table1": {"kick_time_pct": 12.5, "kick_height": None, "jump_time_pct": 1.0},
               "table1_decoded": {"kick_time_pct": 50.0, "jump_time_pct": 10.0}}
    row = ab.summarize("x", metrics, {"mean_step_reward_last": 0.04,
                                      "mean_episode_length_last": 100.0}, 12.0)
    assert row["survival_normal"] == pytest.approx(0.1)
    assert row["kick_survival"] == 1.0 and row["kick_height_m"] is None
    table = ab.markdown([row])
    assert table.splitlines()[2] == ("| x | 12.500 | - | 0.100 | 1.000 | 1.000 | 0.100 | "
                                     "0.200 | 0.040 | 100.000 |")


def test_an_unknown_lever_is_one_line(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_code:
        ab.main(["--model", "m.pt", "--buffer", "b.pt", "--out", str(tmp_path / "out"),
                 "--levers", "noise,nope"])
    assert exit_code.value.code == 2
    assert "unknown lever 'nope'; choose from previous, noise" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
