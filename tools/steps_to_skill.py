"""Steps to skill: evaluate every kept checkpoint of a pretraining (``bmi.eval.skill_curve``)
and write its table, its curve and the step counts at which the kick, the jump and the
spin kick first reached half of their decoded references' whole-episode time.

    python pipeline/pretrain.py --params P --variant scae --model M --buffer B \\
        --out /tmp/long/out --checkpoints /tmp/long/ckpt --keep-every 500
    python tools/steps_to_skill.py --checkpoints /tmp/long/ckpt --params P --model M \\
        --buffer B --prepared artifacts/prepare/train --out /tmp/long/skill \\
        [--markdown docs/results.md]      # the table into its "steps to skill" block
    python tools/steps_to_skill.py --rows /tmp/long/skill/steps_to_skill.json --out ...
    python tools/steps_to_skill.py --check --rows docs/data/steps_to_skill.json \
        --markdown docs/results.md        # exit 1 unless the block renders those rows

A run on one motion (every other motion's draw weight 0) evaluates that motion only and
names its block: ``--motions jump --block "steps to skill: jump alone"`` (its table has
the jump's columns; ``--skills`` picks them otherwise; the rows' JSON keeps both).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from bmi.errors import BmiError
from bmi.markdown import table

BLOCK = "steps to skill"
SHARE = 0.5


def _evaluate(args: argparse.Namespace) -> tuple[list[dict[str, float]], list[str]]:
    from bmi.config import EnvConfig, EvaluateConfig, PretrainConfig, load_section
    from bmi.data.prepared_dataset import PreparedDataset
    from bmi.eval.skill_curve import evaluate_checkpoints, select_motions
    from bmi.latent.buffer import LatentBuffer
    from bmi.latent.checkpoint import load_latent_model

    env_cfg = load_section(EnvConfig, args.params, "env")
    cfg = load_section(EvaluateConfig, args.params, "evaluate")
    pre = load_section(PretrainConfig, args.params, "pretrain")
    data = PreparedDataset.load(args.prepared)
    if args.motions:
        data = select_motions(data, args.motions)
    buffer = LatentBuffer.load(args.buffer)
    rows = evaluate_checkpoints(args.checkpoints, env_cfg, cfg, pre,
                                load_latent_model(args.model), buffer, data)
    return rows, [m for m in data.motion_names if m in buffer.motion_names]


NAMES = {"kick": "kick", "jump": "jump", "spinkick": "spin kick"}
SKILL_MOTIONS = {"kick": "kick", "jump": "jump", "spinkick": "spinkick"}
"""The motion each skill is measured on (``bmi.eval.skill_curve.SKILLS``, kept here so that
``--help`` imports no torch)."""


def _pair(row: dict[str, Any], skill: str) -> str:
    mine, ref = row.get(f"{skill}_episode_pct"), row.get(f"decoded_{skill}_pct")
    if mine is None or ref is None or not (math.isfinite(mine) and math.isfinite(ref)):
        return "-"
    return f"{mine:.1f} / {ref:.1f}"


def _value(row: dict[str, Any], key: str) -> str:
    v = row.get(key)
    return "-" if v is None or not math.isfinite(v) else f"{v:.2f}"


def half_way(rows: list[dict[str, Any]], skill: str) -> str | None:
    """The sentence on where ``skill`` first reached ``SHARE`` of its decoded reference's
    whole-episode time; None when no row measured it (a run older than the skill)."""
    from bmi.eval.skill_curve import first_reaching

    mine, ref = f"{skill}_episode_pct", f"decoded_{skill}_pct"
    measured = [r for r in rows if math.isfinite(r.get(mine, math.nan))
                and math.isfinite(r.get(ref, math.nan))]
    if not measured:
        return None
    name, hit, last = NAMES[skill], first_reaching(measured, mine, ref, SHARE), measured[-1]
    time = "jump" if skill == "jump" else "kick"
    if hit:
        return (f"The {name} first reached {SHARE:.0%} of its decoded reference's "
                f"whole-episode {time} time at {hit['env_steps'] / 1e6:.1f}M environment "
                f"steps (iteration {hit['iteration']:.0f}).")
    return (f"The {name} had not reached {SHARE:.0%} of its decoded reference's whole-episode "
            f"{time} time by the end of the run ({last['env_steps'] / 1e6:.1f}M steps: "
            f"{last[mine]:.1f} % against {last[ref]:.1f} %).")


def skills_of(text: str) -> tuple[str, ...]:
    """``--skills``: comma-separated names of ``NAMES``, in their order there."""
    given = [s.strip() for s in text.split(",") if s.strip()]
    unknown = [s for s in given if s not in NAMES]
    if unknown or not given:
        raise BmiError(f"--skills {text!r}: unknown skill {', '.join(unknown) or '(none)'} "
                       f"(valid: {', '.join(NAMES)})")
    return tuple(s for s in NAMES if s in given)


def survival_title(motions: list[str] | None) -> str:
    """The survival column's title: over the evaluated ``motions`` (None: a file written
    before they were kept, which evaluated the 13 trained motions)."""
    if motions is None:
        return "survival, 13 motions"
    return f"survival, {motions[0]}" if len(motions) == 1 else f"survival, {len(motions)} motions"


def render(rows: list[dict[str, Any]], skills: tuple[str, ...] = tuple(NAMES),
           motions: list[str] | None = None) -> str:
    """The Markdown table of ``skills`` (survival over the evaluated ``motions``) and, per
    skill, the sentence on its half-way point."""
    body = [[f"{r['env_steps'] / 1e6:.1f}", f"{r['iteration']:.0f}", f"{r['survival']:.2f}",
             f"{r['mean_time_alive_s']:.1f}", *(_pair(r, s) for s in skills),
             *(_value(r, f"{s}_survival") for s in skills)] for r in rows]
    text = table(["env steps (M)", "iteration", survival_title(motions), "time alive (s)",
                  *(f"{NAMES[s]} % of episode: policy / decoded" for s in skills),
                  *(f"{NAMES[s]} survival" for s in skills)], body)
    said = [s for s in (half_way(rows, skill) for skill in skills) if s]
    return "\n\n".join([text, " ".join(said)])


def _saved(path: Path) -> tuple[list[dict[str, Any]], tuple[str, ...], list[str] | None]:
    """The rows, skills and evaluated motions of a saved ``steps_to_skill.json`` (all
    skills and no motions when it names none: the files written before they were kept)."""
    data = json.loads(path.read_text())
    return data["rows"], tuple(data.get("skills", NAMES)), data.get("motions")


COLORS = {"kick": "C0", "jump": "C1", "spinkick": "C2"}
"""One colour per skill in both panels (the survival over every motion in black)."""


def plot(rows: list[dict[str, Any]], path: Path, skills: tuple[str, ...] = tuple(NAMES),
         motions: list[str] | None = None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from bmi.io import atomic_path

    steps = [r["env_steps"] / 1e6 for r in rows]
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 3.6))
    for skill in skills:
        label, key, ref = NAMES[skill], f"{skill}_episode_pct", f"decoded_{skill}_pct"
        if not any(math.isfinite(r.get(key, math.nan)) for r in rows):
            continue
        left.plot(steps, [r.get(key, math.nan) for r in rows], marker="o",
                  color=COLORS[skill], label=f"{label}: policy")
        left.plot(steps, [r.get(ref, math.nan) for r in rows], ls="--",
                  color=COLORS[skill], label=f"{label}: decoded reference")
    left.set(xlabel="environment steps (M)", ylabel="% of the whole episode")
    left.legend(fontsize=8)
    if motions is None or len(motions) > 1:  # one motion: its skill's own line says it
        right.plot(steps, [r["survival"] for r in rows], marker="o", color="black",
                   label=survival_title(motions).removeprefix("survival, "))
    for skill in skills:
        if any(math.isfinite(r.get(f"{skill}_survival", math.nan)) for r in rows):
            right.plot(steps, [r.get(f"{skill}_survival", math.nan) for r in rows],
                       marker="o", color=COLORS[skill], label=NAMES[skill])
    right.set(xlabel="environment steps (M)", ylabel="survival", ylim=(0, 1.05))
    right.legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)


def _split_block(path: Path, block: str) -> tuple[str, str, str]:
    """``path``'s text before the block (with its begin marker), inside it, and after it
    (from its end marker)."""
    begin, end = f"<!-- {block}: begin (generated by tools/steps_to_skill.py) -->", \
        f"<!-- {block}: end -->"
    text = path.read_text()
    if begin not in text or end not in text:
        raise BmiError(f"{path}: no block '{begin}' ... '{end}'")
    head, rest = text.split(begin, 1)
    inside, tail = rest.split(end, 1)
    return head + begin, inside, end + tail


def _write_block(path: Path, block: str, body: str) -> None:
    from bmi.io import atomic_path

    head, _, tail = _split_block(path, block)
    with atomic_path(path) as tmp:
        tmp.write_text(f"{head}\n{body}\n{tail}")


def _block_is_current(path: Path, block: str, body: str) -> bool:
    return _split_block(path, block)[1] == f"\n{body}\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--checkpoints", type=Path, help="a pretraining's kept iter_<k>.pt")
    p.add_argument("--params", type=Path, default=Path("params.yaml"))
    p.add_argument("--model", type=Path, help="its latent model")
    p.add_argument("--buffer", type=Path, help="its latent buffer")
    p.add_argument("--prepared", type=Path, help="the trained motions' prepared folder")
    p.add_argument("--rows", type=Path, help="render a saved steps_to_skill.json instead")
    p.add_argument("--out", type=Path, help="folder for the JSON and PNG")
    p.add_argument("--markdown", type=Path, help="write the table into this file's block")
    p.add_argument("--check", action="store_true",
                   help="exit 1 unless the --markdown block is the rendering of --rows")
    p.add_argument("--block", default=BLOCK,
                   help=f"the --markdown block's name (default: {BLOCK!r})")
    p.add_argument("--motions", type=lambda t: [m for m in t.split(",") if m],
                   help="evaluate these motions only (comma-separated; default: every "
                        "trained motion), e.g. the one a one-motion run was trained on")
    p.add_argument("--skills", help=f"comma-separated skills of the table (default: "
                   f"{','.join(NAMES)}; a saved --rows file keeps its own)")
    args = p.parse_args(argv)
    if args.check != (args.out is None):
        p.error("give --out (or --check with --rows and --markdown)")
    if args.check and not (args.rows and args.markdown):
        p.error("--check takes --rows and --markdown")
    try:
        given = skills_of(args.skills) if args.skills else None
        if args.check:
            if _block_is_current(args.markdown, args.block, render(*_saved(args.rows))):
                return 0
            print(f"{args.markdown}: the {args.block} block differs from {args.rows}: "
                  "regenerate it with tools/steps_to_skill.py --rows", file=sys.stderr)
            return 1
        if args.rows:
            rows, saved, motions = _saved(args.rows)
            skills = given or saved
        else:
            missing = [k for k in ("checkpoints", "model", "buffer", "prepared")
                       if getattr(args, k) is None]
            if missing:
                raise BmiError(f"--{missing[0]} is needed (or --rows)")
            rows, motions = _evaluate(args)
            skills = given or (tuple(s for s in NAMES if SKILL_MOTIONS[s] in motions)
                               if args.motions else tuple(NAMES))
        from bmi.io import write_json

        args.out.mkdir(parents=True, exist_ok=True)
        saved_data: dict[str, Any] = {"rows": rows, "skills": list(skills)}
        if motions is not None:
            saved_data["motions"] = motions
        write_json(args.out / "steps_to_skill.json", saved_data)
        plot(rows, args.out / "steps_to_skill.png", skills, motions)
        text = render(rows, skills, motions)
        if args.markdown:
            _write_block(args.markdown, args.block, text)
        print(text)
        return 0
    except (BmiError, OSError, KeyError, json.JSONDecodeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
