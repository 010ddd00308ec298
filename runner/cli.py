"""The `runner` command. The only place that turns errors into messages and exit codes.

    runner [run] PATH... [options]   simulate scenarios, write their results (the default command)
    runner bless PATH... [options]   ... and write their metrics as baselines/<name>.json
    runner check PATH... [options]   ... and compare their metrics with those baselines
    runner render DIR...             re-render the video of results folders from their trace
    runner report DIR... [--out D]   write the HTML report of results folders again (D/index.html)
    runner export DIR... --mcap [F]  write results folders' traces as MCAP files, for Foxglove
    runner lint PATH...              validate without running
    runner calibrate URDF [options]  measure a robot's effective wheel radii and track (UMBmark)
    runner schema                    print the JSON Schema of scenario files, for editors
    runner plugins                   list the controllers and estimators installed, with their parameters

A PATH is a scenario file, a directory (searched recursively for *.yaml, skipping files whose
name starts with "_", which are bases for `extends`) or a glob. Exit codes: 0 all passed, 1 a run
failed, a criterion did not hold or a metric regressed, 2 invalid input or usage (nothing to run
included), 130 stopped by SIGINT (Ctrl-C), 143 stopped by SIGTERM.
"""

from __future__ import annotations

import argparse
import functools
import glob
import json
import math
import os
import signal
import sys
from collections.abc import Callable
from dataclasses import fields
from pathlib import Path

import yaml

from runner.errors import RunnerError, ScenarioError
from runner.progress import bar
from runner.render.quiet import VERBOSE_ENV
from runner.scenario.yamlsource import ReadLimits

EXIT_OK, EXIT_FAILED, EXIT_INVALID = 0, 1, 2
EXIT_BROKEN_PIPE = 128 + signal.SIGPIPE  # what a shell reports for a process SIGPIPE ended
COMMANDS = ("run", "bless", "check", "render", "report", "export", "lint", "schema", "calibrate", "plugins")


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
            "--jobs",
            type=_positive,
            default=os.cpu_count() or 1,
            help="worker processes (default: one per core)",
        )
        cmd.add_argument(
            "--backend", choices=("local", "ray"), default="local",
            help="where runs run: local worker processes (default) or Ray tasks (pip install '.[ray]')",
        )  # fmt: skip
        cmd.add_argument(
            "--address", metavar="ADDRESS",
            help="with --backend ray: join this Ray cluster ('auto', HOST:PORT; default: start a local Ray)",
        )  # fmt: skip
        cmd.add_argument(
            "--seeds", type=_positive, default=None, help="seeds per variant (default: the scenario's)"
        )
        _video_options(cmd)
        cmd.add_argument("--mcap", action="store_true", help="write <name>.mcap in each results folder")
        cmd.add_argument("--junit", type=Path, help="write a JUnit XML report")
        cmd.add_argument("--json", type=Path, help="write a JSON summary")
        cmd.add_argument("--markdown", type=Path, help="write a Markdown table")
        if name != "run":
            cmd.add_argument(
                "--baselines", type=Path, default=Path("baselines"), help="(default: baselines/)"
            )
    render = commands.add_parser("render", help="render a new video of results folders from their trace.npz")
    render.add_argument("folders", nargs="+", type=Path, metavar="DIR", help="videos/<name>/ folders")
    _video_options(render, switch=False)
    report = commands.add_parser("report", help="write the HTML report of results folders (again)")
    report.add_argument(
        "folders", nargs="+", type=Path, metavar="DIR",
        help="a batch's --out folder (its recorded verdict), results folders, or folders of them",
    )  # fmt: skip
    report.add_argument("--out", type=Path, help="report folder (default: DIR/report of the first DIR)")
    export = commands.add_parser("export", help="write results folders' traces in another format (MCAP)")
    export.add_argument("folders", nargs="+", type=Path, metavar="DIR", help="videos/<name>/ folders")
    export.add_argument(
        "--mcap", nargs="?", const=True, required=True, type=Path, metavar="OUT",
        help="an MCAP file with Foxglove's schemas (default: DIR/<name>.mcap; OUT with one DIR only)",
    )  # fmt: skip
    render.add_argument("--follow", metavar="ROBOT", help="follow this robot (implies --camera follow)")
    render.add_argument(
        "--output", metavar="NAME", help="file name in each folder (default: <name>.<camera>.<WxH>.mp4)"
    )
    render.add_argument("--gif", action="store_true", help="a GIF of a few seconds instead (.gif)")
    for cmd in (*commands.choices.values(),):
        cmd.add_argument(
            "--verbose", action="store_true", help="let PyBullet's, EGL's and Mesa's own output through"
        )
    lint = commands.add_parser("lint", help="validate scenario files without running them")
    lint.add_argument("paths", nargs="+", metavar="PATH")
    lint.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    for cmd in commands.choices.values():
        if cmd is not render and "paths" in {a.dest for a in cmd._actions}:
            cmd.add_argument(
                "--strict", action="store_true",
                help="refuse a scenario with warnings (check: and fail a robot or variant with no baseline)",
            )  # fmt: skip
            cmd.add_argument(
                "--limit", dest="limits", action="append", default=[], type=_read_limit, metavar="NAME=N",
                help=f"raise a limit on reading files ({', '.join(f.name for f in fields(ReadLimits))})",
            )  # fmt: skip
    commands.add_parser("schema", help="print the JSON Schema of scenario files as written, for editors")
    calibrate = commands.add_parser(
        "calibrate", help="drive UMBmark's squares in PyBullet: the effective wheel radii and track"
    )
    calibrate.add_argument(
        "robot", metavar="ROBOT.urdf|SCENARIO.yaml",
        help="a URDF or xacro file, or a scenario: its robot, with its joints, xacro_args, packages, motors",
    )  # fmt: skip
    calibrate.add_argument("--robot", dest="robot_name", metavar="NAME", help="the scenario's robot to drive")
    calibrate.add_argument("--left-wheel-joint", default="left_wheel_joint", metavar="J")
    calibrate.add_argument("--right-wheel-joint", default="right_wheel_joint", metavar="J")
    calibrate.add_argument(
        "--max-wheel-speed",
        type=_positive_float,
        metavar="RAD_S",
        help="wheel speed limit where the URDF gives none (a scenario's motors.max_speed)",
    )
    calibrate.add_argument(
        "--max-wheel-torque",
        type=_positive_float,
        metavar="N_M",
        help="wheel torque limit where the URDF gives none (a scenario's motors.max_torque)",
    )
    calibrate.add_argument("--side", type=_positive_float, default=4.0, help="square side, m (default: 4)")
    calibrate.add_argument("--runs", type=_positive, default=5, help="runs each way (default: 5)")
    calibrate.add_argument("--json", type=Path, help="write the figures as JSON")
    commands.add_parser(
        "plugins", help="list the controllers and estimators installed, with their parameters"
    )
    return parser


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not value > 0 or math.isinf(value):
        raise argparse.ArgumentTypeError(f"must be a number > 0 (got {text!r})")
    return value


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1 (got {text!r})")
    return value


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


def scenario_files(paths: list[str], skip: Path | None = None) -> list[Path]:
    """Expand files, directories (recursively: *.yaml not starting with "_") and globs, each once.

    Searching a directory passes over the folder `skip` (the results root) and over results folders'
    `scenario.resolved.yaml`: results are never read back as scenarios.
    """
    skipped = None if skip is None else skip.resolve()
    found: list[Path] = []
    for text in paths:
        path = Path(text)
        if path.is_dir():
            candidates = sorted(
                p for p in path.rglob("*.yaml") if not p.name.startswith("_") and not _is_results(p, skipped)
            )
        elif glob.has_magic(text):
            candidates = sorted(Path(p) for p in glob.glob(text, recursive=True))
        else:
            candidates = [path]
        found += [p for p in candidates if p not in found]
    return found


def _is_results(path: Path, results_root: Path | None) -> bool:
    if path.name == "scenario.resolved.yaml":
        return True
    return results_root is not None and path.resolve().is_relative_to(results_root)


def main(argv: list[str] | None = None) -> int:
    """The `runner` command: its exit code. A reader that closes the pipe early (`runner ... | head`)
    ends it as SIGPIPE would, without a traceback (the staged results folders are not left half-written).

    From the moment its arguments are read, `run`, `bless` and `check` hear SIGINT and SIGTERM as a
    stop request (`runner.batch.signals`): the first one wins, and the command ends with 128 + its
    number, never a traceback (loading and imports are not broken off mid-way: they end, and nothing
    runs). Without `argv` (the process's own command line) a signal after that is ignored: the exit
    code is decided. The other commands stop at Ctrl-C as Python programs do, without a traceback.
    """
    try:
        return _main(argv)
    except KeyboardInterrupt:  # Ctrl-C where no stop request listens
        print("interrupted by SIGINT", file=sys.stderr)
        return 128 + signal.SIGINT
    except BrokenPipeError:
        # Python ignores SIGPIPE, so the write raised: point stdout at /dev/null so that the flush at
        # exit does not raise again, and exit as a process killed by SIGPIPE does.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE


def _main(argv: list[str] | None) -> int:
    command_line = argv is None  # the process's own: it ends after this
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] not in COMMANDS and not argv[0].startswith("-"):
        argv.insert(0, "run")
    args = _parser().parse_args(argv)
    if getattr(args, "verbose", False):
        os.environ[VERBOSE_ENV] = "1"  # read by every process that loads PyBullet's renderer, workers too
    if args.command == "schema":
        from runner.scenario.user_schema import user_schema

        try:
            print(json.dumps(user_schema(), indent=2))
        except RunnerError as exc:  # an installed plug-in that takes a built-in's name
            print(exc, file=sys.stderr)
            return EXIT_INVALID
        return EXIT_OK
    if args.command == "plugins":
        return _plugins()
    if args.command == "render":
        return _render(args)
    if args.command == "report":
        return _report(args)
    if args.command == "export":
        return _export(args)
    if args.command == "calibrate":
        return _calibrate(args)
    overrides = list(args.overrides)
    if args.command == "lint":
        return _load(args, scenario_files(args.paths), overrides, None)[1]
    overrides += _video_overrides(args) + (["figures=false"] if args.no_figures else [])
    overrides += ["mcap=true"] if args.mcap else []
    from runner.batch.signals import stop_request

    with stop_request(last=command_line) as stop:
        files = scenario_files(args.paths, args.out)
        if args.backend == "local" and args.jobs > 1 and len(files) > 1 and stop.signum is None:
            from runner.batch.preload import start_workers

            start_workers(figures=not args.no_figures)  # the simulator loads there while the files load here
        loaded, status = _load(args, files, overrides, stop)
        if status != EXIT_OK:
            return status
        if getattr(args, "address", None) and args.backend != "ray":
            print("--address is for --backend ray", file=sys.stderr)
            return EXIT_INVALID
        return _batch(args, loaded, stop)


def _load(args, files: list[Path], overrides: list[str], stop) -> tuple[list, int]:
    """The scenario variants of `files` (those of `args.paths`) with their files, and the exit code so
    far (lint: the command's). Stops early after a stop request (`stop`)."""
    from runner.scenario.load import load_scenarios  # pydantic's models: not for --help

    loaded, status = [], EXIT_OK
    checks = [_rest_warnings] if args.command == "lint" else []  # lint alone loads the simulator
    if not files:
        verb = "to check" if args.command == "lint" else "to run"
        print(f"nothing {verb}: no scenario files in {' '.join(args.paths)}", file=sys.stderr)
        return [], EXIT_INVALID
    for path in files:
        if stop is not None and stop.signum is not None:
            break
        warnings: list[str] = []
        try:
            variants = load_scenarios(path, overrides, ReadLimits(**dict(args.limits)), warnings, checks)
        except ScenarioError as exc:
            print(exc, file=sys.stderr)
            status = EXIT_INVALID
            continue
        for line in warnings:
            print(line, file=sys.stderr)
        if warnings and args.strict:
            status = EXIT_INVALID
            continue
        loaded += [(path, variant) for variant in variants]
        if args.command == "lint":
            print(f"{path}: ok" + (f" ({len(variants)} variants)" if len(variants) > 1 else ""))
    return loaded, status


def _rest_warnings(scenario) -> list[tuple[tuple, str]]:
    """lint's check of how each robot stands (runner.sim.rest), imported only when lint runs."""
    from runner.render.quiet import quiet

    with quiet():  # PyBullet prints its build time when it loads
        from runner.sim.rest import rest_warnings

    return rest_warnings(scenario)


def _batch(args, loaded, stop) -> int:
    """Check the batch as a whole, run it, judge it, write the reports; the exit code. `stop` is the
    command's stop request: one that came before any run ends it here, with no run and no report."""
    # The simulator, renderer and reports load here, not at start-up: `--help` and `lint` stay fast.
    from runner.batch import plan

    if _stopped_before_running(stop):
        return 128 + stop.signum

    reports = [p for p in (args.junit, args.json, args.markdown) if p]
    baselines_dir: Path = getattr(args, "baselines", None)  # type: ignore[assignment]  # set for check and bless, its users
    probes = reports + ([baselines_dir / "x.json"] if args.command == "bless" else [])
    # Seeds first: folder names are made per seed, and nothing (not --out) is created for a refusal.
    problems = plan.seed_problems(loaded, args.seeds) or (
        plan.name_problems(loaded, args.seeds)
        + plan.folder_problems(args.out, loaded, args.seeds)
        + plan.writable_problems(args.out, probes)
    )
    if problems:
        print("\n".join(problems), file=sys.stderr)
        return EXIT_INVALID

    from runner.analysis.baselines import load_baseline, write_baseline
    from runner.analysis.verdict import decide
    from runner.batch.jobs import (
        comparison_figures,
        consistency_reports,
        jobs_for,
        prepare,
        run_jobs,
        variants,
    )
    from runner.report.formats import json_report, junit, markdown, table, write_report
    from runner.results import remove_stale_staging

    unavailable: tuple[type[Exception], ...]  # what means "the backend is not there": nothing ran
    run, unavailable = run_jobs, ()
    if args.backend == "ray":  # Ray loads only for a Ray batch (an optional extra)
        from runner.batch.ray_backend import RayMissing, RayUnavailable, require_ray, run_ray

        try:
            require_ray()
        except RayMissing as exc:
            print(exc, file=sys.stderr)
            return EXIT_INVALID
        run, unavailable = functools.partial(run_ray, address=args.address), (RayUnavailable,)
    stale = remove_stale_staging(args.out)
    if stale:
        print(
            f"removed {len(stale)} stale staging leftover(s) of stopped runs in {args.out}/: "
            + ", ".join(stale)
        )
    scenarios = [scenario for _, scenario in loaded]
    batch_jobs = jobs_for(scenarios, args.seeds, args.out)
    if args.backend == "local":
        prepare(batch_jobs, args.jobs)
    if _stopped_before_running(stop):
        return 128 + stop.signum
    try:
        results = run(
            batch_jobs,
            args.jobs,
            stop,
            _print_job,
        )
    except unavailable as exc:  # nothing ran
        print(exc, file=sys.stderr)
        return EXIT_INVALID
    made: list[Path] = []  # this batch's comparison and consistency files: the report shows these only
    if stop.signum is None:
        for kind, write in (("comparison figures", comparison_figures),
                            ("Monte Carlo consistency", consistency_reports)):  # fmt: skip
            written, problems = write(scenarios, results, args.out)
            made += written
            for folder in sorted({p.parent for p in written}):
                print(f"{kind} -> {folder}/")
            for line in problems:  # a full disk: told, and the rest still written
                print(line, file=sys.stderr)
    baselines = None
    if args.command == "check":
        baselines = {s.name: load_baseline(baselines_dir / f"{s.name}.json") for s in scenarios}
    verdict = decide(
        variants(scenarios, results, args.seeds), args.command, baselines, stop.signum, args.strict
    )
    unwritten: list[Path] = []
    for name, seeds, summary in verdict.bless:
        path = baselines_dir / f"{name}.json"
        if _written(path, functools.partial(write_baseline, path, name, seeds, summary), unwritten):
            print(f"blessed {path}")
    print(table(verdict.rows))
    if verdict.message:
        print(verdict.message, file=sys.stderr)
    for path, text in (
        (args.junit, lambda: junit(verdict.rows)),
        (args.json, lambda: json_report(verdict.rows, verdict.message, verdict.exit_code)),
        (args.markdown, lambda: markdown(verdict.rows, verdict.message)),
    ):
        if path:
            _written(path, functools.partial(write_report, path, text()), unwritten)
    _html_report(args.out / plan.REPORT_FOLDER, verdict.rows, results, made)
    if stop.signum is not None:  # also a stop that came once every run had ended: the reports are whole
        return 128 + stop.signum
    return max(verdict.exit_code, EXIT_FAILED) if unwritten else verdict.exit_code


def _stopped_before_running(stop) -> bool:
    """Whether a stop request came before any run: then one line says so."""
    if stop.signum is None:
        return False
    print(f"interrupted by {signal.Signals(stop.signum).name} before any run started", file=sys.stderr)
    return True


def _written(path: Path, write: Callable[[], None], unwritten: list[Path]) -> bool:
    """Call write() for the file `path`; whether it was written. If not (a full disk), one line says
    why and `path` joins `unwritten`: the files that follow are still written."""
    try:
        write()
    except OSError as exc:
        print(f"{path}: cannot write: {exc.strerror or exc}", file=sys.stderr)
        unwritten.append(path)
        return False
    return True


def _plugins() -> int:
    """`runner plugins`: every controller and estimator by name, with its parameters; 2 if one is broken."""
    from runner.plugins import listing

    lines, broken = listing()
    print("\n".join(lines))
    return EXIT_INVALID if broken else EXIT_OK


def _render(args) -> int:
    """`runner render DIR...`: the video again from each folder's trace, with the flags' changes."""
    from pydantic import ValidationError

    from runner.render.video import VideoError, render_results_dir
    from runner.scenario.video_config import VideoConfig

    status = EXIT_OK
    for folder in args.folders:
        try:
            resolved = yaml.safe_load((folder / "scenario.resolved.yaml").read_text(encoding="utf-8"))
            follow = {"camera": "follow", "follow": args.follow} if args.follow else {}
            flags = {**resolved["video"], **follow, **_video_flags(args), "enabled": True}
            config = VideoConfig.model_validate(flags)
            with bar(round(resolved["duration"] * config.fps), f"{folder.name} video", "frame") as shown:
                progress = (lambda d, t: shown(d)) if shown and not args.gif else None
                path = render_results_dir(folder, config, output=args.output, progress=progress, gif=args.gif)
            print(f"{folder}: rendered {path}")
        except ValidationError as exc:  # the flags' values: one line per problem, as lint gives them
            for error in exc.errors():
                where = ".".join(map(str, ("video", *error["loc"])))
                print(f"{folder}: cannot render: {where}: {error['msg'].removeprefix('Value error, ')}",
                      file=sys.stderr)  # fmt: skip
            status = EXIT_INVALID
        except (OSError, ValueError, VideoError, RunnerError) as exc:  # RunnerError: a URDF will not load
            print(f"{folder}: cannot render: {exc}", file=sys.stderr)
            status = EXIT_INVALID
    return status


def _html_report(report_dir: Path, rows: list[dict], results: list, made: list[Path]) -> None:
    """After a batch: the HTML report of its verdict rows beside the results (and the comparison and
    consistency files in `made`: this batch's, not what an earlier one left)."""
    from runner.report.html import batch_folders, folders_of, write_html_report
    from runner.results import claim

    try:
        folders = folders_of(rows, results)
        page = write_html_report(claim(report_dir, "report"), rows, folders, **batch_folders(made))
    except OSError as exc:  # the results are written and judged: a report that fails is only told
        print(f"cannot write the HTML report: {exc}", file=sys.stderr)
        return
    print(f"report -> {page}")


def _report(args) -> int:
    """`runner report DIR...`: the HTML report again, from the verdict a batch recorded or the folders."""
    from runner.report.html import read_results, write_html_report
    from runner.results import claim

    missing = [folder for folder in args.folders if not folder.is_dir()]
    for folder in missing:
        print(f"{folder}: no such folder", file=sys.stderr)
    try:
        rows, folders, extras = read_results([folder for folder in args.folders if folder.is_dir()])
    except (OSError, ValueError, KeyError) as exc:
        print(f"cannot read the results: {exc}", file=sys.stderr)
        return EXIT_INVALID
    if not rows:
        print("no results folders found (folders with metrics.json, or a batch's --out)", file=sys.stderr)
        return EXIT_INVALID
    try:
        report_dir = claim(args.out or args.folders[0] / "report", "report")
        page = write_html_report(report_dir, rows, folders, **extras)
    except OSError as exc:  # not the runner's folder, a full disk
        print(f"cannot write the HTML report: {exc}", file=sys.stderr)
        return EXIT_INVALID
    print(f"report -> {page}")
    return EXIT_INVALID if missing else EXIT_OK


def _export(args) -> int:
    """`runner export DIR... --mcap [OUT]`: each folder's trace.npz as an MCAP file; 2 if one cannot be."""
    from runner.export.mcap import write_mcap
    from runner.results import write_atomically
    from runner.trace.record import Trace

    if args.mcap is not True and len(args.folders) > 1:
        print("runner export: --mcap OUT takes one DIR (without OUT, each DIR gets DIR/<name>.mcap)",
              file=sys.stderr)  # fmt: skip
        return EXIT_INVALID
    status = EXIT_OK
    for folder in args.folders:
        if not (folder / "trace.npz").is_file():
            print(f"{folder}: cannot export: no trace.npz in it (not a results folder)", file=sys.stderr)
            status = EXIT_INVALID
            continue
        try:
            trace = Trace.load_npz(folder / "trace.npz")
            out = folder / f"{folder.name}.mcap" if args.mcap is True else args.mcap
            counts: dict[str, int] = {}  # topic -> messages, as written
            write_atomically(out, lambda tmp, t=trace, c=counts: c.update(write_mcap(t, tmp)))  # type: ignore[misc]  # a lambda's defaults
            print(f"{folder}: {sum(counts.values())} messages on {len(counts)} topics -> {out}")
        except (OSError, ValueError, KeyError, RunnerError) as exc:  # a damaged or newer trace, a full disk
            print(f"{folder}: cannot export: {exc}", file=sys.stderr)
            status = EXIT_INVALID
    return status


def _calibrate(args) -> int:
    """`runner calibrate ROBOT`: UMBmark's squares in PyBullet, the table on stdout, figures in --json."""
    import time

    try:
        model = _calibrated_model(args)
    except RunnerError as exc:
        print(exc, file=sys.stderr)
        return EXIT_INVALID
    from runner.sim.calibrate import calibrate, figures, table

    started = time.perf_counter()
    try:
        result = calibrate(model, args.side, args.runs)
    except RunnerError as exc:
        print(exc, file=sys.stderr)
        return EXIT_INVALID
    print(f"{model.source}: UMBmark, {args.side:g} m square, {args.runs} run(s) each way "
          f"({time.perf_counter() - started:.1f} s)")  # fmt: skip
    print(table(result))
    if args.json:
        from runner.report.formats import write_report

        write_report(args.json, json.dumps(figures(result), indent=2) + "\n")
    return EXIT_OK


def _calibrated_model(args):
    """The checked model `runner calibrate` drives: a scenario's robot as its run would load it, or a
    URDF with the joints and motor limits given; a RunnerError with one line per problem."""
    from runner.scenario.urdf_check import RobotProblem, robot_model, spec_model

    source = args.robot
    try:
        if Path(source).suffix not in (".yaml", ".yml"):
            limits = {"max_speed": args.max_wheel_speed, "max_torque": args.max_wheel_torque}
            joints = (args.left_wheel_joint, args.right_wheel_joint)
            return robot_model(source, joints, motors={k: v for k, v in limits.items() if v is not None})
        from runner.scenario.load import load_scenarios

        scenario = load_scenarios(Path(source))[0]  # a matrix: its first variant's robots
        robots = {robot.name: robot for robot in scenario.robots}
        name = args.robot_name or (next(iter(robots)) if len(robots) == 1 else None)
        if name not in robots:
            asked = f"no robot named {name!r}" if name else "several robots: choose one with --robot"
            raise ScenarioError([f"{source}: {asked} (robots: {', '.join(robots)})"])
        source = robots[name].urdf
        return spec_model(robots[name], scenario.packages)
    except RobotProblem as exc:
        raise ScenarioError([f"{source}: {problem}" for _, problem in exc.problems]) from None


def _print_job(result) -> None:
    """A finished job's line (stdout), then what its run.json says the user should know (stderr): a
    robot whose wheels carry too little of its weight, the video's framing note."""
    print(_job_line(result), flush=True)
    run_json = Path(result.out_dir or ".") / "run.json"
    if result.out_dir and run_json.is_file():
        info = json.loads(run_json.read_text(encoding="utf-8"))
        notes = [f"{robot}: {record['stance']}" for robot, record in (info.get("robots") or {}).items()
                 if record.get("stance")]  # fmt: skip
        notes += [note] if (note := (info.get("video") or {}).get("framing")) else []
        for note in notes:
            print(f"{result.job_name}: {note}", file=sys.stderr, flush=True)


def _job_line(result) -> str:
    retried = " (retried: its first attempt's worker died)" if result.attempts > 1 else ""
    if result.metrics is None:
        return f"{result.job_name}: failed: {result.failure}{retried}"
    robots = ", ".join(
        f"{name} rms "
        + ("-" if m["rms_position_error"] is None else f"{m['rms_position_error'] * 100:.2f} cm")
        for name, m in result.metrics["robots"].items()
    )
    failure = f" [{result.failure}]" if result.failure else ""
    where = f" -> {result.out_dir}/" if result.out_dir else ""
    return f"{result.job_name}: {result.wall_time:.2f} s: {robots}{failure}{where}{retried}"


if __name__ == "__main__":
    sys.exit(main())
