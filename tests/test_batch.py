"""Batches, criteria, seeds, baselines and CI reports, through the CLI as a CI job would use them."""

import errno
import json
import re
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from runner import __version__
from runner import results as batch_results
from runner.batch import worker as batch
from runner.cli import main

SCENARIO = """
name: {name}
duration: 3
robot:
  initial_pose: {{x: 1.3, y: 0.0, theta: 1.5707963}}
path: {{type: circle, radius: 1.0, period: 20}}
controller: {{g_init: 30, mu: 0.3}}
"""


@pytest.fixture
def suite(tmp_path):
    """Three small scenarios in tmp_path/suite, with criteria on one of them."""
    folder = tmp_path / "suite"
    folder.mkdir()
    for name in ("a", "b"):
        (folder / f"{name}.yaml").write_text(SCENARIO.format(name=name))
    (folder / "c.yaml").write_text(
        SCENARIO.format(name="c") + "criteria: {rms_position_error: {max: 0.5}, settling_time: {max: 2.9}}\n"
    )
    return folder


def run_cli(tmp_path, *args):
    return main([*args, "--out", str(tmp_path / "out"), "--no-video", "--no-figures"])


def metrics_of(tmp_path, name):
    return (tmp_path / "out" / name / "metrics.json").read_bytes()


def test_results_do_not_depend_on_the_number_of_jobs(suite, tmp_path):
    assert run_cli(tmp_path, str(suite), "--jobs", "1") == 0
    serial = {n: metrics_of(tmp_path, n) for n in "abc"}
    assert run_cli(tmp_path, str(suite), "--jobs", "2") == 0
    assert {n: metrics_of(tmp_path, n) for n in "abc"} == serial


def test_a_failing_scenario_does_not_take_the_batch_down(suite, tmp_path, capsys):
    (suite / "away.yaml").write_text(SCENARIO.format(name="away") + "guards: {bounds: 1.0}\n")
    junit = tmp_path / "junit.xml"
    assert run_cli(tmp_path, str(suite), "--jobs", "1", "--junit", str(junit)) == 1
    out = capsys.readouterr().out
    assert re.search(r"^away\s+robot\s.*failed$", out, re.M) and "left the bounds" in out
    for name in "abc":
        assert (tmp_path / "out" / name / "metrics.json").is_file()
    cases = {c.get("classname"): c for c in ET.parse(junit).getroot()}
    assert cases["away"].find("failure") is not None and cases["a"].find("failure") is None


def test_a_crash_is_an_error_with_its_reason_and_junit_stays_well_formed(suite, tmp_path, monkeypatch):
    real = batch.run

    def crash_on_b(scenario, progress=None):
        if scenario.name == "b":
            raise ZeroDivisionError("boom")
        return real(scenario, progress)

    monkeypatch.setattr(batch, "run", crash_on_b)
    junit, summary = tmp_path / "j.xml", tmp_path / "s.json"
    assert run_cli(tmp_path, str(suite), "--jobs", "1", "--junit", str(junit), "--json", str(summary)) == 1
    root = ET.parse(junit).getroot()
    assert (root.get("tests"), root.get("errors")) == ("3", "1")
    error = next(c for c in root if c.get("classname") == "b").find("error")
    assert "crashed: ZeroDivisionError: boom" in error.get("message")
    rows = {r["scenario"]: r for r in json.loads(summary.read_text())["rows"]}
    assert rows["b"]["status"] == "error" and rows["a"]["status"] == "unchecked"  # a has no criterion


def test_a_full_disk_while_writing_is_one_line_and_leaves_the_older_results(
    suite, tmp_path, monkeypatch, capsys
):
    """ENOSPC after timeseries.csv and trace.npz were staged: b's row says why in one line, its older
    folder stays as it was, no staging is left behind (no hidden entry), and the batch goes on."""
    assert run_cli(tmp_path, str(suite), "--jobs", "1") == 0
    for name in "ab":  # a mark of the older folders: a folder written again loses it
        (tmp_path / "out" / name / "older").write_text("x")
    real = batch_results.write_tum

    def disk_full_on_b(trace, folder):
        if trace.scenario["name"] == "b":
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(trace, folder)

    monkeypatch.setattr(batch_results, "write_tum", disk_full_on_b)
    capsys.readouterr()
    assert run_cli(tmp_path, str(suite), "--jobs", "1") == 1
    out = capsys.readouterr().out
    assert re.search(
        r"^b: failed: cannot write the results: \[Errno 28\] No space left on device$", out, re.M
    )
    assert (tmp_path / "out" / "b" / "older").is_file() and (
        tmp_path / "out" / "b" / "metrics.json"
    ).is_file()
    assert not (tmp_path / "out" / "a" / "older").exists()  # the others were written as usual
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["a", "b", "c", "report"]


def test_ffmpeg_errors_are_one_line_and_name_a_full_disk():
    from runner.render.ffmpeg import _reason

    log = (
        "[out#0/mp4 @ 0x5558e006e400] Error writing trailer: No space left on device\n"
        "[out#0/mp4 @ 0x5558e006e400] Error closing file: No space left on device\n"
    )
    assert _reason(log) == "Error writing trailer: No space left on device"
    assert _reason("[vf#0:0 @ 0x1] first\n[out#0/mp4 @ 0x2] the last one\n") == "the last one"
    assert _reason("") == "no message"


def test_criteria_pass_and_fail_with_their_values(suite, tmp_path, capsys):
    assert run_cli(tmp_path, str(suite / "c.yaml")) == 0
    (suite / "c.yaml").write_text(SCENARIO.format(name="c") + "criteria: {settling_time: {max: 0.5}}\n")
    assert run_cli(tmp_path, str(suite / "c.yaml")) == 1
    assert "criterion failed: robot: settling_time = " in capsys.readouterr().out


def test_a_null_metric_fails_its_criterion(suite, tmp_path, capsys):
    text = SCENARIO.format(name="c").replace("duration: 3", "duration: 0.5")
    (suite / "c.yaml").write_text(text + "criteria: {settling_time: {max: 10}}\n")
    assert run_cli(tmp_path, str(suite / "c.yaml")) == 1
    assert "settling_time = null, expected <= 10 s" in capsys.readouterr().out


def test_seeds_run_each_seed_and_compare_medians(suite, tmp_path):
    text = SCENARIO.format(name="n").replace(
        "robot:\n", "robot:\n  sensors: {encoders: {scale_error: [0.02, 0.0]}}\n  estimator: odometry\n"
    )
    (suite / "n.yaml").write_text(text)
    summary = tmp_path / "s.json"
    assert run_cli(tmp_path, str(suite / "n.yaml"), "--seeds", "3", "--json", str(summary)) == 0
    folders = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert folders == ["n__seed=0", "n__seed=1", "n__seed=2", "report"]  # report/: the HTML report
    (row,) = json.loads(summary.read_text())["rows"]
    assert row["seeds"] == 3


def test_bless_then_check_catches_a_changed_gain(suite, tmp_path, capsys):
    baselines = tmp_path / "baselines"
    assert run_cli(tmp_path, "bless", str(suite / "a.yaml"), "--baselines", str(baselines)) == 0
    stored = json.loads((baselines / "a.json").read_text())
    assert stored["seeds"] == 1 and "rms_position_error" in stored["robots"]["robot"]
    assert run_cli(tmp_path, "check", str(suite / "a.yaml"), "--baselines", str(baselines)) == 0
    capsys.readouterr()
    junit = tmp_path / "j.xml"
    changed = ["--set", "controller.g_init=10", "--junit", str(junit)]
    assert run_cli(tmp_path, "check", str(suite / "a.yaml"), "--baselines", str(baselines), *changed) == 1
    out = capsys.readouterr().out
    line = next(line for line in out.splitlines() if "g_final (median)" in line)
    assert "baseline 30" in line and "now 10" in line and "allowed" in line and line.endswith("REGRESSION")
    failure = ET.parse(junit).getroot().find("testcase/failure")
    assert "g_final (median)" in failure.get("message")


def test_a_missing_baseline_is_new_in_every_report_and_strict_fails_it(suite, tmp_path, capsys):
    junit, md, summary = tmp_path / "j.xml", tmp_path / "r.md", tmp_path / "s.json"
    reports = ["--junit", str(junit), "--markdown", str(md), "--json", str(summary)]
    check = ["check", str(suite / "a.yaml"), "--baselines", str(tmp_path / "none"), *reports]
    assert run_cli(tmp_path, *check) == 0
    out = capsys.readouterr().out
    assert re.search(r"^a\s+robot\s.*new$", out, re.M) and "a / robot: new: no baseline" in out
    root = ET.parse(junit).getroot()
    assert root.get("skipped") == "1" and root.find("testcase/skipped").get("type") == "new"
    assert "🆕 new" in md.read_text() and "no baseline" in md.read_text()
    assert json.loads(summary.read_text())["rows"][0]["status"] == "new"
    assert run_cli(tmp_path, *check, "--strict") == 1
    assert "a / robot: new (--strict fails it): no baseline" in capsys.readouterr().out
    assert ET.parse(junit).getroot().get("failures") == "1"


def test_a_corrupt_baseline_is_an_error_naming_the_file_not_a_traceback(suite, tmp_path, capsys):
    baselines = tmp_path / "baselines"
    baselines.mkdir()
    (baselines / "a.json").write_text('{"version": 1, "seeds"')
    assert run_cli(tmp_path, "check", str(suite / "a.yaml"), "--baselines", str(baselines)) == 1
    out = capsys.readouterr().out
    assert (
        re.search(r"^a\s+robot\s.*error$", out, re.M)
        and f"baseline {baselines / 'a.json'} is unreadable" in out
    )


def test_bless_of_a_diverged_run_writes_no_baseline(suite, tmp_path, capsys):
    (suite / "away.yaml").write_text(SCENARIO.format(name="away") + "guards: {bounds: 1.0}\n")
    baselines = tmp_path / "baselines"
    assert run_cli(tmp_path, "bless", str(suite / "away.yaml"), "--baselines", str(baselines)) == 1
    assert not (baselines / "away.json").exists() and "not blessed: a run failed" in capsys.readouterr().out


def test_check_with_other_seeds_than_the_baseline_is_an_error(suite, tmp_path, capsys):
    baselines = ["--baselines", str(tmp_path / "baselines")]
    assert run_cli(tmp_path, "bless", str(suite / "a.yaml"), "--seeds", "2", *baselines) == 0
    assert run_cli(tmp_path, "check", str(suite / "a.yaml"), "--seeds", "1", *baselines) == 1
    assert "was made over seeds [0, 1], this run has seeds [0]" in capsys.readouterr().out


@pytest.mark.parametrize("paths", [["{tmp}/nothing/*.yaml"], ["{tmp}/empty"]])
def test_nothing_to_run_exits_2(tmp_path, capsys, paths):
    (tmp_path / "empty").mkdir()
    assert run_cli(tmp_path, *(p.format(tmp=tmp_path) for p in paths)) == 2
    assert "nothing to run" in capsys.readouterr().err


def test_lint_of_nothing_exits_2(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    assert main(["lint", str(tmp_path / "empty")]) == 2
    assert "nothing to check: no scenario files in" in capsys.readouterr().err


def test_a_seed_count_below_one_is_a_usage_error(suite, tmp_path):
    with pytest.raises(SystemExit) as exit_:
        run_cli(tmp_path, str(suite / "a.yaml"), "--seeds", "-1")
    assert exit_.value.code == 2


def test_seeds_above_a_scenarios_limit_are_refused_before_anything_runs(suite, tmp_path, capsys):
    (suite / "b.yaml").write_text(SCENARIO.format(name="b") + "limits: {seeds: 3}\n")
    (suite / "c.yaml").write_text(SCENARIO.format(name="c") + "matrix: {controller.mu: [0.1, 0.2]}\n")
    assert run_cli(tmp_path, str(suite), "--seeds", "101") == 2
    lines = capsys.readouterr().err.splitlines()
    assert lines == [
        f"{suite / name}.yaml: --seeds 101 exceeds the scenario's limit of {limit} seeds "
        "(raise it with limits: {seeds: N} in the scenario)"
        for name, limit in [("a", 100), ("b", 3), ("c", 100)]  # one line for c's two variants
    ]
    assert not (tmp_path / "out").exists()
    capsys.readouterr()
    assert run_cli(tmp_path, str(suite / "a.yaml"), "--seeds", "4", "--jobs", "1") == 0  # within: runs


def test_markdown_report(suite, tmp_path):
    md = tmp_path / "r.md"
    assert run_cli(tmp_path, str(suite / "a.yaml"), "--markdown", str(md)) == 0
    lines = md.read_text().splitlines()
    assert lines[0].startswith("| scenario | robot | rms err (cm)") and "⚪ unchecked" in lines[2]


def test_ctrl_c_keeps_the_finished_results(suite, tmp_path, monkeypatch, capsys):
    real = batch.run_job
    calls = []

    def interrupt_second(job):
        calls.append(job.scenario.name)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(job)

    monkeypatch.setattr(batch, "run_job", interrupt_second)
    summary = tmp_path / "s.json"
    assert run_cli(tmp_path, str(suite), "--jobs", "1", "--json", str(summary)) == 130
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["a", "report"]
    assert "interrupted by SIGINT: 2 of 3 rows not run" in capsys.readouterr().err
    assert [r["status"] for r in json.loads(summary.read_text())["rows"]] == [
        "unchecked",
        "not run",
        "not run",
    ]


def test_a_folder_of_the_user_s_made_where_a_run_writes_while_it_runs_is_kept(
    suite, tmp_path, monkeypatch, capsys
):
    """The batch swaps a run's folder in as it hears the run: a folder made at its place meanwhile
    (not the runner's) is not replaced; the run is a crashed one saying why, and nothing is left staged."""
    real = batch.run_job

    def meanwhile(job):
        result = real(job)
        (job.out_root / job.scenario.name).mkdir(parents=True)
        (job.out_root / job.scenario.name / "notes.txt").write_text("mine")
        return result

    monkeypatch.setattr(batch, "run_job", meanwhile)
    assert run_cli(tmp_path, str(suite / "a.yaml"), "--jobs", "1") == 1
    out = tmp_path / "out"
    assert [p.name for p in (out / "a").iterdir()] == ["notes.txt"] and not list(out.glob(".*"))
    lines = capsys.readouterr().out
    why = f"will not replace {out / 'a'}/: it is not a results folder of the runner"
    assert f"a: failed: cannot write the results: {why} (it has no .runner-results marker)\n" in lines


def tree(folder):
    """Every file under `folder` with its bytes."""
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture
def kept(tmp_path):
    """An --out folder holding other things: they must stay byte for byte."""
    out = tmp_path / "out"
    (out / "other").mkdir(parents=True)
    (out / "other" / "metrics.json").write_text('{"mine": 1}')
    (out / "notes.txt").write_text("keep me")
    (out / ".hidden").write_text("and me")
    return out


@pytest.mark.parametrize(
    "file, text, says",
    [
        ("dot.yaml", 'name: "."\n', "may not be empty or start with '.' (got '.')"),
        ("dots.yaml", 'name: ".."\n', "may not be empty or start with '.' (got '..')"),
        ("..yaml", "", "may not be empty or start with '.' (got '.')"),  # no name: the file's stem
        ("slash.yaml", 'name: "a/b"\n', "may only hold letters, digits and _ . = - (got 'a/b')"),
        ("long.yaml", f"name: {'x' * 101}\n", "may be at most 100 characters (got 101)"),
        ("group.yaml", 'group: "/../../x"\n', "group: may only hold letters"),
        ("report.yaml", "", "(name report) and the batch (its HTML report) would both write report/"),
    ],
)
def test_a_name_that_is_not_a_folder_of_its_own_is_refused(tmp_path, kept, capsys, file, text, says):
    folder = tmp_path / "in"
    folder.mkdir()
    (folder / file).write_text(text + SCENARIO.format(name="n").replace("name: n\n", ""))
    before = tree(kept)
    assert run_cli(tmp_path, str(folder)) == 2
    assert tree(kept) == before and not (tmp_path / "x").exists()
    assert says in capsys.readouterr().err


def test_a_run_replaces_only_its_own_folder(suite, tmp_path, kept):
    before = tree(kept)
    assert run_cli(tmp_path, str(suite / "a.yaml")) == 0
    assert run_cli(tmp_path, str(suite / "a.yaml")) == 0  # replacing its own older folder
    after = tree(kept)
    assert {k: v for k, v in after.items() if k.parts[0] not in ("a", "report")} == before
    assert sorted(p.name for p in kept.iterdir()) == [".hidden", "a", "notes.txt", "other", "report"]


@pytest.mark.parametrize("twin", ["file", "matrix", "seed"])
def test_two_runs_writing_one_folder_are_refused_before_anything_runs(suite, tmp_path, capsys, twin):
    if twin == "file":
        (suite / "z.yaml").write_text(SCENARIO.format(name="a"))
        expected = [str(suite / "z.yaml"), str(suite / "a.yaml"), "would both write a/"]
    elif twin == "matrix":
        (suite / "z.yaml").write_text(SCENARIO.format(name="m") + "matrix: {controller.mu: [0.1, 0.1]}\n")
        expected = [str(suite / "z.yaml"), "would both write m__mu=0.1/"]
    else:
        (suite / "z.yaml").write_text(SCENARIO.format(name="b__seed=1"))
        (suite / "b.yaml").write_text(SCENARIO.format(name="b") + "seeds: 2\n")
        expected = [str(suite / "z.yaml"), str(suite / "b.yaml"), "would both write b__seed=1/"]
    assert run_cli(tmp_path, str(suite)) == 2
    err = capsys.readouterr().err
    assert all(text in err for text in expected), err
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_results_inside_a_scanned_folder_are_not_scenarios(suite, tmp_path, capsys):
    args = [str(suite), "--out", str(suite / "results"), "--no-video", "--no-figures"]
    assert main(args) == 0
    assert main(args) == 0
    assert main([str(suite), "--out", str(tmp_path / "elsewhere"), "--no-video", "--no-figures"]) == 0
    runs = [line for line in capsys.readouterr().out.splitlines() if " s: robot rms " in line]
    assert len(runs) == 9  # a, b, c three times; never results/*/scenario.resolved.yaml


def test_stale_staging_is_removed_by_the_next_run_and_live_staging_kept(suite, tmp_path, capsys):
    import os

    out = tmp_path / "out"
    dead, live = out / ".x.partial-999999999", out / f".y.partial-{os.getpid()}"
    for folder in (dead, live):
        folder.mkdir(parents=True)
        (folder / "trace.npz").write_bytes(b"half")
    (out / ".z.json.partial-999999999").write_text("half a report")
    assert run_cli(tmp_path, str(suite / "a.yaml")) == 0
    line = next(line for line in capsys.readouterr().out.splitlines() if "stale" in line)
    assert line.startswith("removed 2 stale staging leftover(s)") and ".x.partial-999999999" in line
    assert sorted(p.name for p in out.iterdir()) == [live.name, "a", "report"]


@pytest.mark.parametrize("where", ["out", "junit", "json", "markdown"])
def test_unwritable_outputs_are_refused_before_simulating(suite, tmp_path, monkeypatch, capsys, where):
    monkeypatch.setattr(batch, "run", lambda *a, **k: pytest.fail("simulated"))
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    paths = {"out": str(tmp_path / "out"), where: str(blocker / "x")}
    if where == "json":
        paths["json"] = str(tmp_path)  # a directory
    args = [str(suite / "a.yaml"), "--out", paths.pop("out"), "--no-video"]
    args += [f"--{flag}={path}" for flag, path in paths.items()]
    assert main(args) == 2
    assert "cannot write" in capsys.readouterr().err


def test_run_json_says_what_was_simulated_after_a_divergence(suite, tmp_path):
    line = "name: away\nduration: 3\npath: {type: line, speed: 0.5}\nguards: {bounds: 0.5}\n"
    (suite / "away.yaml").write_text(line)
    assert run_cli(tmp_path, str(suite / "away.yaml")) == 1
    info = json.loads((tmp_path / "out" / "away" / "run.json").read_text())
    failure = json.loads((tmp_path / "out" / "away" / "metrics.json").read_text())["failure"]
    when = float(re.search(r"at t = ([0-9.]+) s", failure).group(1))
    assert 0.5 < when < 2.5 and info["simulated_time_s"] == pytest.approx(when, abs=1e-9)
    assert info["real_time_factor"] == pytest.approx(info["simulated_time_s"] / info["wall_time_s"])


def test_junit_counts_a_multi_robot_scenario_once(tmp_path):
    folder = tmp_path / "suite"
    folder.mkdir()
    robot = "  - {{name: {n}, initial_pose: {{x: {x}}}, path: {{type: line, speed: 0.2}}}}\n"
    (folder / "pair.yaml").write_text(
        "name: pair\nduration: 2\nrobots:\n" + robot.format(n="p", x=0.0) + robot.format(n="q", x=1.0)
    )
    junit, summary = tmp_path / "j.xml", tmp_path / "s.json"
    assert run_cli(tmp_path, str(folder), "--junit", str(junit), "--json", str(summary)) == 0
    wall = json.loads(summary.read_text())["rows"][0]["wall_time"]  # the scenario's, both robots in it
    suite = ET.parse(junit).getroot()
    cases = [float(c.get("time")) for c in suite]
    assert len(cases) == 2 and float(suite.get("time")) == pytest.approx(wall, abs=1e-3)
    assert sum(cases) == pytest.approx(wall, abs=2e-3)


# Only results folders are replaced (issue 18).

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture
def repo_copy(tmp_path, monkeypatch):
    """A copy of the repository's sources (not its environment), as the working directory."""
    copy = tmp_path / "repo"
    skip = shutil.ignore_patterns(".venv", ".git", "__pycache__", "videos", "*.egg-info", ".*cache")
    shutil.copytree(REPO, copy, ignore=skip)
    monkeypatch.chdir(copy)
    return copy


@pytest.mark.parametrize(
    "out, name, refused",
    [("scenarios", "paper", "scenarios/paper/"), (".", "runner", "runner/"), (".", "tests", "tests/")],
)
def test_a_scenario_named_like_a_source_folder_deletes_nothing(repo_copy, capsys, out, name, refused):
    before = tree(repo_copy)
    args = ["scenarios/circle.yaml", "--out", out, "--set", f"name={name}", "--set", "duration=0.5"]
    assert main([*args, "--no-video", "--no-figures"]) == 2
    assert tree(repo_copy) == before and not (repo_copy / out / "report").exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"will not replace {refused}" in err[0].replace("./", "")
    assert err[0].startswith(f"scenarios/circle.yaml (name {name}): ") and ".runner-results" in err[0]


@pytest.mark.parametrize("what", ["report folder", "file", "link", "consistency folder"])
def test_every_folder_a_batch_would_write_is_checked_before_anything_runs(
    suite, tmp_path, kept, monkeypatch, capsys, what
):
    monkeypatch.setattr(batch, "run", lambda *a, **k: pytest.fail("simulated"))
    args = [str(suite / "a.yaml")]
    if what == "report folder":
        (kept / "report").mkdir()
        (kept / "report" / "index.html").write_text("my own page")
        folder = kept / "report"
    elif what == "file":
        (kept / "a").write_text("a file named like the run")
        folder = kept / "a"
    elif what == "link":
        (kept / "a").symlink_to(kept / "other")
        folder = kept / "a"
    else:
        (kept / "a__consistency").mkdir()
        (kept / "a__consistency" / "draft.txt").write_text("mine")
        folder, args = kept / "a__consistency", [*args, "--seeds", "2"]
    before = tree(kept)
    assert run_cli(tmp_path, *args) == 2
    assert tree(kept) == before
    assert f"will not replace {folder}/" in capsys.readouterr().err


def test_results_folders_of_an_earlier_version_and_empty_folders_are_replaced(suite, tmp_path, capsys):
    """0.1 wrote no marker: its run folders (metrics.json, trace.npz, scenario.resolved.yaml) and
    report folders (index.html, rows.json) are recognised, so an upgrade is not refused forever."""
    out = tmp_path / "out"
    (out / "a").mkdir(parents=True)
    for name in ("metrics.json", "trace.npz", "scenario.resolved.yaml", "timeseries.csv"):
        (out / "a" / name).write_text("0.1")
    (out / "report").mkdir()
    for name in ("index.html", "rows.json"):
        (out / "report" / name).write_text("0.1")
    (out / "b").mkdir()  # empty: nothing to lose
    assert run_cli(tmp_path, str(suite / "a.yaml"), str(suite / "b.yaml")) == 0
    for folder, kind in (("a", "run"), ("b", "run"), ("report", "report")):
        marker = json.loads((out / folder / ".runner-results").read_text())
        assert marker == {"runner": __version__, "kind": kind}
    assert json.loads((out / "a" / "metrics.json").read_text())["robots"]  # the new run's
    assert run_cli(tmp_path, str(suite / "a.yaml")) == 0  # and its own folder again


def test_the_api_never_replaces_a_folder_that_is_not_the_runners(tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("years of work")
    with pytest.raises(FileExistsError, match="will not replace .*mine/: it is not a results folder"):
        batch_results.write_folder(mine, {"metrics.json": b"{}"})
    assert [p.name for p in tmp_path.iterdir()] == ["mine"]
    assert [p.name for p in mine.iterdir()] == ["thesis.tex"]


def test_runner_report_writes_into_no_folder_of_the_users(suite, tmp_path, capsys):
    assert run_cli(tmp_path, str(suite / "a.yaml")) == 0
    mine = tmp_path / "site"
    mine.mkdir()
    (mine / "index.html").write_text("my home page")
    assert main(["report", str(tmp_path / "out"), "--out", str(mine)]) == 2
    assert (mine / "index.html").read_text() == "my home page" and len(list(mine.iterdir())) == 1
    assert "cannot write the HTML report" in capsys.readouterr().err
    assert main(["report", str(tmp_path / "out"), "--out", str(tmp_path / "new")]) == 0


# Full disks while reports and comparison figures are written (issue 18).


def disk_full(path):
    raise OSError(errno.ENOSPC, "No space left on device", str(path))


@pytest.mark.parametrize("full", ["junit", "json", "markdown"])
def test_a_report_on_a_full_disk_is_one_line_exit_1_and_the_others_are_written(
    suite, tmp_path, monkeypatch, capsys, full
):
    from runner.report import formats

    real = formats.write_report
    paths = {"junit": tmp_path / "j.xml", "json": tmp_path / "s.json", "markdown": tmp_path / "r.md"}

    def write(path, text):
        return disk_full(path) if path == paths[full] else real(path, text)

    monkeypatch.setattr(formats, "write_report", write)
    flags = [f"--{kind}={path}" for kind, path in paths.items()]
    assert run_cli(tmp_path, str(suite / "a.yaml"), *flags) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"{paths[full]}: cannot write: No space left on device"]
    assert not paths[full].exists() and (tmp_path / "out" / "report" / "index.html").is_file()
    written = {kind: path for kind, path in paths.items() if kind != full}
    if "junit" in written:
        assert ET.parse(written["junit"]).getroot().get("tests") == "1"
    if "json" in written:
        assert json.loads(written["json"].read_text())["rows"][0]["status"] == "unchecked"


def test_comparison_figures_on_a_full_disk_are_one_line_and_the_other_group_is_drawn(
    tmp_path, monkeypatch, capsys
):
    from runner.figures import plots

    folder = tmp_path / "suite"
    folder.mkdir()
    for group in ("g1", "g2"):
        text = SCENARIO.format(name=group).replace("duration: 3", "duration: 0.5")
        text += f"group: {group}\nmatrix: {{controller.mu: [0.1, 0.3]}}\n"
        (folder / f"{group}.yaml").write_text(text)

    def figures(traces, out_dir):  # stands for matplotlib: the batch's handling is what is tested here
        if out_dir.name == "compare-g1":
            disk_full(out_dir / "compare_trajectory.pdf")
        (out_dir / "compare_trajectory.png").write_bytes(b"png")
        return [out_dir / "compare_trajectory.png"]

    monkeypatch.setattr(plots, "write_figures", lambda trace, out_dir: [])
    monkeypatch.setattr(plots, "write_comparison_figures", figures)
    summary = tmp_path / "s.json"
    assert main([str(folder), "--out", str(tmp_path / "out"), "--no-video", "--json", str(summary)]) == 0
    out, err = capsys.readouterr()
    compare = tmp_path / "out" / "compare-g1"
    assert err.strip().splitlines() == [
        f"cannot write the comparison figures in {compare}/: [Errno 28] No space left on device: "
        f"'{compare / 'compare_trajectory.pdf'}'"
    ]
    assert f"comparison figures -> {tmp_path / 'out' / 'compare-g2'}/" in out
    assert (tmp_path / "out" / "compare-g2" / "compare_trajectory.png").is_file()
    marker = json.loads((tmp_path / "out" / "compare-g2" / ".runner-results").read_text())
    assert marker["kind"] == "comparison" and len(json.loads(summary.read_text())["rows"]) == 4


def test_a_stop_signal_while_the_reports_are_written_exits_with_it_and_every_report_is_whole(
    suite, tmp_path, monkeypatch, capsys
):
    """The signal comes once every run has ended: the reports are still all written, whole, and the
    exit code says the batch was stopped."""
    import os
    import signal

    from runner.report import formats

    real, calls = formats.write_report, []

    def signalled(path, text):
        calls.append(path)
        if len(calls) == 1:
            os.kill(os.getpid(), signal.SIGTERM)
        real(path, text)

    monkeypatch.setattr(formats, "write_report", signalled)
    junit, summary, md = tmp_path / "j.xml", tmp_path / "s.json", tmp_path / "r.md"
    flags = ["--junit", str(junit), "--json", str(summary), "--markdown", str(md)]
    assert run_cli(tmp_path, str(suite / "a.yaml"), *flags) == 143
    assert len(calls) == 3 and ET.parse(junit).getroot().get("tests") == "1"
    assert json.loads(summary.read_text())["rows"][0]["status"] == "unchecked"
    assert md.read_text().startswith("| scenario") and "Traceback" not in capsys.readouterr().err
