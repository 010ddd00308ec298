"""The `runner` command. The only place that turns errors into messages and exit codes.

    runner [run] PATH... [options]   simulate scenarios, write their results (the default command)
    runner bless PATH... [options]   ... and write their metrics as baselines/<name>.json
    runner check PATH... [options]   ... and compare their metrics with those baselines
    runner render DIR...             re-render the video of results folders from their trace
    runner lint PATH...              validate without running
    runner schema                    print the scenario JSON Schema

A PATH is a scenario file, a directory (searched recursively for *.yaml, skipping files whose
name starts with "_", which are bases for `extends`) or a glob. Exit codes: 0 all passed, 1 a run
failed, a criterion did not hold or a metric regressed, 2 invalid input or usage, 130 interrupted.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import sys
from dataclasses import fields
from pathlib import Path

import yaml

from runner.analysis.baselines import compare, write_baseline
from runner.errors import ScenarioError
from runner.progress import bar
from runner.scenario.schema import json_schema, load_scenarios
from runner.scenario.yamlsource import ReadLimits

EXIT_OK, EXIT_FAILED, EXIT_INVALID, EXIT_INTERRUPTED = 0, 1, 2, 130
COMMANDS = ("run", "bless", "check", "render", "lint", "schema")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="runner", description="Run differential-drive robot scenarios in PyBullet."
    )
    commands = parser.add_subparsers(dest="command", required=True)
    for name, text in (
        ("run", "simulate scenarios and write their results (the default)"),
        ("bless", "run, then write the metrics as baselines"),
        ("check", "run, then compare the metrics with the baselines"),
    ):
        cmd = commands.add_parser(name, help=text)
        cmd.add_argument("paths", nargs="+", metavar="PATH", help="scenario files, directories or globs")
        cmd.add_argument("--out", type=Path, default=Path("videos"), help="output root (default: videos/)")
        cmd.add_argument(
            "--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
            help="override a scenario value, e.g. --set robots[0].controller.mu=0.1 (repeatable)",
        )  # fmt: skip
        cmd.add_argument(
            "--jobs", type=int, default=os.cpu_count() or 1, help="worker processes (default: one per core)"
        )
        cmd.add_argument(
            "--seeds", type=int, default=None, help="seeds per variant (default: the scenario's)"
        )
        _video_options(cmd)
        cmd.add_argument("--junit", type=Path, help="write a JUnit XML report")
        cmd.add_argument("--json", type=Path, help="write a JSON summary")
        cmd.add_argument("--markdown", type=Path, help="write a Markdown table")
        if name != "run":
            cmd.add_argument(
                "--baselines", type=Path, default=Path("baselines"), help="(default: baselines/)"
            )
    render = commands.add_parser("render", help="re-render the video of results folders from their trace.npz")
    render.add_argument("folders", nargs="+", type=Path, metavar="DIR", help="videos/<name>/ folders")
    _video_options(render, switch=False)
    lint = commands.add_parser("lint", help="validate scenario files without running them")
    lint.add_argument("paths", nargs="+", metavar="PATH")
    lint.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    for cmd in commands.choices.values():
        if cmd is not render and "paths" in {a.dest for a in cmd._actions}:
            cmd.add_argument("--strict", action="store_true", help="refuse a scenario that has warnings")
            cmd.add_argument(
                "--limit", dest="limits", action="append", default=[], type=_read_limit, metavar="NAME=N",
                help=f"raise a limit on reading files ({', '.join(f.name for f in fields(ReadLimits))})",
            )  # fmt: skip
    commands.add_parser("schema", help="print the JSON Schema of scenario files")
    return parser


def _video_options(cmd: argparse.ArgumentParser, switch: bool = True) -> None:
    if switch:
        cmd.add_argument("--no-video", action="store_true", help="write no video")
        cmd.add_argument("--no-figures", action="store_true", help="write no figures")
    cmd.add_argument("--video-size", metavar="WxH", type=_video_size, help="video frame size, e.g. 1280x720")
    cmd.add_argument("--fps", type=float, help="video frames per second of simulated time")
    cmd.add_argument("--camera", choices=("overview", "follow", "top"), help="video camera")


def _read_limit(text: str) -> tuple[str, int]:
    name, _, value = text.partition("=")
    names = [f.name for f in fields(ReadLimits)]
    if name not in names or not value.isdigit() or int(value) < 1:
        raise argparse.ArgumentTypeError(f"expected NAME=N with N >= 1 and NAME one of {', '.join(names)}")
    return name, int(value)


def _video_size(text: str) -> list[int]:
    """`--video-size WxH` in decimal (YAML would read 0x20 as hex)."""
    width, sep, height = text.lower().partition("x")
    if not (sep and width.isdigit() and height.isdigit()):
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT in decimal, e.g. 1280x720 (got {text!r})")
    return [int(width), int(height)]


def _video_flags(args) -> dict:
    """The video flags given, as keys of the scenario's `video:` block."""
    given = {
        "enabled": False if getattr(args, "no_video", False) else None,
        "size": args.video_size,
        "fps": args.fps,
        "camera": args.camera,
    }
    return {key: value for key, value in given.items() if value is not None}


def _video_overrides(args) -> list[str]:
    """The video flags as `--set` assignments."""
    return [
        f"video.{key}={str(value).lower() if isinstance(value, bool) else value}"
        for key, value in _video_flags(args).items()
    ]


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
    if args.command == "render":
        return _render(args)
    overrides = list(args.overrides)
    if args.command != "lint":
        overrides += _video_overrides(args) + (["figures=false"] if args.no_figures else [])
    scenarios, status = [], EXIT_OK
    for path in scenario_files(args.paths):
        warnings: list[str] = []
        try:
            variants = load_scenarios(path, overrides, ReadLimits(**dict(args.limits)), warnings)
        except ScenarioError as exc:
            print(exc, file=sys.stderr)
            status = EXIT_INVALID
            continue
        for line in warnings:
            print(line, file=sys.stderr)
        if warnings and args.strict:
            status = EXIT_INVALID
            continue
        scenarios += variants
        if args.command == "lint":
            print(f"{path}: ok" + (f" ({len(variants)} variants)" if len(variants) > 1 else ""))
    if args.command == "lint" or not scenarios:
        return status
    try:
        return max(status, _batch(args, scenarios))
    except KeyboardInterrupt:
        print(
            "interrupted: the results already written are complete; the others were not started",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED


def _batch(args, scenarios) -> int:
    # The simulator, renderer and reports load here, not at start-up: `--help` and `lint` stay fast.
    from runner.batch.jobs import comparison_figures, jobs_for, judge, run_jobs
    from runner.report.formats import junit, markdown, rows, table, write_report

    jobs = jobs_for(scenarios, args.seeds, args.out)
    results = run_jobs(jobs, args.jobs, on_done=lambda r: print(_job_line(r), flush=True))
    outcomes = judge(scenarios, results)
    for folder in sorted({p.parent for p in comparison_figures(outcomes, args.out)}):
        print(f"comparison figures -> {folder}/")
    comparisons, problems = {}, []
    for outcome in outcomes:
        baseline = getattr(args, "baselines", None) and args.baselines / f"{outcome.name}.json"
        if args.command == "bless" and outcome.summary is not None:
            write_baseline(baseline, outcome.name, len(outcome.results), outcome.summary)
            print(f"blessed {baseline}")
        elif args.command == "check" and outcome.summary is not None:
            if baseline.is_file():
                content = json.loads(baseline.read_text(encoding="utf-8"))
                comparisons[outcome.name] = compare(content, outcome.summary, outcome.scenario.tolerances)
            else:
                problems.append(f"{outcome.name}: no baseline {baseline} (make one with: runner bless)")
    report = rows(outcomes, comparisons)
    print(table(report))
    for problem in problems:
        print(problem, file=sys.stderr)
    for row in report:
        row["missing_baseline"] = any(p.startswith(f"{row['scenario']}: ") for p in problems)
    if args.junit:
        write_report(args.junit, junit(report))
    if args.json:
        write_report(args.json, json.dumps({"rows": report, "problems": problems}, indent=2) + "\n")
    if args.markdown:
        write_report(args.markdown, markdown(report))
    if any(o.invalid for o in outcomes):
        return EXIT_INVALID
    return EXIT_FAILED if problems or any(r["status"] != "passed" for r in report) else EXIT_OK


def _render(args) -> int:
    """`runner render DIR...`: the video again from each folder's trace, with the flags' changes."""
    from runner.render.video import VideoError, render_results_dir
    from runner.scenario.video_config import VideoConfig

    status = EXIT_OK
    for folder in args.folders:
        try:
            resolved = yaml.safe_load((folder / "scenario.resolved.yaml").read_text(encoding="utf-8"))
            config = VideoConfig.model_validate({**resolved["video"], **_video_flags(args), "enabled": True})
            with bar(round(resolved["duration"] * config.fps), f"{folder.name} video", "frame") as shown:
                path = render_results_dir(folder, config, progress=(lambda d, t: shown(d)) if shown else None)
            print(f"{folder}: rendered {path}")
        except (OSError, ValueError, VideoError) as exc:
            print(f"{folder}: cannot render: {exc}", file=sys.stderr)
            status = EXIT_INVALID
    return status


def _job_line(result) -> str:
    if result.metrics is None:
        return f"{result.job_name}: failed: {result.failure}"
    robots = ", ".join(
        f"{name} rms "
        + ("-" if m["rms_position_error"] is None else f"{m['rms_position_error'] * 100:.2f} cm")
        for name, m in result.metrics["robots"].items()
    )
    failure = f" [{result.failure}]" if result.failure else ""
    where = f" -> {result.out_dir}/" if result.out_dir else ""
    return f"{result.job_name}: {result.wall_time:.2f} s: {robots}{failure}{where}"


if __name__ == "__main__":
    sys.exit(main())
