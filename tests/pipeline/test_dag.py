"""The DVC pipeline on the smoke profile, in a temporary copy of the repository.

Checks that stages rerun exactly when what they depend on changes, and that bad
parameters stop a stage with one clear line and no artifact.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
import yaml
from mcap.reader import make_reader

from bmi.eval.tables import table_markdown
from tests.conftest import ROOT, profile_text

# one xdist group: the tests share the module's repository and run in order, on one worker
# (bin/test runs pytest-xdist with --dist loadgroup)
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("dag")]

ALL_STAGES = {"fetch", "fetch_mocap", "retarget", "prepare", "train_latent@fld",
              "train_latent@scae", "build_buffer@fld", "build_buffer@scae", "pretrain@fld",
              "pretrain@scae", "finetune@bmi", "finetune@control",
              "evaluate@fld", "evaluate@scae", "evaluate@control", "evaluate@bmi",
              "evaluate@bmi_scae_refs", "report"}
EVALUATION = {"evaluate@fld", "evaluate@scae", "evaluate@control", "evaluate@bmi",
              "evaluate@bmi_scae_refs", "report"}
FINETUNE = {"finetune@bmi", "finetune@control"}
POLICIES = {"fld": "pretrain/fld", "scae": "pretrain/scae",
            "control": "finetune/control", "bmi": "finetune/bmi",
            "bmi_scae_refs": "finetune/bmi"}


def _env(repo: Path) -> dict[str, str]:
    """The environment of a command in the copied ``repo``: its stages import the copy's
    own ``bmi`` (not the one the test's environment installed, which may be another
    checkout's)."""
    bin_dir = str(Path(sys.executable).parent)
    return {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ['PATH']}",
            "DVC_NO_ANALYTICS": "1", "PYTHONPATH": str(repo), "GIT_AUTHOR_NAME": "t",
            "GIT_AUTHOR_EMAIL": "t@t", "GIT_COMMITTER_NAME": "t", "GIT_COMMITTER_EMAIL": "t@t"}


def _sh(repo: Path, *cmd: str, check: bool = True) -> subprocess.CompletedProcess:
    proc = subprocess.run(cmd, cwd=repo, capture_output=True, text=True, env=_env(repo))
    if check and proc.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} failed:\n{proc.stdout}\n{proc.stderr}")
    return proc


def _repro(repo: Path) -> set[str]:
    out = _sh(repo, "dvc", "repro").stdout
    return set(re.findall(r"Running stage '([^']+)'", out))


def _edit(repo: Path, section: str, key: str, value: object) -> None:
    path = repo / "params.yaml"
    params = yaml.safe_load(path.read_text())
    node = params[section]
    *parents, last = key.split(".")
    for k in parents:
        node = node[k]
    node[last] = value
    path.write_text(yaml.safe_dump(params, sort_keys=False))


def copy_repository(dest: Path) -> Path:
    """The working tree's tracked and untracked files (not ignored) copied to ``dest``."""
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT,
                           capture_output=True, text=True, check=True).stdout.split("\n")
    for name in filter(None, files):
        src = ROOT / name
        if src.is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / name)
    return dest


@pytest.fixture(scope="module")
def repo(tmp_path_factory) -> Path:
    """The working tree's tracked and untracked files, as a fresh git + DVC repository."""
    dest = copy_repository(tmp_path_factory.mktemp("clone") / "repo")
    (dest / "params.yaml").write_text(profile_text("smoke"))
    _sh(dest, "git", "init", "-q")
    _sh(dest, "git", "add", "-A")
    _sh(dest, "git", "commit", "-qm", "smoke")
    return dest


def test_full_dag_then_noop(repo: Path) -> None:
    assert _repro(repo) == ALL_STAGES
    for variant in ("fld", "scae"):
        assert (repo / f"artifacts/train_latent/{variant}/model.pt").is_file()
        for name in ("buffer.pt", "unseen.pt", "stats.json", "phase_circles.png",
                     "latent_manifold.png"):
            assert (repo / f"artifacts/build_buffer/{variant}" / name).is_file()
        for name in ("policy.pt", "summary.json", "config.yaml"):
            assert (repo / f"artifacts/pretrain/{variant}" / name).is_file()
    for run in ("bmi", "control"):
        for name in ("policy.pt", "model.pt", "summary.json",
                     "live/plots/metrics/decoder/motion.tsv",
                     "live/plots/metrics/drift/kick/kick_time_pct.tsv"):
            assert (repo / "artifacts/finetune" / run / name).is_file()
    for policy, stage in POLICIES.items():
        folder = repo / "artifacts/evaluate" / policy
        metrics = json.loads((folder / "metrics.json").read_text())
        assert len(metrics["motions"]) == 13 and "table1" in metrics
        assert metrics["unseen"] == {}  # the smoke profile retargets no clip
        trained = torch.load(repo / f"artifacts/{stage}/policy.pt", weights_only=True)
        # evaluation holds the trained thresholds fixed: base, feet, hands
        saved = trained["env_state"]["curriculum"]["threshold"]
        assert list(metrics["tracking_height_threshold"].values()) == pytest.approx(
            [saved[0], saved[1], saved[3]])
        files = sorted((folder / "mcap").glob("*.mcap"))
        assert len(files) == 13
        for path in files:
            with open(path, "rb") as f:
                reader = make_reader(f, validate_crcs=True)
                summary = reader.get_summary()
                counts = {summary.channels[c].topic: n for c, n in
                          summary.statistics.channel_message_counts.items()}
                steps = int(next(m.metadata for m in reader.iter_metadata())["steps"])
                assert sum(1 for _ in reader.iter_messages(topics=["/tf"])) == steps
            assert counts["/robot/state"] == counts["/tf"] == steps and counts["/scene"] == 1
            assert {"foxglove.FrameTransforms", "foxglove.SceneUpdate"} <= {
                s.name for s in summary.schemas.values()}
        assert (folder / "csv/per_motion.csv").is_file()
        assert (folder / "csv/unseen.csv").read_text().strip() == "motion"  # no row
    table = (repo / "artifacts/report/table1.csv").read_text().splitlines()
    assert table[0].startswith("policy,") and [r.split(",")[0] for r in table[1:]] == [
        "reference", "decoded_fld", "decoded_scae", "decoded_bmi", "fld", "scae",
        "control", "bmi", "bmi_scae_refs"]
    assert "kick_time_episode_pct" in table[0] and "kick_survival" in table[0]
    for name in ("table1", "motions", "fidelity", "unseen"):  # each .md: its .json rendered
        data = json.loads((repo / f"artifacts/report/{name}.json").read_text())
        assert (repo / f"artifacts/report/{name}.md").read_text() == table_markdown(data)
    assert json.loads((repo / "artifacts/report/table1.json").read_text())["columns"] == \
        table[0].split(",")
    results = (repo / "artifacts/report/results.md").read_text()  # what docs/results.md splices
    assert "**Latent models**" in results and "**Retargeted clips**" in results
    assert table_markdown(json.loads((repo / "artifacts/report/table1.json").read_text()),
                          heading=False).rstrip() in results
    fidelity = (repo / "artifacts/report/fidelity.csv").read_text().splitlines()
    assert fidelity[0] == ("motion,source,leg_amplitude,leg_amplitude_ratio,kick_foot_peak_m,"
                           "kick_time_pct,jump_time_pct")
    assert len(fidelity) == 1 + 13 * 10  # dataset, replayed, 3 decoded, 5 policies per motion
    unseen = (repo / "artifacts/report/unseen.csv").read_text().splitlines()
    assert unseen[0].startswith("policy,motion,survival_rate,") and len(unseen) == 1
    for variant in ("fld", "scae"):
        metrics = json.loads((repo / f"artifacts/train_latent/{variant}/metrics.json")
                             .read_text())
        assert {"decoded_kick_time_ratio", "decoded_kick_height_ratio",
                "decoded_jump_time_ratio"} <= set(metrics)
    assert _repro(repo) == set()
    status = _sh(repo, "dvc", "status").stdout
    assert "up to date" in status


def test_scae_beta_reruns_only_the_scae_branch(repo: Path) -> None:
    _repro(repo)
    _edit(repo, "train_latent", "variants.scae.beta", 0.5)
    assert _repro(repo) == {"train_latent@scae", "build_buffer@scae", "pretrain@scae",
                            *FINETUNE, *EVALUATION} - {"evaluate@fld"}


def test_pretrain_key_reruns_both_policies_and_finetune(repo: Path) -> None:
    _repro(repo)
    _edit(repo, "pretrain", "ppo.entropy_coef", 0.005)
    assert _repro(repo) == {"pretrain@fld", "pretrain@scae"} | FINETUNE | EVALUATION


def test_finetune_key_reruns_finetune_its_evaluation_and_report(repo: Path) -> None:
    _repro(repo)
    _edit(repo, "finetune", "beta", 100.0)
    assert _repro(repo) == FINETUNE | EVALUATION - {"evaluate@fld", "evaluate@scae"}
    summary = yaml.safe_load((repo / "artifacts/finetune/bmi/summary.json").read_text())
    assert summary["decoder_changed"] is True and summary["encoder_changed"] is False


def test_prepare_param_reruns_everything_downstream(repo: Path) -> None:
    _repro(repo)
    _edit(repo, "prepare", "std_eps", 2.0e-6)
    assert _repro(repo) == ALL_STAGES - {"fetch", "fetch_mocap", "retarget"}


def test_plots_render_both_variants(repo: Path) -> None:
    _repro(repo)
    out = _sh(repo, "dvc", "plots", "show", "--json").stdout
    assert "fld/live/plots/metrics/eval/latent_error.tsv" in out
    assert "scae/live/plots/metrics/eval/latent_error.tsv" in out


@pytest.mark.parametrize(("section", "key", "value", "message"), [
    ("train_latent", "learning_rate", -1.0,
     "params key 'train_latent.learning_rate' must be > 0, got -1.0 (Adam's learning rate)"),
    ("train_latent", "lr", 1.0, "unknown params key 'train_latent.lr'"),
])
def test_bad_params_stop_with_one_line(repo: Path, section: str, key: str, value: object,
                                       message: str) -> None:
    _repro(repo)
    saved = (repo / "params.yaml").read_text()
    model = repo / "artifacts/train_latent/scae/model.pt"
    try:
        _edit(repo, section, key, value)
        _edit(repo, "train_latent", "variants.scae.beta", 0.25)  # force a rerun
        proc = _sh(repo, "python", "pipeline/train_latent.py", "--variant", "scae",
                   "--prepared", "artifacts/prepare/train", "--out",
                   "artifacts/train_latent/scae",
                   check=False)
        assert proc.returncode == 2
        assert proc.stderr.strip() == f"error: params.yaml: {message}"
        assert "Traceback" not in proc.stderr
        assert not list(model.parent.glob(".*.part"))
    finally:
        (repo / "params.yaml").write_text(saved)


def test_missing_params_key_fails_the_repro(repo: Path) -> None:
    saved = (repo / "params.yaml").read_text()
    params = yaml.safe_load(saved)
    del params["build_buffer"]["stride"]
    (repo / "params.yaml").write_text(yaml.safe_dump(params))
    try:
        proc = _sh(repo, "dvc", "repro", "build_buffer@fld", "--force", "--single-item",
                   check=False)
        assert proc.returncode != 0
        assert "error: params.yaml: missing params key 'build_buffer.stride'" in proc.stdout \
            + proc.stderr
        assert "Traceback" not in proc.stdout + proc.stderr
    finally:
        (repo / "params.yaml").write_text(saved)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_interrupted_pretrain_then_repro_completes(repo: Path, sig: signal.Signals) -> None:
    """Kill `dvc repro` mid-pretrain (the whole process group): no output is taken as
    done, and a plain `dvc repro` afterwards resumes from the checkpoint and finishes.
    Afterwards params.yaml, dvc.lock and the outputs are put back as they were (from the
    cache), so that the next test finds the pipeline up to date."""
    _repro(repo)
    saved = (repo / "params.yaml").read_text()
    lock = (repo / "dvc.lock").read_text()
    checkpoints = repo / "artifacts/checkpoints/pretrain_scae"
    try:
        _edit(repo, "pretrain", "iterations", 400)
        _edit(repo, "pretrain", "checkpoint_interval", 2)
        before = {p.name for p in checkpoints.glob("iter_*.pt")}
        proc = subprocess.Popen(["dvc", "repro", "pretrain@scae"], cwd=repo, env=_env(repo),
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                start_new_session=True)
        end = time.monotonic() + 120
        while not {p.name for p in checkpoints.glob("iter_*.pt")} - before:
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < end, "no new checkpoint"
            time.sleep(0.1)
        os.killpg(proc.pid, sig)
        proc.communicate(timeout=60)
        assert not (repo / "artifacts/pretrain/scae/policy.pt").exists()
        assert "pretrain@scae" in _sh(repo, "dvc", "status").stdout
        last = max(int(p.stem.split("_")[1]) for p in checkpoints.glob("iter_*.pt"))
        _edit(repo, "pretrain", "iterations", last + 2)  # finish soon, from the checkpoint
        out = _sh(repo, "dvc", "repro", "pretrain@scae").stdout
        assert "resuming from" in out, out
        assert (repo / "artifacts/pretrain/scae/policy.pt").is_file()
        assert "pretrain@scae" not in _sh(repo, "dvc", "status", "pretrain@scae").stdout
    finally:
        (repo / "params.yaml").write_text(saved)
        (repo / "dvc.lock").write_text(lock)
        _sh(repo, "dvc", "checkout", "--force")
    assert _repro(repo) == set()


def test_push_then_pull_in_a_second_clone_gives_identical_files(repo: Path,
                                                                tmp_path: Path) -> None:
    _repro(repo)
    remote = tmp_path / "remote"
    _sh(repo, "dvc", "remote", "add", "--local", "-f", "-d", "local", str(remote))
    _sh(repo, "git", "add", "-A")
    _sh(repo, "git", "commit", "-qm", "lock", check=False)
    _sh(repo, "dvc", "push")
    clone = tmp_path / "clone"
    _sh(tmp_path, "git", "clone", "-q", str(repo), str(clone))
    _sh(clone, "dvc", "remote", "add", "--local", "-f", "-d", "local", str(remote))
    _sh(clone, "dvc", "pull", "report", "evaluate@bmi")
    for rel in ("artifacts/report/table1.csv", "artifacts/report/table1.md",
                "artifacts/evaluate/bmi/mcap/kick.mcap"):
        assert (clone / rel).read_bytes() == (repo / rel).read_bytes(), rel
    assert not (clone / "artifacts/pretrain").exists()  # nothing else came, nothing ran
    metrics = _sh(clone, "dvc", "metrics", "show", "artifacts/evaluate/bmi/metrics.json").stdout
    assert "survival_rate" in metrics


def test_queued_sweep_runs_in_workers_and_compares(repo: Path) -> None:
    """The README's sweep: queue two values, run them with a worker, compare. An
    evaluation key is swept, so each experiment reruns exactly the evaluations and the
    report (what an edit of it in the workspace reruns)."""
    _repro(repo)
    _sh(repo, "git", "add", "-A")
    _sh(repo, "git", "commit", "-qm", "before the sweep", check=False)
    _sh(repo, "dvc", "exp", "run", "--queue", "-S", "evaluate.episodes_per_motion=1,3")
    _sh(repo, "dvc", "queue", "start", "-j", "1")
    end = time.monotonic() + 600
    while True:
        status = _sh(repo, "dvc", "queue", "status").stdout
        if "Queued" not in status and "Running" not in status:
            break
        assert time.monotonic() < end, status
        time.sleep(2)
    assert status.count("Success") == 2, status
    for line in status.splitlines():
        if "Success" in line:
            log = _sh(repo, "dvc", "queue", "logs", line.split()[0]).stdout
            assert set(re.findall(r"Running stage '([^']+)'", log)) == EVALUATION, log
    shown = json.loads(_sh(repo, "dvc", "exp", "show", "--json").stdout)
    values = set()
    for commit in shown:
        for exp in commit.get("experiments") or []:
            for run in exp.get("revs", []):
                params = run["data"]["params"]["params.yaml"]["data"]
                values.add(params["evaluate"]["episodes_per_motion"])
    assert {1, 3} <= values
    _sh(repo, "dvc", "queue", "stop")
