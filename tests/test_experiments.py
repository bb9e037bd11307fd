"""Sweeps as DVC experiments: sweep files, queue commands and the table from a
``dvc exp show --json`` listing (by hand, and from two real queued smoke experiments)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from bmi.config import read_params, validate_params
from bmi.errors import BmiError
from bmi.experiments import (
    COLUMN_SETS,
    COLUMNS,
    aggregate,
    apply_overrides,
    arm_params,
    cell,
    check_cached,
    check_sweep,
    collect,
    evaluated_policies,
    load_sweep,
    merge_overrides,
    only_columns,
    queue_commands,
    table1_columns,
    table1_header,
    table1_rows,
    table_rows,
    uncached_outputs,
)
from tests.conftest import ROOT, profile

SWEEP = {"target": "evaluate@scae", "seed_key": "pretrain.seed",
         "set": ["pretrain.iterations=300"],
         "arms": {"base": [], "residual": ["env.action_offset=reference"]}}


def _write(tmp: Path, data: object) -> Path:
    path = tmp / "sweep.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_queue_commands_run_each_seed_over_every_arm(tmp_path: Path) -> None:
    sweep = load_sweep(_write(tmp_path, SWEEP))
    commands = queue_commands(sweep, [0, 1])
    assert [c[6] for c in commands] == ["base-s0", "residual-s0", "base-s1", "residual-s1"]
    assert commands[1] == ["dvc", "exp", "run", "--queue", "evaluate@scae", "-n", "residual-s0",
                           "-S", "pretrain.iterations=300", "-S", "env.action_offset=reference",
                           "-S", "pretrain.seed=0"]
    assert [c[6] for c in queue_commands(sweep, [2], ["residual"])] == ["residual-s2"]
    with pytest.raises(BmiError, match="no arm 'noise' in the sweep; its arms: base, residual"):
        queue_commands(sweep, [0], ["noise"])


def test_an_arm_override_replaces_the_common_one_of_its_key() -> None:
    common = ("pretrain.iterations=300", "pretrain.ppo.desired_kl=0.01")
    assert merge_overrides(common, ("pretrain.ppo.desired_kl=0.02", "+env.a=1")) == [
        "pretrain.iterations=300", "pretrain.ppo.desired_kl=0.02", "+env.a=1"]
    assert merge_overrides(common, ()) == list(common)
    assert merge_overrides(("+env.a=2",), ("env.a=3",)) == ["env.a=3"]


def test_a_fine_tuning_sweep_runs_its_stages_together_and_reads_its_columns(
        tmp_path: Path) -> None:
    sweep = load_sweep(_write(tmp_path, SWEEP | {
        "target": ["evaluate@bmi", "evaluate@control"], "seed_key": "finetune.seed",
        "set": [], "columns": "finetune", "arms": {"official": []}}))
    assert sweep.target == ("evaluate@bmi", "evaluate@control")
    (command,) = queue_commands(sweep, [2])
    assert command == ["dvc", "exp", "run", "--queue", "evaluate@bmi", "evaluate@control",
                       "-n", "official-s2", "-S", "finetune.seed=2"]
    assert load_sweep(_write(tmp_path, SWEEP)).columns == "pretrain"
    columns = COLUMN_SETS["finetune"]
    show = [{"rev": "abc", "experiments": [{"revs": [{"name": "official-s2", "rev": "r",
                                                      "data": {"metrics": {
        "artifacts/evaluate/bmi_scae_refs/metrics.json": {"data": {"table1": {
            "kick_time_episode_pct": 20.9, "kick_survival": 0.75}}},
        "artifacts/finetune/bmi/summary.json": {"data": {"motion_distance": 110.5}}}}}]}]}]
    results = collect(show, columns)
    row = results["official"][2]
    assert row["bmi_scae_refs kick % (episode)"] == 20.9
    assert row["decoder drift (motion)"] == 110.5 and row["bmi kick survival"] is None
    (cells,) = table_rows(results, ["official"], columns)
    assert cells[2 + list(columns).index("bmi_scae_refs kick survival")] == "0.75"


def test_the_ablation_columns_read_the_kicks_foot_and_the_pretrainings_last_iteration(
        tmp_path: Path) -> None:
    assert load_sweep(ROOT / "sweeps/ablation.yaml").columns == "ablation"
    columns = COLUMN_SETS["ablation"]
    show = [{"rev": "abc", "experiments": [{"revs": [{"name": "noise-s0", "rev": "r",
                                                      "data": {"metrics": {
        "artifacts/evaluate/scae/metrics.json": {"data": {
            "motions": {"kick": {"kick_foot_peak": 0.2174}, "jump": {"kick_foot_peak": 0.1}},
            "table1": {"kick_time_episode_pct": 8.7}}},
        "artifacts/pretrain/scae/summary.json": {"data": {
            "mean_step_reward_last": 0.0421, "mean_episode_length_last": 134.6}}}}}]}]}]
    row = collect(show, columns)["noise"][0]
    assert row["kicking-foot peak (m)"] == 0.2174 and row["kick % (episode)"] == 8.7
    assert row["reward per step, last"] == 0.0421 and row["kick survival"] is None
    (cells,) = table_rows(collect(show, columns), ["previous", "noise"], columns)
    assert cells[:4] == ["`noise`", "0", "8.70", "-"]  # no previous row: no results
    assert cells[-2:] == ["0.042", "135"]


@pytest.mark.parametrize(("data", "message"), [
    ({"target": "x", "arms": {}}, "holds target, seed_key, set and arms"),
    (SWEEP | {"metrics": "x"}, "holds target, seed_key, set and arms"),
    (SWEEP | {"columns": "bmi"}, "columns 'bmi' is none of pretrain, finetune, ablation, "
                                 "flight, latent"),
    (SWEEP | {"arms": {"a": [["x=1"], "no-equals"]}}, "arm 'a' must be a list of key=value"),
    (SWEEP | {"target": []}, "'target' must be a stage or a list of stages"),
    (SWEEP | {"arms": {"a b": []}}, "arm name 'a b'"),
    (SWEEP | {"arms": {"a": ["no-equals"]}}, "arm 'a' must be a list of key=value"),
    (SWEEP | {"arms": {}}, "'arms' must map")])
def test_malformed_sweep_files_are_one_error(tmp_path: Path, data: object, message: str) -> None:
    with pytest.raises(BmiError, match=message):
        load_sweep(_write(tmp_path, data))


def test_groups_splice_into_the_arms_that_alias_them(tmp_path: Path) -> None:
    (tmp_path / "s.yaml").write_text(
        "target: evaluate@scae\nseed_key: pretrain.seed\nset: []\n"
        "groups:\n  alone: &alone [a.x=0, a.y=0]\n  more: &more [b=1]\n"
        "arms:\n  plain: [*alone]\n  both: [*alone, c=2, *more]\n")
    sweep = load_sweep(tmp_path / "s.yaml")
    assert sweep.arms == {"plain": ("a.x=0", "a.y=0"), "both": ("a.x=0", "a.y=0", "c=2", "b=1")}


def test_the_flight_columns_read_the_spin_kick_and_the_std_median() -> None:
    assert load_sweep(ROOT / "sweeps/flight.yaml").columns == "flight"
    columns = COLUMN_SETS["flight"]
    show = [{"rev": "abc", "experiments": [{"revs": [{"name": "spinkick_turn-s1", "rev": "r",
                                                      "data": {"metrics": {
        "artifacts/evaluate/scae/metrics.json": {"data": {
            "motions": {"spinkick": {"kick_time_episode_pct": 12.5, "survival_rate": 0.75}},
            "decoded": {"spinkick": {"kick_time_pct": 40.6}}}},
        "artifacts/pretrain/scae/summary.json": {"data": {
            "action_std_median": 0.61, "kl_update_median": 0.021}}}}}]}]}]
    row = collect(show, columns)["spinkick_turn"][1]
    assert row["spin kick % (episode)"] == 12.5 and row["decoded spin kick %"] == 40.6
    assert row["spin kick survival"] == 0.75 and row["action std, median"] == 0.61
    assert row["jump % (episode)"] is None


def test_an_arm_may_remove_a_key(tmp_path: Path) -> None:
    sweep = load_sweep(_write(tmp_path, SWEEP | {"arms": {"a": ["~env.rewards.torque",
                                                                "env.decimation=2"]}}))
    assert sweep.arms["a"] == ("~env.rewards.torque", "env.decimation=2")


def _rev(name: str, survival: float, kick: float, status: str = "Success") -> dict:
    return {"name": name, "rev": f"rev-{name}", "data": {"status": status, "metrics": {
        "artifacts/evaluate/scae/metrics.json": {"data": {
            "mean": {"survival_rate": survival},
            "table1": {"kick_time_episode_pct": kick}}},
        "artifacts/pretrain/scae/summary.json": {"data": {
            "episode_length_at": {"100": 40.0}}}}}}


def test_collect_and_aggregate_by_hand() -> None:
    show = [{"rev": "workspace", "experiments": None},
            {"rev": "abc", "experiments": [
                {"revs": [_rev("base-s0", 0.5, 1.0)]}, {"revs": [_rev("base-s1", 0.7, 3.0)]},
                {"revs": [_rev("residual-s0", 0.2, 9.0)]},
                {"revs": [_rev("residual-s1", 0.9, 9.0, status="Failed")]},
                {"executor": {"state": "running"}, "revs": [_rev("residual-s2", 0.9, 9.0)]},
                {"executor": {"state": "success"}, "revs": [_rev("residual-s3", 0.4, 7.0)]},
                {"revs": [_rev("unrelated", 1.0, 1.0)]}]}]
    results = collect(show)
    assert sorted(results) == ["base", "residual"] and sorted(results["base"]) == [0, 1]
    assert results["base"][1]["survival, 13 motions"] == 0.7
    assert results["base"][0]["episode length, it 100"] == 40.0
    assert results["base"][0]["kick survival"] is None  # not in the metrics
    assert aggregate([0.5, 0.7, None]) == pytest.approx((0.6, 0.5, 0.7))
    assert aggregate([None]) is None
    assert cell((0.6, 0.5, 0.7), "2") == "0.60 [0.50, 0.70]"
    assert cell((9.0, 9.0, 9.0), "1") == "9.0" and cell(None, "1") == "-"
    assert cell((2.5e-5, 1e-5, 4e-5), "e") == "2.5e-05 [1.0e-05, 4.0e-05]"
    assert sorted(results["residual"]) == [0, 3]  # not the failed 1 nor the running 2
    rows = table_rows(results, ["residual", "base", "noise"])
    assert [r[:2] for r in rows] == [["`residual`", "0, 3"], ["`base`", "0, 1"]]
    survival = list(COLUMNS).index("survival, 13 motions") + 2
    assert rows[1][survival] == "0.60 [0.50, 0.70]"


@pytest.mark.slow
def _cache_file(cache: Path, md5: str, text: str) -> None:
    path = cache / "files" / "md5" / md5[:2] / md5[2:]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def test_the_outputs_of_a_lock_missing_from_the_cache_by_hand(tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    lock = {"schema": "2.0", "stages": {
        "a": {"outs": [{"path": "out/a.pt", "md5": "aa11"},
                       {"path": "out/plots", "md5": "bb22.dir"}]},
        "b": {"deps": [{"path": "out/a.pt", "md5": "aa11"}],
              "outs": [{"path": "out/b", "md5": "cc33.dir"}]},
        "c": {"outs": [{"path": "out/c.json", "md5": "dd44"}]}}}
    assert uncached_outputs(lock, cache) == ["a: out/a.pt", "a: out/plots", "b: out/b",
                                             "c: out/c.json"]
    _cache_file(cache, "aa11", "model")
    _cache_file(cache, "bb22.dir", json.dumps([{"relpath": "x.tsv", "md5": "ee55"}]))
    _cache_file(cache, "ee55", "step\tx\n")
    _cache_file(cache, "cc33.dir", json.dumps([{"relpath": "y.png", "md5": "ff66"}]))
    _cache_file(cache, "dd44", "{}")
    # a folder's listing without one of its files is not in the cache
    assert uncached_outputs(lock, cache) == ["b: out/b"]
    _cache_file(cache, "ff66", "png")
    assert uncached_outputs(lock, cache) == []
    assert uncached_outputs({"schema": "2.0"}, cache) == []  # a lock of no stages yet
    _cache_file(cache, "cc33.dir", "not json")
    assert uncached_outputs(lock, cache) == ["b: out/b"]


def test_queueing_refuses_a_lock_whose_outputs_the_cache_lacks(tmp_path: Path) -> None:
    lock = tmp_path / "dvc.lock"
    check_cached(lock, tmp_path / "cache")  # no lock: nothing ran, every stage will
    lock.write_text(yaml.safe_dump({"schema": "2.0", "stages": {
        "train_latent@fld": {"outs": [{"path": "artifacts/train_latent/fld/model.pt",
                                       "md5": "0123abcd"}]},
        "build_buffer@fld": {"outs": [{"path": "artifacts/build_buffer/fld",
                                       "md5": "4567cdef.dir"}]}}}))
    with pytest.raises(BmiError, match=r"^2 outputs that .*dvc.lock records are not in the "
                                       r"DVC cache .*cache \(stages build_buffer@fld, "
                                       r"train_latent@fld\): each experiment would rerun"):
        check_cached(lock, tmp_path / "cache")
    with pytest.raises(BmiError, match=r"run `dvc repro` \(or `dvc pull`\) first"):
        check_cached(lock, tmp_path / "cache")
    _cache_file(tmp_path / "cache", "0123abcd", "model")
    _cache_file(tmp_path / "cache", "4567cdef.dir", "[]")
    check_cached(lock, tmp_path / "cache")
    lock.write_text("stages: [unclosed")
    with pytest.raises(BmiError, match="dvc.lock: cannot read it"):
        check_cached(lock, tmp_path / "cache")


def test_two_queued_smoke_seeds_are_two_experiments_with_their_own_metrics(
        tmp_path: Path) -> None:
    """A copy of this repository on the smoke profile: the tool queues two seeds of one arm,
    DVC's queue runs them, and ``dvc exp show --json`` holds both with different metrics."""
    repo = tmp_path / "repo"
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True,
                           check=True).stdout.split()
    for name in files:
        if (ROOT / name).is_file():
            (repo / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, repo / name)
    (repo / "params.yaml").write_text(yaml.safe_dump(profile("smoke")))
    (repo / "dvc.lock").unlink(missing_ok=True)
    env = os.environ | {"DVC_NO_ANALYTICS": "1", "PYTHONPATH": str(repo),
                        "PATH": f"{Path(sys.executable).parent}:{os.environ['PATH']}"}

    def run(*args: str) -> str:
        out = subprocess.run(args, cwd=repo, env=env, capture_output=True, text=True)
        assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
        return out.stdout

    run("git", "init", "-q")
    run("git", "add", "-A")
    run("git", "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "smoke")
    run("dvc", "repro", "-q", "build_buffer@scae")
    run("git", "add", "-A")
    run("git", "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "upstream")
    sweep = _write(tmp_path, SWEEP | {"set": ["pretrain.iterations=2"]})
    run(sys.executable, "tools/experiments.py", "queue", str(sweep), "--seeds", "0,1",
        "--arms", "base")
    run("dvc", "queue", "start", "-j", "1")
    for _ in range(600):
        status = run("dvc", "queue", "status")
        if "Queued" not in status and "Running" not in status:
            break
        subprocess.run(["sleep", "1"], check=True)
    show = json.loads(run("dvc", "exp", "show", "--json"))
    results = collect(show)
    assert sorted(results["base"]) == [0, 1], run("dvc", "queue", "status")
    a, b = (results["base"][s] for s in (0, 1))
    assert a["survival, 13 motions"] is not None
    assert a != b  # two seeds, two runs
    table = run(sys.executable, "tools/experiments.py", "table", str(sweep))
    assert "| `base` | 0, 1 |" in table
    for k in range(3):  # later commits: the sweep's baseline is no longer HEAD's parent
        run("git", "-c", "user.name=t", "-c", "user.email=t@t", "commit", "--allow-empty",
            "-qm", f"later {k}")
    assert "| `base` | 0, 1 |" in run(sys.executable, "tools/experiments.py", "table",
                                      str(sweep))
    later = subprocess.run([sys.executable, "tools/experiments.py", "table", str(sweep),
                            "--commits", "2"], cwd=repo, env=env, capture_output=True,
                           text=True)
    assert "| `base` | 0, 1 |" not in later.stdout  # two commits back: not reached


def test_the_table_goes_into_its_block_from_a_saved_listing(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import importlib.util

    spec = importlib.util.spec_from_file_location("experiments_tool",
                                                  ROOT / "tools/experiments.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    show = [{"rev": "abc", "experiments": [{"revs": [_rev("base-s0", 0.5, 1.0)]},
                                           {"revs": [_rev("base-s1", 0.7, 3.0)]},
                                           {"revs": [_rev("elsewhere-s0", 0.1, 2.0)]}]}]
    (tmp_path / "show.json").write_text(json.dumps(show))
    doc = tmp_path / "doc.md"
    doc.write_text("a\n<!-- levers: begin (generated by tools/experiments.py) -->\nold\n"
                   "<!-- levers: end -->\nb\n")
    sweep = _write(tmp_path, SWEEP)
    assert tool.main(["table", str(sweep), "--show-json", str(tmp_path / "show.json"),
                      "--markdown", str(doc)]) == 0
    text = doc.read_text()
    assert "old" not in text and text.startswith("a\n") and text.endswith("-->\nb\n")
    assert ("| `base` | 0, 1 | 40.0 | - | - | - | - | - | 0.60 [0.50, 0.70] | "
            "2.00 [1.00, 3.00] |") in text
    (tmp_path / "none.json").write_text(json.dumps([{"rev": "x", "experiments": None}]))
    assert tool.main(["table", str(sweep), "--show-json", str(tmp_path / "none.json")]) == 1
    for bad, why in (("", "cannot read the `dvc exp show --json` output"),
                     ('{"rev": "x"}', "not a `dvc exp show --json` output")):
        (tmp_path / "bad.json").write_text(bad)
        assert tool.main(["table", str(sweep), "--show-json", str(tmp_path / "bad.json")]) == 1
        assert f"bad.json: {why}" in capsys.readouterr().err

    # saved with each experiment's commit, re-rendered from the file, and checked
    data = tmp_path / "data" / "levers.json"
    data.parent.mkdir()
    assert tool.main(["table", str(sweep), "--show-json", str(tmp_path / "show.json"),
                      "--markdown", str(doc), "--save", str(data)]) == 0
    saved = json.loads(data.read_text())
    assert saved["experiments"]["base"]["1"] == {"experiment": "rev-base-s1", "baseline": "abc"}
    assert saved["results"]["base"]["0"]["survival, 13 motions"] == 0.5
    assert set(saved["results"]) == set(saved["experiments"]) == {"base"}  # no other arm
    assert "<!-- levers data: data/levers.json -->" in doc.read_text()
    check = ["table", str(sweep), "--results", str(data), "--markdown", str(doc), "--check"]
    assert tool.main(check) == 0
    doc.write_text(doc.read_text().replace("0.60 [0.50, 0.70]", "0.61 [0.50, 0.70]"))
    assert tool.main(check) == 1
    assert tool.main(["table", str(sweep), "--results", str(data), "--markdown",
                      str(doc)]) == 0 and tool.main(check) == 0
    data.write_text(json.dumps({"results": {"base": {"zero": {}}}}))
    assert tool.main(check) == 1
    for bad, why in (("{", "cannot read the saved sweep table"),
                     ("[]", "not a saved sweep table (no mapping)")):
        data.write_text(bad)
        capsys.readouterr()
        assert tool.main(check) == 1
        assert f"levers.json: {why}" in capsys.readouterr().err


PARAMS = {"pretrain": {"seed": 0, "iterations": 700},
          "env": {"sampling": {"motion_weights": {}, "failure_horizon_s": 0.0},
                  "action_offset": "default"}}


def test_overrides_apply_as_dvc_applies_them() -> None:
    out = apply_overrides(PARAMS, ["pretrain.iterations=300", "+env.sampling.motion_weights.kick=3",
                                   "env.action_offset=reference", "~pretrain.seed",
                                   "env.sampling={failure_horizon_s: 5.0}"])
    assert out == {"pretrain": {"iterations": 300},
                   "env": {"sampling": {"motion_weights": {"kick": 3},
                                        "failure_horizon_s": 5.0},
                           "action_offset": "reference"}}
    assert PARAMS["pretrain"] == {"seed": 0, "iterations": 700}  # the input is untouched
    assert apply_overrides(PARAMS, ["++pretrain.extra=1"])["pretrain"]["extra"] == 1
    assert apply_overrides(PARAMS, ["++pretrain.rate=1e-6"])["pretrain"]["rate"] == 1e-6


@pytest.mark.parametrize(("override", "message"), [
    ("pretrain.iteration=300", "no key 'pretrain.iteration' in params; add it with "
                               "'\\+pretrain.iteration=...'"),
    ("+pretrain.seed=1", "key 'pretrain.seed' is already in params; set it with 'pretrain.seed"),
    ("env.sampling.motion_weights={kick: 1, jump: 0}",
     "key 'env.sampling.motion_weights.kick' is not in params; add it with "
     "'\\+env.sampling.motion_weights.kick=...'"),
    ("pretrain.seed.x=1", "'pretrain.seed' is no mapping"),
    ("ppo.seed=1", "no key 'ppo' in params"),
    ("~pretrain.rate", "no key 'pretrain.rate' to remove"),
    ("pretrain.seed", "is not key=value"),
])
def test_an_override_dvc_would_refuse_is_one_error(override: str, message: str) -> None:
    with pytest.raises(BmiError, match=message):
        apply_overrides(PARAMS, [override])


@pytest.mark.parametrize("name", sorted(p.name for p in (ROOT / "sweeps").glob("*.yaml")))
def test_every_committed_sweep_applies_to_params_yaml(name: str) -> None:
    check_sweep(load_sweep(ROOT / "sweeps" / name), read_params(ROOT / "params.yaml"),
                lambda p: validate_params(p, name))


def test_the_ablations_chosen_arm_is_params_yamls_own_defaults() -> None:
    params = read_params(ROOT / "params.yaml")
    sweep = load_sweep(ROOT / "sweeps/ablation.yaml")
    assert apply_overrides(params, list(sweep.arms["sampling"])) == params
    previous = apply_overrides(params, list(sweep.arms["previous"]))
    assert previous["env"]["observation"]["joint_vel_noise"] == 0.75
    assert previous["env"]["termination"]["tracking"]["enabled"] is False
    assert previous["env"]["sampling"]["mode"] == "uniform"
    assert params["env"]["observation"]["joint_vel_noise"] == 0.075  # not mutated


def test_one_arms_params_are_its_experiments_with_extras_on_top(tmp_path: Path) -> None:
    sweep = load_sweep(_write(tmp_path, SWEEP | {"arms": {"dyn": [
        "+env.sampling.motion_weights.kick=3"]}}))
    out = arm_params(sweep, "dyn", PARAMS, seed=2, extra=("pretrain.iterations=3300",))
    assert out["pretrain"] == {"seed": 2, "iterations": 3300}  # the set's 300 replaced
    assert out["env"]["sampling"]["motion_weights"] == {"kick": 3}
    assert arm_params(sweep, "dyn", PARAMS)["pretrain"]["iterations"] == 300
    with pytest.raises(BmiError, match="no arm 'dyn3' in the sweep; its arms: dyn"):
        arm_params(sweep, "dyn3", PARAMS)
    proc = subprocess.run([sys.executable, str(ROOT / "tools/experiments.py"), "params",
                           str(ROOT / "sweeps/terminations.yaml"), "all13_dyn3", "--seed", "1",
                           "-S", "pretrain.iterations=3300"], cwd=ROOT, capture_output=True,
                          text=True)
    assert proc.returncode == 0, proc.stderr
    written = yaml.safe_load(proc.stdout)
    assert (written["pretrain"]["seed"], written["pretrain"]["iterations"]) == (1, 3300)
    assert written["env"]["sampling"]["motion_weights"]["spinkick"] == 3.0
    assert written["env"]["termination"]["tracking"]["curriculum"]["enabled"] is False
    validate_params(written, "the written params")  # a whole params.yaml


def _validate(params: dict) -> object:
    return validate_params(params, "s.yaml")


def test_a_sweep_whose_arm_gives_invalid_params_names_the_arm(tmp_path: Path) -> None:
    params = read_params(ROOT / "params.yaml")
    bad = dict(SWEEP, arms={"base": [], "far": ["env.termination.tracking.height_error.feet=3"]})
    with pytest.raises(BmiError, match="arm 'far': s.yaml: .*height_error.feet' must be in "
                                       r"\(0, 2\]"):
        check_sweep(load_sweep(_write(tmp_path, bad)), params, _validate)
    with pytest.raises(BmiError, match="arm 'typo': override 'pretrain.iteration=1'"):
        check_sweep(load_sweep(_write(tmp_path, dict(SWEEP, arms={
            "typo": ["pretrain.iteration=1"]}))), params, _validate)


DECODER = ["--only", "decoded", "--only", "training", "--only", "loss"]
COMMITTED_BLOCKS = [  # sweep, block, its data in docs/data (docs/<page>-<block>.json: the
    # block is in docs/<page>.md), options
    ("terminations", "terminations", "results-terminations.json", []),
    ("finetune_alone", "finetune alone: kick_official", "results-finetune-kick-official.json",
     ["--table1", "kick_official"]),
    ("finetune_alone", "finetune alone: kick_frozen_bn",
     "results-finetune-kick-frozen-bn.json", ["--table1", "kick_frozen_bn"]),
    ("finetune_alone", "finetune alone: decoder", "results-finetune-alone-decoder.json",
     DECODER),
    ("finetune_alone", "finetune alone: drift", "results-finetune-alone-drift.json",
     ["--only", "drift"]),
    ("finetune_alone", "finetune alone: kick_frozen_bn_slow",
     "results-finetune-kick-frozen-bn-slow.json", ["--table1", "kick_frozen_bn_slow"]),
    ("finetune_alone", "finetune alone: slow decoder",
     "results-finetune-kick-frozen-bn-slow-decoder.json",
     ["--only", "decoded_bmi", "--only", "training", "--only", "decoder drift"]),
    ("finetune_seeds", "table1 seeds", "results-table1-seeds.json",
     ["--table1", "all13_official"]),
    ("finetune_seeds", "finetune seeds: all13_frozen_bn",
     "results-finetune-all13-frozen-bn.json", ["--table1", "all13_frozen_bn"]),
    ("finetune_seeds", "finetune seeds: decoder", "results-finetune-seeds-decoder.json",
     DECODER),
    ("finetune_seeds", "finetune seeds: drift", "results-finetune-seeds-drift.json",
     ["--only", "drift"]),
    ("finetune_levers", "finetune levers", "results-finetune-levers.json",
     ["--only", "kick % (episode)", "--only", "kick survival", "--only", "jump % (episode)",
      "--only", "decoded_bmi", "--only", "drift (motion)"]),
    ("finetune_levers", "finetune levers: drift", "results-finetune-levers-drift.json",
     ["--only", "drift at", "--only", "decoder loss", "--only", "training"]),
    ("ablation", "ablation", "results-ablation.json", [])]


@pytest.mark.parametrize(("sweep", "block", "data", "options"), COMMITTED_BLOCKS)
def test_the_committed_sweep_block_renders_its_data(sweep: str, block: str, data: str,
                                                    options: list[str]) -> None:
    doc = "results.md" if data.startswith("results-") else f"{data.split('-')[0]}.md"
    proc = subprocess.run([sys.executable, str(ROOT / "tools/experiments.py"), "table",
                           str(ROOT / f"sweeps/{sweep}.yaml"), "--results",
                           str(ROOT / "docs/data" / data), "--markdown",
                           str(ROOT / "docs" / doc), "--block", block, "--check",
                           *options],
                          capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr


def _table1_rev(name: str, tables: dict[str, dict[str, float]]) -> dict:
    return {"name": name, "rev": f"rev-{name}", "data": {"metrics": {
        f"artifacts/evaluate/{policy}/metrics.json": {"data": {"table1": table1}}
        for policy, table1 in tables.items()}}}


def test_table1_over_seeds_by_hand() -> None:
    start = {"kick_time_pct": 40.0, "kick_height": 0.3, "kick_survival": 0.875}
    show = [{"rev": "abc", "experiments": [
        {"revs": [_table1_rev("official-s0", {
            "scae": start, "bmi": {"kick_time_pct": 10.0, "kick_height": 0.2},
            "control": {"kick_time_pct": 30.0}})]},
        {"revs": [_table1_rev("official-s1", {
            "scae": start, "bmi": {"kick_time_pct": 20.0, "kick_height": 0.25}})]},
        {"revs": [_table1_rev("official-s2", {
            "scae": start, "bmi": {"kick_time_pct": 45.0, "kick_height": 0.3}})]}]}]
    policies = ("fld", "scae", "control", "bmi", "bmi_scae_refs")
    seeds = collect(show, table1_columns(policies))["official"]
    assert seeds[1]["bmi|kick_height_m"] == 0.25 and seeds[1]["control|kick_time_pct"] is None
    rows = table1_rows(seeds, {"scae": {"kick_time_pct": 61.2, "kick_height_m": 0.152},
                               "bmi": {"kick_time_pct": 71.3}}, policies)
    header = table1_header()
    assert header[:4] == ["policy", "seeds", "kick_time_pct", "kick_height_m"]
    assert header[-3:] == ["paper_kick_time_pct", "paper_kick_height_m",
                           "paper_jump_time_pct"]
    by_policy = {row[0]: dict(zip(header, row, strict=True)) for row in rows}
    assert list(by_policy) == ["scae", "control", "bmi"]  # Table 1's order; fld never ran
    # the start is one policy in every experiment: one figure, not a range
    assert by_policy["scae"]["seeds"] == "0, 1, 2"
    assert by_policy["scae"]["kick_time_pct"] == "40.0"
    assert by_policy["scae"]["kick_survival"] == "0.88"
    assert by_policy["scae"]["paper_kick_time_pct"] == "61.2"
    assert by_policy["scae"]["paper_jump_time_pct"] == ""
    # (10 + 20 + 45) / 3 = 25.0; heights (0.2 + 0.25 + 0.3) / 3 = 0.25
    assert by_policy["bmi"]["kick_time_pct"] == "25.0 [10.0, 45.0]"
    assert by_policy["bmi"]["kick_height_m"] == "0.250 [0.200, 0.300]"
    assert by_policy["bmi"]["jump_time_pct"] == "-"
    assert by_policy["control"]["seeds"] == "0"  # only seed 0 evaluated it


def test_only_keeps_the_columns_that_name_a_text_in_their_order() -> None:
    columns = COLUMN_SETS["finetune"]
    kept = only_columns(columns, ["drift at", "training"])
    assert list(kept) == ["bmi training episode length, last",
                          "control training episode length, last",
                          *(f"drift at {k} (motion)" for k in (10, 20, 30, 40, 50))]
    assert kept["control training episode length, last"][0] == (
        "artifacts/finetune/control/summary.json")
    assert only_columns(columns, []) is columns
    with pytest.raises(BmiError, match="no column contains 'nope'; the columns: scae kick"):
        only_columns(columns, ["drift", "nope"])


def test_table1_keeps_the_policies_the_sweep_evaluates(tmp_path: Path) -> None:
    policies = ("fld", "scae", "control", "bmi", "bmi_scae_refs")
    one = load_sweep(_write(tmp_path, SWEEP))
    assert evaluated_policies(one, policies) == ("scae",)
    several = load_sweep(_write(tmp_path, SWEEP | {
        "target": ["evaluate@bmi", "finetune@bmi", "evaluate@scae", "evaluate@other"]}))
    assert evaluated_policies(several, policies) == ("scae", "bmi")  # in Table 1's order
    whole = load_sweep(_write(tmp_path, SWEEP | {"target": ["train_latent", "evaluate"]}))
    assert evaluated_policies(whole, policies) == policies


def test_the_tool_writes_table1_over_seeds(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    import importlib.util

    spec = importlib.util.spec_from_file_location("experiments_tool",
                                                  ROOT / "tools/experiments.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    # every experiment also holds fld's metrics, unchanged from the commit it started
    # from: the sweep does not reproduce evaluate@fld, so fld is not its policy
    fld = {"kick_time_pct": 5.0}
    show = [{"rev": "abc", "experiments": [
        {"revs": [_table1_rev("base-s0", {"bmi": {"kick_time_pct": 10.0}, "fld": fld})]},
        {"revs": [_table1_rev("base-s1", {"bmi": {"kick_time_pct": 30.0}, "fld": fld})]}]}]
    (tmp_path / "show.json").write_text(json.dumps(show))
    sweep = _write(tmp_path, SWEEP | {"target": ["evaluate@scae", "evaluate@bmi"]})
    argv = ["table", str(sweep), "--show-json", str(tmp_path / "show.json")]
    assert tool.main([*argv, "--table1", "base"]) == 0
    out = capsys.readouterr().out
    assert "Arm `base`, mean [min, max] over its `pretrain.seed` seeds" in out
    assert "| bmi | 0, 1 | 20.0 [10.0, 30.0] | - |" in out and "71.3 |" in out
    assert "| fld |" not in out
    assert tool.main([*argv, "--table1", "residual"]) == 1  # an arm without experiments
    assert "no experiment named residual-s<seed> has Table 1 results" in capsys.readouterr().err
    assert tool.main([*argv, "--table1", "nope"]) == 1
    assert "no arm 'nope' in the sweep" in capsys.readouterr().err
