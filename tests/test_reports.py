"""The reports format the verdict's rows: they agree with each other and stay well formed whatever
the text (control characters, pipes, newlines, non-finite numbers)."""

import json
import xml.etree.ElementTree as ET

from runner.analysis.verdict import SeedRun, Variant, decide
from runner.report.formats import json_report, junit, markdown, table

NASTY = "bad\x01value | with\na newline & <tag> \x1b[31m"


def row(scenario="a", robot="robot", status="passed", reasons=(), wall=2.0, robots=1, **metrics):
    return {
        "scenario": scenario, "robot": robot, "variant": {}, "seeds": 1, "status": status,
        "reasons": list(reasons), "metrics": metrics, "wall_time": wall, "robots_in_scenario": robots,
        "baseline": None,
    }  # fmt: skip


def strict_json(text):
    def refuse(name):
        raise ValueError(name)

    return json.loads(text, parse_constant=refuse)


def test_every_report_shows_the_verdicts_status():
    metrics = {"units": {}, "robots": {"robot": {"rms_position_error": 0.1}}, "min_robot_distance": None}
    variants = [
        Variant("ok", {}, ("robot",), (0,), (SeedRun(0, "finished", metrics, None, 1.0),)),
        Variant("boom", {}, ("robot",), (0,), (SeedRun(0, "crashed", None, "crashed: boom", 1.0),)),
        Variant("away", {}, ("robot",), (0,), (SeedRun(0, "finished", metrics, "left the bounds", 1.0),)),
        Variant("later", {}, ("robot",), (0,), ()),
    ]
    rows = decide(variants, stopped=2).rows
    expected = {"ok": "passed", "boom": "error", "away": "failed", "later": "not run"}
    assert {r["scenario"]: r["status"] for r in rows} == expected
    lines = {line.split()[0]: line for line in table(rows).splitlines()[2:6]}
    assert all(lines[name].endswith(status) for name, status in expected.items())
    cases = {c.get("classname"): c for c in ET.fromstring(junit(rows))}
    tags = {name: [child.tag for child in case if child.tag != "system-out"] for name, case in cases.items()}
    assert tags == {"ok": [], "boom": ["error"], "away": ["failure"], "later": ["skipped"]}
    md = {line.split("|")[1].strip(): line for line in markdown(rows).splitlines()[2:6]}
    marks = {"passed": "✅", "error": "💥", "failed": "❌", "not run": "⏹"}
    assert all(marks[status] in md[name] for name, status in expected.items())
    assert {r["scenario"]: r["status"] for r in strict_json(json_report(rows))["rows"]} == expected


def test_junit_stays_well_formed_with_control_characters():
    text = junit([row(status="failed", reasons=[NASTY])])
    failure = ET.fromstring(text).find("testcase/failure")
    assert "bad\\x01value" in failure.get("message") and "\\x1b[31m" in failure.text
    assert "a newline & <tag>" in failure.text


def test_junit_times_are_per_scenario_not_per_robot():
    rows = [row("convoy", r, wall=90.0, robots=4) for r in ("a", "b", "c", "d")] + [row("b", wall=10.0)]
    suite = ET.fromstring(junit(rows))
    assert suite.get("time") == "100.000"
    assert [c.get("time") for c in suite] == ["22.500"] * 4 + ["10.000"]


def test_markdown_cells_and_reasons_are_escaped():
    text = markdown([row(status="failed", reasons=[NASTY])], message="stopped |\nhere")
    lines = text.splitlines()
    assert lines[2].count(" | ") == 8  # the cells of the header, no more
    reason = next(line for line in lines if line.startswith("- a / robot: "))
    assert "\\|" in reason and "<br>a newline &amp; &lt;tag&gt;" in reason and "\x01" not in reason
    assert lines[-1] == "stopped \\|<br>here"


def test_json_is_strict_with_non_finite_numbers_as_null_and_a_note():
    text = json_report([row(rms_position_error=float("inf"), g_final=float("nan"), settling_time=1.0)])
    content = strict_json(text)
    assert content["rows"][0]["metrics"] == {
        "rms_position_error": None,
        "g_final": None,
        "settling_time": 1.0,
    }
    assert content["notes"] == [
        "rows[0].metrics.rms_position_error was inf, written as null",
        "rows[0].metrics.g_final was nan, written as null",
    ]
