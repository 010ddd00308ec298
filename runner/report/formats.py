"""Batch reports: the summary table, JUnit XML, a JSON summary and a Markdown table.

Every report lists one row (one JUnit testcase) per scenario variant and robot. A variant that
crashed still gets its rows, with the reason, so the files are well formed whatever happened.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import TYPE_CHECKING

from runner.results import write_atomically

if TYPE_CHECKING:
    from runner.batch.jobs import Outcome

#: (header, metric, scale, format) of the key metrics in tables.
KEY_METRICS = (
    ("rms err (cm)", "rms_position_error", 100.0, "{:.2f}"),
    ("final err (cm)", "final_position_error", 100.0, "{:.2f}"),
    ("IAE (m s)", "iae_position_error", 1.0, "{:.3f}"),
    ("settle (s)", "settling_time", 1.0, "{:.1f}"),
    ("g final", "g_final", 1.0, "{:.2f}"),
    ("g settle (s)", "g_settling_time", 1.0, "{:.1f}"),
)


def rows(outcomes: list[Outcome], comparisons: dict[str, list] | None = None) -> list[dict]:
    """One row per variant and robot: names, key metric medians, status and the reasons for a failure."""
    out = []
    for outcome in outcomes:
        medians = outcome.median_metrics
        robots = list(medians["robots"]) if medians else [r.name for r in outcome.scenario.robots]
        regressions = [c for c in (comparisons or {}).get(outcome.name, []) if not c.passed]
        for robot in robots:
            values = medians["robots"][robot] if medians else {}
            reasons = [text for who, text in outcome.failures if who in (robot, None)]
            reasons += [f"regression: {c.line()}" for c in regressions if c.robot in (robot, None)]
            out.append(
                {
                    "scenario": outcome.name,
                    "variant": outcome.scenario.variant,
                    "robot": robot,
                    "seeds": len(outcome.results),
                    "metrics": {metric: values.get(metric) for _, metric, _, _ in KEY_METRICS},
                    "status": "passed" if not reasons else ("error" if medians is None else "failed"),
                    "reasons": reasons,
                    "wall_time": sum(r.wall_time for r in outcome.results),
                }
            )
    return out


def table(report_rows: list[dict]) -> str:
    """The summary table printed at the end of a batch."""
    header = ["scenario", "robot", *(h for h, _, _, _ in KEY_METRICS), "status"]
    lines = [header] + [
        [
            r["scenario"],
            r["robot"],
            *(_cell(r["metrics"][m], s, f) for _, m, s, f in KEY_METRICS),
            r["status"],
        ]
        for r in report_rows
    ]
    widths = [max(len(line[i]) for line in lines) for i in range(len(header))]
    text = ["  ".join(cell.ljust(w) for cell, w in zip(line, widths, strict=True)).rstrip() for line in lines]
    text.insert(1, "  ".join("-" * w for w in widths))
    for r in report_rows:
        text += [f"  {r['scenario']} / {r['robot']}: {reason}" for reason in r["reasons"]]
    return "\n".join(text)


def _cell(value, scale: float, fmt: str) -> str:
    return "-" if value is None else fmt.format(value * scale)


def markdown(report_rows: list[dict]) -> str:
    """A Markdown table for a pull-request comment."""
    header = ["scenario", "robot", *(h for h, _, _, _ in KEY_METRICS), "status"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in report_rows:
        cells = [r["scenario"], r["robot"], *(_cell(r["metrics"][m], s, f) for _, m, s, f in KEY_METRICS)]
        status = {"passed": "✅ passed", "failed": "❌ failed", "error": "💥 error"}[r["status"]]
        lines.append("| " + " | ".join([*cells, status]) + " |")
    failures = [
        f"- `{r['scenario']}` / `{r['robot']}`: {reason}" for r in report_rows for reason in r["reasons"]
    ]
    return "\n".join(lines + ([""] + failures if failures else [])) + "\n"


def junit(report_rows: list[dict]) -> str:
    """JUnit XML: a testcase per variant and robot, failures and errors with their reasons."""
    suite = ET.Element(
        "testsuite",
        name="runner",
        tests=str(len(report_rows)),
        failures=str(sum(r["status"] == "failed" for r in report_rows)),
        errors=str(sum(r["status"] == "error" for r in report_rows)),
        time=f"{sum(r['wall_time'] for r in report_rows):.3f}",
    )
    for r in report_rows:
        case = ET.SubElement(
            suite, "testcase", classname=r["scenario"], name=r["robot"], time=f"{r['wall_time']:.3f}"
        )
        if r["status"] != "passed":
            tag = "failure" if r["status"] == "failed" else "error"
            element = ET.SubElement(case, tag, message="; ".join(r["reasons"])[:1000], type=tag)
            element.text = "\n".join(r["reasons"])
        details = ET.SubElement(case, "system-out")
        details.text = json.dumps({"variant": r["variant"], "seeds": r["seeds"], "metrics": r["metrics"]})
    return ET.tostring(suite, encoding="unicode", xml_declaration=True) + "\n"


def write_report(path: Path, text: str) -> None:
    """Write a report file atomically."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    write_atomically(Path(path), lambda tmp: tmp.write_text(text, encoding="utf-8"))
