"""Plant one-line bugs in the code, one at a time, and check that the fast tests catch each.

    python tools/planted_bugs.py                 # every bug in tools/planted_bugs.json
    python tools/planted_bugs.py --only env-push-sets roll-fell

Each entry of the list names a file, a line of it (``old``, found exactly once) and the
plausible wrong version (``new``): a sign, a slice, a missing reset, a threshold off by
one. The bugs are planted in a temporary git worktree of HEAD (the checkout is never
touched); for each, the fast tests of the packages that decide numbers run until their
first failure. A bug no test catches is a survivor: the JSON summary on stdout lists
them, and the exit status is 1 while there are any. About 20 s a bug on 2 cores.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TESTS = ["tests/env", "tests/eval", "tests/rl", "tests/latent", "tests/sim", "tests/retarget",
         "tests/pipeline/test_stage_rules.py"]
SKIP = ["tests/pipeline/test_lock_current.py"]  # any code change makes the lock stale


def load(path: Path) -> list[dict[str, str]]:
    """The planted bugs: ``id``, ``file``, ``old``, ``new`` each."""
    bugs = json.loads(path.read_text())
    ids = [b["id"] for b in bugs]
    if len(set(ids)) != len(ids):
        raise SystemExit(f"{path}: duplicate ids")
    return bugs


def plant(tree: Path, bug: dict[str, str]) -> str:
    """Write ``bug`` into ``tree``; returns the file's original text."""
    path = tree / bug["file"]
    text = path.read_text()
    if text.count(bug["old"]) != 1:
        raise SystemExit(f"{bug['id']}: its line occurs {text.count(bug['old'])} times in "
                         f"{bug['file']} (expected once): update tools/planted_bugs.json")
    path.write_text(text.replace(bug["old"], bug["new"]))
    return text


SHARED_INPUTS = {"BMI_DATA_SOURCE": ROOT.parent / "shared/datasets/fld_mit_humanoid",
                 "BMI_MOCAP_SOURCE": ROOT.parent / "shared/mocap/deepmimic"}
"""The tests' inputs beside this checkout: the temporary worktree has no ../shared."""


def caught(tree: Path, tests: list[str]) -> tuple[bool, str]:
    """Whether the fast tests fail in ``tree``, and the first failing test."""
    shared = {k: str(v) for k, v in SHARED_INPUTS.items() if v.is_dir() and k not in os.environ}
    env = {**os.environ, **shared, "PYTHONPATH": str(tree)}
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-m", "not slow",
                           "-p", "no:cacheprovider", *(f"--ignore={s}" for s in SKIP), *tests],
                          cwd=tree, env=env, capture_output=True, text=True)
    first = next((line.split()[1] for line in proc.stdout.splitlines()
                  if line.startswith("FAILED")), "")
    return proc.returncode != 0, first


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--list", type=Path, default=ROOT / "tools/planted_bugs.json")
    p.add_argument("--only", nargs="*", help="these ids only")
    args = p.parse_args(argv)
    bugs = load(args.list)
    unknown = sorted(set(args.only or ()) - {b["id"] for b in bugs})
    if unknown:
        p.error(f"no planted bug {', '.join(unknown)} in {args.list}")
    bugs = [b for b in bugs if not args.only or b["id"] in args.only]
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "tree"
        subprocess.run(["git", "worktree", "add", "--detach", "-q", str(tree), "HEAD"],
                       cwd=ROOT, check=True)
        results = []
        try:
            for bug in bugs:
                start = time.perf_counter()
                original = plant(tree, bug)
                try:
                    hit, by = caught(tree, TESTS)
                finally:
                    (tree / bug["file"]).write_text(original)
                results.append({"id": bug["id"], "caught": hit, "by": by,
                                "s": round(time.perf_counter() - start)})
                print(f"{'caught  ' if hit else 'SURVIVED'} {bug['id']} {by}", file=sys.stderr,
                      flush=True)
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=ROOT,
                           check=False)
    survivors = [r["id"] for r in results if not r["caught"]]
    print(json.dumps({"planted": len(results), "caught": len(results) - len(survivors),
                      "survivors": survivors, "results": results}, indent=1))
    raise SystemExit(1 if survivors else 0)


if __name__ == "__main__":
    main()
