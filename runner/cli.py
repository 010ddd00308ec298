"""The `runner` command. The only place that turns errors into messages and exit codes.

Exit codes: 0 success, 1 a run failed, 2 invalid input or usage.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from runner.api import run
from runner.errors import RobotModelError, RunnerError, ScenarioError
from runner.scenario import load_scenario

EXIT_OK, EXIT_FAILED, EXIT_INVALID = 0, 1, 2


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="runner", description="Run differential-drive robot scenarios headlessly in PyBullet."
    )
    parser.add_argument("scenarios", nargs="+", type=Path, metavar="SCENARIO.yaml")
    parser.add_argument("--out", type=Path, default=Path("videos"), help="output root (default: videos/)")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        scenarios = [load_scenario(path) for path in args.scenarios]
    except ScenarioError as exc:
        print(exc, file=sys.stderr)
        return EXIT_INVALID
    status = EXIT_OK
    for scenario in scenarios:
        try:
            result = run(scenario)
        except RobotModelError as exc:
            print(f"{scenario.name}: {exc}", file=sys.stderr)
            status = max(status, EXIT_INVALID)
            continue
        except RunnerError as exc:
            print(f"{scenario.name}: failed: {exc}", file=sys.stderr)
            status = max(status, EXIT_FAILED)
            continue
        out = result.write(args.out)
        print(_summary(result, out))
    return status


def _summary(result, out: Path) -> str:
    robots = ", ".join(
        f"{name} rms {m['rms_position_error'] * 100:.2f} cm, final {m['final_position_error'] * 100:.2f} cm"
        for name, m in result.metrics["robots"].items()
    )
    sim, wall = result.scenario.duration, result.wall_time
    return f"{result.scenario.name}: {sim:g} s in {wall:.2f} s ({sim / wall:.0f}x): {robots} -> {out}/"


if __name__ == "__main__":
    sys.exit(main())
