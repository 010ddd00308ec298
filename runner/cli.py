"""The `runner` command. The only place that turns errors into messages and exit codes.

    runner [run] PATH... [--out DIR] [--set KEY=VALUE]...   simulate scenarios (the default command)
    runner lint PATH...                                      validate without running
    runner schema                                            print the scenario JSON Schema

A PATH is a scenario file, a directory (searched recursively for *.yaml, skipping files whose
name starts with "_", which are bases for `extends`) or a glob. Exit codes: 0 success, 1 a run
failed, 2 invalid input or usage.
"""

from __future__ import annotations

import argparse
import glob
import json
import sys
from pathlib import Path

from runner.api import run
from runner.errors import RobotModelError, RunnerError, ScenarioError
from runner.scenario import json_schema, load_scenarios

EXIT_OK, EXIT_FAILED, EXIT_INVALID = 0, 1, 2
COMMANDS = ("run", "lint", "schema")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="runner", description="Run differential-drive robot scenarios in PyBullet."
    )
    commands = parser.add_subparsers(dest="command", required=True)
    run_cmd = commands.add_parser("run", help="simulate scenarios and write their results (the default)")
    run_cmd.add_argument("paths", nargs="+", metavar="PATH", help="scenario files, directories or globs")
    run_cmd.add_argument("--out", type=Path, default=Path("videos"), help="output root (default: videos/)")
    run_cmd.add_argument(
        "--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
        help="override a scenario value, e.g. --set robots[0].controller.mu=0.1 (repeatable)",
    )  # fmt: skip
    lint = commands.add_parser("lint", help="validate scenario files without running them")
    lint.add_argument("paths", nargs="+", metavar="PATH")
    lint.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    commands.add_parser("schema", help="print the JSON Schema of scenario files")
    return parser


def scenario_files(paths: list[str]) -> list[Path]:
    """Expand files, directories (recursively: *.yaml not starting with "_") and globs, each once."""
    found: list[Path] = []
    for text in paths:
        path = Path(text)
        if path.is_dir():
            candidates = sorted(p for p in path.rglob("*.yaml") if not p.name.startswith("_"))
        elif glob.has_magic(text):
            candidates = sorted(Path(p) for p in glob.glob(text, recursive=True))
        else:
            candidates = [path]
        found += [p for p in candidates if p not in found]
    return found


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] not in COMMANDS and not argv[0].startswith("-"):
        argv.insert(0, "run")
    args = _parser().parse_args(argv)
    if args.command == "schema":
        print(json.dumps(json_schema(), indent=2))
        return EXIT_OK
    scenarios, status = [], EXIT_OK
    for path in scenario_files(args.paths):
        try:
            variants = load_scenarios(path, args.overrides)
        except ScenarioError as exc:
            print(exc, file=sys.stderr)
            status = EXIT_INVALID
            continue
        scenarios += variants
        if args.command == "lint":
            print(f"{path}: ok" + (f" ({len(variants)} variants)" if len(variants) > 1 else ""))
    if args.command == "lint":
        return status
    for scenario in scenarios:
        status = max(status, _run_one(scenario, args.out))
    return status


def _run_one(scenario, out_root: Path) -> int:
    try:
        result = run(scenario)
    except RobotModelError as exc:
        print(f"{scenario.name}: {exc}", file=sys.stderr)
        return EXIT_INVALID
    except RunnerError as exc:
        print(f"{scenario.name}: failed: {exc}", file=sys.stderr)
        return EXIT_FAILED
    out = result.write(out_root)
    print(_summary(result, out))
    return EXIT_OK


def _summary(result, out: Path) -> str:
    robots = ", ".join(
        f"{name} rms {m['rms_position_error'] * 100:.2f} cm, final {m['final_position_error'] * 100:.2f} cm"
        for name, m in result.metrics["robots"].items()
    )
    sim, wall = result.scenario.duration, result.wall_time
    return f"{result.scenario.name}: {sim:g} s in {wall:.2f} s ({sim / wall:.0f}x): {robots} -> {out}/"


if __name__ == "__main__":
    sys.exit(main())
