"""The ``bmi`` command: profiles, data checks, kinematic replay.

    bmi profile list
    bmi profile apply NAME        # the default with profiles/NAME.yaml's overrides -> params.yaml
    bmi profile describe          # every params key: its bounds and one-line description
    bmi data check PATH...        # the checks prepare runs, on any motion files
    bmi retarget CLIP.txt --out FILE.pt  # a DeepMimic clip onto the robot, dataset format
    bmi view motion NAME          # replay a dataset motion (viewer, or GIF + PNG headless)
    bmi view retarget CLIP        # a retargeted clip beside the human's skeleton
    bmi view latent --motion NAME # replay a decoded latent sample of that motion
    bmi view motions              # the latent buffers' motions: trained, then unseen
    bmi view live FILE.mcap       # stream an evaluation rollout live to the Foxglove app
    bmi export POLICY_DIR --out DIR   # a trained policy and its motion generator as ONNX
    bmi play --onnx DIR --motion NAME # the exported controller in MuJoCo, without torch
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from bmi.errors import BmiError
from bmi.profiles import DEFAULT_PARAMS


def _profile(args: argparse.Namespace) -> int:
    folder = Path(args.profiles)
    if args.action == "describe":
        from bmi.config import describe

        rows = describe()
        width = max(len(key) for key, _, _ in rows)
        for key, bounds, doc in rows:
            print(f"{key:{width}s}  {doc}" + (f" [{bounds}]" if bounds else ""))
        return 0
    if args.action == "list":
        import textwrap

        from bmi.profiles import description

        for path in sorted(folder.glob("*.yaml")):
            print(textwrap.fill(description(path), width=92, initial_indent=f"{path.stem:8s} ",
                                subsequent_indent=" " * 9))
        return 0
    source = folder / f"{args.name}.yaml"
    if not source.is_file():
        names = ", ".join(sorted(p.stem for p in folder.glob("*.yaml")))
        raise BmiError(f"{source}: no such profile (available: {names})")
    from bmi.profiles import apply_text

    text = apply_text(DEFAULT_PARAMS.read_text(), source)  # merged and validated
    target = Path(args.params)
    partial = target.with_name(target.name + ".partial")
    partial.write_text(text)
    partial.replace(target)
    print(f"{target} <- {DEFAULT_PARAMS.name} with {source}'s overrides")
    return 0


DEFAULT_DATASET = "data/raw/fld_mit_humanoid"
RETARGETED_MOTIONS = "artifacts/retarget/motions"


def params_file(given: str | None, what: str) -> Path:
    """``given``, else ./params.yaml, else the packaged default profile (said once)."""
    if given is not None:
        return Path(given)
    if Path("params.yaml").is_file():
        return Path("params.yaml")
    print(f"no params.yaml here: using the default profile's {what} ({DEFAULT_PARAMS})")
    return DEFAULT_PARAMS


def _data_check(args: argparse.Namespace) -> int:
    from bmi.config import PrepareConfig, load_section
    from bmi.data.motion_file import check_files
    from bmi.data.prepare import checks_from

    params = params_file(args.params, "thresholds")
    checks = checks_from(load_section(PrepareConfig, params, "prepare"))
    paths = [Path(p) for p in args.paths]
    problems = check_files(paths, checks)
    for _, message in problems:
        print(f"bad: {message}")
    print(f"{len(paths) - len(problems)} of {len(paths)} motion files passed")
    return 1 if problems else 0


def _clip_path(clip: str, mocap: str) -> Path:
    """A clip given as a file, or by name in the ``mocap`` folder."""
    from bmi.retarget.fetch import clip_filename

    path = Path(clip)
    return path if path.suffix == ".txt" else Path(mocap) / clip_filename(clip)


def _retargeted(args: argparse.Namespace, clip: Path) -> tuple:
    from bmi.config import RetargetConfig, load_section
    from bmi.retarget.character import load_character
    from bmi.retarget.clip import load_clip
    from bmi.retarget.fetch import CHARACTER_FILE
    from bmi.retarget.retarget import retarget_clip
    from bmi.robot.kinematics import load_model

    cfg = load_section(RetargetConfig, params_file(args.params, "retarget section"),
                       "retarget")
    character = load_character(Path(args.character) if args.character
                               else clip.parent / CHARACTER_FILE)
    return cfg, character, retarget_clip(cfg, load_clip(clip, character), character,
                                         load_model())


def _retarget(args: argparse.Namespace) -> int:
    from bmi.config import PrepareConfig, load_section
    from bmi.data.motion_file import validate_motion
    from bmi.data.prepare import checks_from
    from bmi.io import save_tensors
    from bmi.retarget.validation import plausibility
    from bmi.robot.kinematics import load_model

    clip, out = Path(args.clip), Path(args.out)
    cfg, _, r = _retargeted(args, clip)  # type: ignore[misc]
    checks = checks_from(load_section(PrepareConfig, params_file(args.params, "thresholds"),
                                      "prepare"))
    validate_motion(r.motion, out, checks)  # prepare's checks, before anything is written
    save_tensors(out, r.motion)
    p = plausibility(load_model(), r, cfg.dt)
    print(f"{clip} -> {out}: {list(r.motion.shape)}, lowest sole p10 "
          f"{p['lowest_sole_p10_m'] * 100:.1f} cm, min {p['lowest_sole_min_m'] * 100:.1f} cm, "
          f"stance slide max {p['stance_slide_max_m'] * 100:.2f} cm/frame; "
          + ("plausible" if p["ok"] else "NOT plausible (see bmi.retarget.validation)"))
    return 0 if p["ok"] else 1


def _view(args: argparse.Namespace) -> int:
    from bmi.config import PrepareConfig, load_section
    from bmi.data.prepare import checks_from
    from bmi.view import frames, show

    fps = 50.0
    skeleton = None
    if args.what == "motion":
        checks = checks_from(load_section(PrepareConfig, args.params, "prepare"))
        from bmi.data.fetch import motion_filename

        dataset = Path(args.dataset)
        if args.dataset == DEFAULT_DATASET and not (dataset / motion_filename(args.name)
                                                    ).is_file():
            dataset = Path(RETARGETED_MOTIONS)  # a retargeted motion (mocap_<clip>)
        qpos = frames.motion_qpos(dataset, args.name, args.trajectory, checks)
        label = f"{args.name}_{args.trajectory}"
    elif args.what == "retarget":
        from bmi.retarget.view import skeleton_beside

        clip = _clip_path(args.clip, args.mocap)
        _, character, r = _retargeted(args, clip)  # type: ignore[misc]
        qpos = r.qpos
        skeleton = skeleton_beside(r.human, r.qpos, character)
        label = f"retarget_{clip.stem.removeprefix('humanoid3d_')}"
    elif args.what == "policy":
        qpos, skeleton, label, fps = _policy_rollout(args)
    else:
        import torch

        from bmi.latent.buffer import LatentBuffer
        from bmi.latent.checkpoint import load_latent_model
        from bmi.robot.kinematics import load_model

        buffer = LatentBuffer.load(args.buffer)
        if args.row is not None:
            row = args.row
        else:
            _, buffer, rows = frames.find_motion(_buffers(args), args.motion
                                                 or buffer.motion_names[0])
            row = int(rows[torch.randint(len(rows), (1,),
                                         generator=torch.Generator().manual_seed(args.seed))])
        ckpt = load_latent_model(args.model)
        states = frames.latent_states(ckpt, buffer, row, args.seconds, 1.0 / fps)
        qpos = frames.states_to_qpos(load_model(), states, 1.0 / fps)
        label = f"latent_{buffer.motion_names[int(buffer.motion_id[row])]}_row{row}"
    if show.has_display() and not args.headless:
        show.interactive(qpos, fps, skeleton)
        return 0
    out = Path(args.out) if args.out else Path("artifacts/view") / f"{label}.gif"
    _, message = show.headless(qpos, fps, out, args.every, skeleton)
    print(message)
    return 0


def _policy_rollout(args: argparse.Namespace) -> tuple:
    """``bmi view policy``: the robot's poses, its reference as a stick figure beside it,
    a file label and the frame rate."""
    from bmi.config import EnvConfig, EvaluateConfig, PretrainConfig, load_section
    from bmi.eval.beside import body_skeleton, policy_rollout
    from bmi.latent.buffer import LatentBuffer
    from bmi.latent.checkpoint import load_latent_model
    from bmi.rl import checkpoint as ckpt_io
    from bmi.robot.kinematics import load_model

    policy, model, buffer_path = _export_inputs(args)
    params = params_file(args.params, "env and evaluate sections")
    cfg = load_section(EvaluateConfig, params, "evaluate")
    if not 0 <= args.episode < cfg.episodes_per_motion:
        raise BmiError(f"--episode must be in [0, {cfg.episodes_per_motion}) "
                       "(evaluate.episodes_per_motion)")
    buffer = LatentBuffer.load(buffer_path)
    motion = args.motion or buffer.motion_names[0]
    if motion not in buffer.motion_names:
        raise BmiError(f"{buffer_path}: no motion {motion!r} (it has "
                       f"{', '.join(buffer.motion_names)})")
    r = policy_rollout(load_section(EnvConfig, params, "env"), cfg,
                       load_section(PretrainConfig, params, "pretrain"),
                       load_latent_model(model), buffer, ckpt_io.load_policy(policy), policy,
                       motion, args.episode)
    print(f"{policy}: {motion}, buffer row {r.row}, {len(r.qpos)} steps "
          f"({len(r.qpos) * r.dt:.1f} s), {'fell' if r.fell else 'to the time limit'}")
    label = f"policy_{Path(args.policy_dir).name}_{motion}_ep{args.episode}"
    shown = len(r.qpos) if args.seconds is None else max(1, round(args.seconds / r.dt))
    qpos, reference = r.qpos[:shown], r.reference[:shown]
    return qpos, body_skeleton(load_model(), reference, qpos), label, 1.0 / r.dt


def _buffers(args: argparse.Namespace) -> dict:
    """``trained`` and (where its file exists) ``unseen`` latent buffers of ``args``."""
    from bmi.latent.buffer import LatentBuffer

    buffers = {"trained": LatentBuffer.load(args.buffer)}
    unseen = Path(args.unseen_buffer or Path(args.buffer).with_name("unseen.pt"))
    if unseen.is_file():
        buffers["unseen"] = LatentBuffer.load(unseen)
    return buffers


def _motions(args: argparse.Namespace) -> int:
    from bmi.view.frames import motion_listing

    print(motion_listing(_buffers(args)))
    return 0


def _live(args: argparse.Namespace) -> int:
    from bmi.view.live import serve

    serve(Path(args.file), args.port, args.speed, args.loop)
    return 0


def _export_inputs(args: argparse.Namespace) -> tuple[Path, Path, Path]:
    """policy.pt, model.pt, buffer.pt of a policy folder: its own model.pt (a fine-tuning
    run's decoder) or its variant's trained one, and its variant's buffer."""
    folder, artifacts = Path(args.policy_dir), Path(args.artifacts)
    policy = folder / "policy.pt"
    if not policy.is_file():
        raise BmiError(f"{policy}: missing (POLICY_DIR is a pretrain or finetune output "
                       "folder, e.g. artifacts/pretrain/scae)")
    variant = None
    if args.model is None or args.buffer is None:
        try:
            variant = json.loads((folder / "summary.json").read_text())["variant"]
        except (OSError, ValueError, KeyError):
            raise BmiError(f"{folder / 'summary.json'}: no variant recorded: pass --model "
                           "and --buffer") from None
    model = args.model or (folder / "model.pt" if (folder / "model.pt").is_file()
                           else artifacts / f"train_latent/{variant}/model.pt")
    # a fine-tuning run (variant "bmi") starts from SCAE's model, its encoder unchanged
    buffer = args.buffer or artifacts / "build_buffer/{}/buffer.pt".format(
        "scae" if variant == "bmi" else variant)
    return policy, Path(model), Path(buffer)


def _export(args: argparse.Namespace) -> int:
    from bmi.export.exporter import FILES, export

    policy, model, buffer = _export_inputs(args)
    params = params_file(args.params, "export")
    export(policy, model, buffer, params, Path(args.out))
    print(f"{args.out}: {', '.join(FILES)} (policy {policy}, decoder {model})")
    code = 0
    for motion in args.check or ():
        from bmi.export.sim_to_sim import sim_to_sim

        result = sim_to_sim(Path(args.out), policy, model, buffer, params, motion)
        print(json.dumps(result))
        code = code or int(not result["passed"])
    return code


def _play(args: argparse.Namespace) -> int:
    from bmi.export.play import play

    return play(Path(args.onnx), args.motion, args.episodes, args.seconds,
                Path(args.mcap) if args.mcap else None)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="bmi", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    prof = sub.add_parser(
        "profile", help="list, apply or describe parameter profiles",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="A profile is a file profiles/NAME.yaml holding only what differs from "
                    "the\ncomplete default (bmi/default_params.yaml, the cpu profile).\n\n"
                    "actions:\n"
                    "  list      each profile with its whole description\n"
                    "  apply     write params.yaml: the default with profile NAME's "
                    "overrides, validated\n"
                    "  describe  every params key with its valid range and meaning")
    prof.add_argument("action", choices=["list", "apply", "describe"], help="what to do")
    prof.add_argument("name", nargs="?", help="the profile to apply (cpu, long, paper, smoke)")
    prof.add_argument("--profiles", default="profiles", help="folder of the profiles")
    prof.add_argument("--params", default="params.yaml", help="the file apply writes")
    prof.set_defaults(func=_profile)
    data = sub.add_parser("data", help="check motion files")
    data_sub = data.add_subparsers(dest="data_command", required=True)
    check = data_sub.add_parser("check", help="check motion files in the dataset's format")
    check.add_argument("paths", nargs="+")
    check.add_argument("--params", default=None,
                       help="thresholds come from its prepare section (default: ./params.yaml, "
                            "else the packaged default profile)")
    check.set_defaults(func=_data_check)
    rt = sub.add_parser("retarget", help="retarget one DeepMimic clip outside the DAG")
    rt.add_argument("clip", help="a humanoid3d_*.txt clip file")
    rt.add_argument("--out", required=True, help="the motion file to write (.pt)")
    rt.set_defaults(func=_retarget)
    view = sub.add_parser("view", help="replay a dataset motion, a decoded latent sample or "
                          "an evaluation rollout")
    view_sub = view.add_subparsers(dest="what", required=True)
    vm = view_sub.add_parser("motion", help="a dataset motion, kinematically")
    vm.add_argument("name")
    vm.add_argument("--trajectory", type=int, default=0)
    vm.add_argument("--dataset", default=DEFAULT_DATASET,
                    help=f"folder of motion files (names not there: {RETARGETED_MOTIONS})")
    vm.add_argument("--params", default="params.yaml",
                    help="the file checks come from its prepare section")
    vl = view_sub.add_parser("latent", help="a decoded latent sample, kinematically")
    vl.add_argument("--model", default="artifacts/train_latent/scae/model.pt")
    vms = view_sub.add_parser("motions", help="the motions the latent buffers hold: trained "
                              "and unseen (evaluated only)")
    vms.set_defaults(func=_motions)
    for p in (vl, vms):
        p.add_argument("--buffer", default="artifacts/build_buffer/scae/buffer.pt",
                       help="the training motions' latent buffer")
        p.add_argument("--unseen-buffer", help="the unseen motions' latent buffer (default: "
                       "unseen.pt beside --buffer, where it exists)")
    pick = vl.add_mutually_exclusive_group()
    pick.add_argument("--motion", help="a random window of this motion (default: the first)")
    pick.add_argument("--row", type=int, help="this buffer row")
    vl.add_argument("--seconds", type=float, default=4.0)
    vl.add_argument("--seed", type=int, default=0)
    vr = view_sub.add_parser("retarget", help="a DeepMimic clip retargeted, beside the "
                             "human's skeleton")
    vr.add_argument("clip", help="a clip name (run, kick, ...) or a humanoid3d_*.txt file")
    vr.add_argument("--mocap", default="data/raw/mocap", help="folder of the clips")
    for p in (rt, vr):
        p.add_argument("--character", help="the character file (default: "
                       "character_humanoid3d.txt beside the clip)")
        p.add_argument("--params", default=None, help="its retarget section (default: "
                       "./params.yaml, else the packaged default profile)")
    vp = view_sub.add_parser("policy", help="a policy's evaluation rollout beside the "
                             "reference it tracked (a stick figure to its left)")
    vp.add_argument("policy_dir", help="a pretrain or finetune output folder "
                                       "(artifacts/pretrain/scae, artifacts/finetune/bmi)")
    vp.add_argument("--motion", help="the motion (default: the buffer's first)")
    vp.add_argument("--episode", type=int, default=0,
                    help="which of the motion's evaluation episodes (0: evaluate's first, "
                         "the one in its MCAP file)")
    vp.add_argument("--seconds", type=float, help="draw the episode's first seconds only "
                    "(default: all of it, up to evaluate.episode_length_s)")
    vp.add_argument("--params", help="its env, pretrain and evaluate sections (default: "
                                     "./params.yaml)")
    vp.add_argument("--artifacts", default="artifacts", help="where the latent models are")
    vp.add_argument("--model", help="the latent model.pt (default: the folder's own, else "
                                    "train_latent/<variant>/model.pt)")
    vp.add_argument("--buffer", help="the latent buffer.pt (default: "
                                     "build_buffer/<variant>/buffer.pt)")
    for p in (vm, vl, vr, vp):
        p.add_argument("--headless", action="store_true", help="write files even with a display")
        p.add_argument("--out", help="GIF path (default artifacts/view/<name>.gif); a PNG "
                       "strip is written beside it")
        p.add_argument("--every", type=int, default=2, help="render every n-th frame")
        p.set_defaults(func=_view)
    live = view_sub.add_parser("live", help="stream an evaluation MCAP file to Foxglove "
                               "(WebSocket server)")
    live.add_argument("file", help="e.g. artifacts/evaluate/bmi/mcap/kick.mcap")
    live.add_argument("--port", type=int, default=8765)
    live.add_argument("--speed", type=float, default=1.0, help="x real time (0: at once)")
    live.add_argument("--loop", action="store_true", help="start over at the end")
    live.set_defaults(func=_live)
    ex = sub.add_parser("export", help="a trained policy and its motion generator as ONNX")
    ex.add_argument("policy_dir", help="a pretrain or finetune output folder "
                                       "(artifacts/pretrain/scae, artifacts/finetune/bmi)")
    ex.add_argument("--out", required=True, help="the export folder to write")
    ex.add_argument("--params", help="params file (default: ./params.yaml)")
    ex.add_argument("--artifacts", default="artifacts", help="where the latent models are")
    ex.add_argument("--model", help="the latent model.pt (default: the folder's own, else "
                                    "train_latent/<variant>/model.pt)")
    ex.add_argument("--buffer", help="the latent buffer.pt (default: "
                                     "build_buffer/<variant>/buffer.pt)")
    ex.add_argument("--check", action="append", metavar="MOTION",
                    help="then the sim-to-sim check on this motion's evaluation episodes "
                         "(repeatable; exit 1 unless it passes)")
    ex.set_defaults(func=_export)
    play = sub.add_parser("play", help="run an exported controller in MuJoCo (numpy, "
                                       "onnxruntime; no torch)")
    play.add_argument("--onnx", required=True, help="an export folder (bmi export)")
    play.add_argument("--motion", required=True, help="the motion to track")
    play.add_argument("--episodes", type=int, default=1,
                      help="episodes, references evenly spaced over the motion's windows")
    play.add_argument("--seconds", type=float, help="episode length (default: the "
                                                    "evaluation's)")
    play.add_argument("--mcap", help="write the first episode here (Foxglove MCAP)")
    play.set_defaults(func=_play)
    return parser


def main(argv: list[str] | None = None) -> None:
    args = build_parser().parse_args(argv)
    if args.command == "profile" and args.action == "apply" and not args.name:
        build_parser().error("profile apply needs a NAME")
    try:
        code = args.func(args)
    except BmiError as exc:
        print(f"error: {exc}", file=sys.stderr)
        code = 2
    raise SystemExit(code)


if __name__ == "__main__":
    main()
