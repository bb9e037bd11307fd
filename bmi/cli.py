"""The ``bmi`` command: profiles, data checks.

    bmi profile list
    bmi profile apply NAME        # profiles/NAME.yaml -> params.yaml (validated first)
    bmi data check PATH...        # the checks prepare runs, on any motion files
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


def _data_check(args: argparse.Namespace) -> int:
    from bmi.config import PrepareConfig, load_section
    from bmi.data.motion_file import check_files
    from bmi.data.prepare import checks_from

    checks = checks_from(load_section(PrepareConfig, args.params, "prepare"))
    paths = [Path(p) for p in args.paths]
    problems = check_files(paths, checks)
    for _, message in problems:
        print(f"bad: {message}")
    print(f"{len(paths) - len(problems)} of {len(paths)} motion files passed")
    return 1 if problems else 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="bmi", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    prof = sub.add_parser("profile", help="list or apply parameter profiles")
    prof.add_argument("action", choices=["list", "apply"])
    prof.add_argument("name", nargs="?")
    prof.add_argument("--profiles", default="profiles")
    prof.add_argument("--params", default="params.yaml")
    prof.set_defaults(func=_profile)
    data = sub.add_parser("data", help="check motion files")
    data_sub = data.add_subparsers(dest="data_command", required=True)
    check = data_sub.add_parser("check", help="check motion files in the dataset's format")
    check.add_argument("paths", nargs="+")
    check.add_argument("--params", default="params.yaml",
                       help="thresholds come from its prepare section")
    check.set_defaults(func=_data_check)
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
