"""The ``bmi`` command: profiles, data checks, kinematic replay.

    bmi profile list
    bmi profile apply NAME        # profiles/NAME.yaml -> params.yaml (validated first)
    bmi profile describe          # every params key: its bounds and one-line description
    bmi data check PATH...        # the checks prepare runs, on any motion files
    bmi view motion NAME          # replay a dataset motion (viewer, or GIF + PNG headless)
    bmi view latent --motion NAME # replay a decoded latent sample of that motion
    bmi view live FILE.mcap       # stream an evaluation rollout live to the Foxglove app
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

from bmi.errors import BmiError


def _profile(args: argparse.Namespace) -> int:
    from bmi.config import read_params, validate_params

    folder = Path(args.profiles)
    if args.action == "describe":
        from bmi.config import describe

        rows = describe()
        width = max(len(key) for key, _, _ in rows)
        for key, bounds, doc in rows:
            print(f"{key:{width}s}  {doc}" + (f" [{bounds}]" if bounds else ""))
        return 0
    if args.action == "list":
        for path in sorted(folder.glob("*.yaml")):
            first = path.read_text().splitlines()[0].lstrip("# ")
            print(f"{path.stem:8s} {first}")
        return 0
    source = folder / f"{args.name}.yaml"
    if not source.is_file():
        names = ", ".join(sorted(p.stem for p in folder.glob("*.yaml")))
        raise BmiError(f"{source}: no such profile (available: {names})")
    validate_params(read_params(source), str(source))
    shutil.copyfile(source, args.params)
    print(f"{args.params} <- {source}")
    return 0


DEFAULT_PARAMS = Path(__file__).with_name("default_params.yaml")
"""The default (cpu) profile as shipped with the package, for commands run outside a
checkout (kept equal to ``profiles/cpu.yaml`` by a test)."""


def _data_check(args: argparse.Namespace) -> int:
    from bmi.config import PrepareConfig, load_section
    from bmi.data.motion_file import check_files
    from bmi.data.prepare import checks_from

    params = args.params
    if params is None:
        params = Path("params.yaml")
        if not params.is_file():
            params = DEFAULT_PARAMS
            print(f"no params.yaml here: using the default profile's thresholds ({params})")
    checks = checks_from(load_section(PrepareConfig, params, "prepare"))
    paths = [Path(p) for p in args.paths]
    problems = check_files(paths, checks)
    for _, message in problems:
        print(f"bad: {message}")
    print(f"{len(paths) - len(problems)} of {len(paths)} motion files passed")
    return 1 if problems else 0


def _view(args: argparse.Namespace) -> int:
    from bmi.config import PrepareConfig, load_section
    from bmi.data.prepare import checks_from
    from bmi.view import frames, show

    fps = 50.0
    if args.what == "motion":
        checks = checks_from(load_section(PrepareConfig, args.params, "prepare"))
        qpos = frames.motion_qpos(Path(args.dataset), args.name, args.trajectory, checks)
        label = f"{args.name}_{args.trajectory}"
    else:
        import torch

        from bmi.latent.buffer import LatentBuffer
        from bmi.latent.checkpoint import load_latent_model
        from bmi.robot.kinematics import load_model

        ckpt, buffer = load_latent_model(args.model), LatentBuffer.load(args.buffer)
        if args.row is not None:
            row = args.row
        else:
            rows = frames.motion_rows(buffer, args.motion or buffer.motion_names[0])
            row = int(rows[torch.randint(len(rows), (1,),
                                         generator=torch.Generator().manual_seed(args.seed))])
        states = frames.latent_states(ckpt, buffer, row, args.seconds, 1.0 / fps)
        qpos = frames.states_to_qpos(load_model(), states, 1.0 / fps)
        label = f"latent_{buffer.motion_names[int(buffer.motion_id[row])]}_row{row}"
    if show.has_display() and not args.headless:
        show.interactive(qpos, fps)
        return 0
    out = Path(args.out) if args.out else Path("artifacts/view") / f"{label}.gif"
    _, message = show.headless(qpos, fps, out, args.every)
    print(message)
    return 0


def _live(args: argparse.Namespace) -> int:
    from bmi.view.live import serve

    serve(Path(args.file), args.port, args.speed, args.loop)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="bmi", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    prof = sub.add_parser("profile", help="list, apply or describe parameter profiles")
    prof.add_argument("action", choices=["list", "apply", "describe"])
    prof.add_argument("name", nargs="?")
    prof.add_argument("--profiles", default="profiles")
    prof.add_argument("--params", default="params.yaml")
    prof.set_defaults(func=_profile)
    data = sub.add_parser("data", help="check motion files")
    data_sub = data.add_subparsers(dest="data_command", required=True)
    check = data_sub.add_parser("check", help="check motion files in the dataset's format")
    check.add_argument("paths", nargs="+")
    check.add_argument("--params", default=None,
                       help="thresholds come from its prepare section (default: ./params.yaml, "
                            "else the packaged default profile)")
    check.set_defaults(func=_data_check)
    view = sub.add_parser("view", help="replay a dataset motion, a decoded latent sample or "
                          "an evaluation rollout")
    view_sub = view.add_subparsers(dest="what", required=True)
    vm = view_sub.add_parser("motion", help="a dataset motion, kinematically")
    vm.add_argument("name")
    vm.add_argument("--trajectory", type=int, default=0)
    vm.add_argument("--dataset", default="data/raw/fld_mit_humanoid")
    vm.add_argument("--params", default="params.yaml",
                    help="the file checks come from its prepare section")
    vl = view_sub.add_parser("latent", help="a decoded latent sample, kinematically")
    vl.add_argument("--model", default="artifacts/train_latent/scae/model.pt")
    vl.add_argument("--buffer", default="artifacts/build_buffer/scae/buffer.pt")
    pick = vl.add_mutually_exclusive_group()
    pick.add_argument("--motion", help="a random window of this motion (default: the first)")
    pick.add_argument("--row", type=int, help="this buffer row")
    vl.add_argument("--seconds", type=float, default=4.0)
    vl.add_argument("--seed", type=int, default=0)
    for p in (vm, vl):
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
