"""Batches, criteria, seeds, baselines and CI reports, through the CLI as a CI job would use them."""

import json
import re
import xml.etree.ElementTree as ET

import pytest

from runner.batch import jobs as batch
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
    assert rows["b"]["status"] == "error" and rows["a"]["status"] == "passed"


def test_criteria_pass_and_fail_with_their_values(suite, tmp_path, capsys):
    assert run_cli(tmp_path, str(suite / "c.yaml")) == 0
    (suite / "c.yaml").write_text(SCENARIO.format(name="c") + "criteria: {settling_time: {max: 0.5}}\n")
    assert run_cli(tmp_path, str(suite / "c.yaml")) == 1
    assert "criterion failed: robot: settling_time = " in capsys.readouterr().out


def test_a_null_metric_fails_its_criterion(suite, tmp_path, capsys):
    text = SCENARIO.format(name="c").replace("duration: 3", "duration: 0.5")
    (suite / "c.yaml").write_text(text + "criteria: {settling_time: {max: 10}}\n")
    assert run_cli(tmp_path, str(suite / "c.yaml")) == 1
    assert "settling_time = null s, expected <= 10" in capsys.readouterr().out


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


def test_a_missing_baseline_is_reported_not_a_crash(suite, tmp_path, capsys):
    assert run_cli(tmp_path, "check", str(suite / "a.yaml"), "--baselines", str(tmp_path / "none")) == 1
    assert "a: no baseline" in capsys.readouterr().err


def test_markdown_report(suite, tmp_path):
    md = tmp_path / "r.md"
    assert run_cli(tmp_path, str(suite / "a.yaml"), "--markdown", str(md)) == 0
    lines = md.read_text().splitlines()
    assert lines[0].startswith("| scenario | robot | rms err (cm)") and "✅ passed" in lines[2]


def test_ctrl_c_keeps_the_finished_results(suite, tmp_path, monkeypatch, capsys):
    real = batch.run_job
    calls = []

    def interrupt_second(job):
        calls.append(job.scenario.name)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(job)

    monkeypatch.setattr(batch, "run_job", interrupt_second)
    assert run_cli(tmp_path, str(suite), "--jobs", "1") == 130
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["a"]
    assert "interrupted" in capsys.readouterr().err
