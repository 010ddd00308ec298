"""The HTML report: one page, `report/index.html`, beside the results folders it shows.

It formats verdict rows (as `runner.analysis.verdict.decide` gives them: scenario, variant, robot,
seeds, metrics, status, reasons, wall_time; optionally `aggregated` and `partial` (metrics over
fewer seeds than asked; rows.json of older versions has neither) and `baseline`, a list of
{metric, statistic, baseline, now, allowed, passed}) and reads, per scenario, its results folder:
video (with a poster frame), figures, metrics.json (units and meanings from the metric registry)
and the disturbance events of trace.npz; a variant of several seeds also gets the median and range
of its key metrics over them and its Monte Carlo consistency figures. Nothing is decided here.

It shows this batch only: the folders it is given (its variants' seeds, the comparison and
consistency folders this batch wrote), never whatever else an earlier batch left in `--out`.
Failed and error rows come first (the order of STATUSES); the status is the first column and stays
in view when a narrow screen scrolls the table.

Self-contained: inline CSS, no script, no network; every link is relative (file:// and a static
server both work) and every text is HTML-escaped. The rows and folders are kept in
`report/rows.json`, so `runner report` can render the page again later.
"""

from __future__ import annotations

import html
import json
import os
import subprocess
from pathlib import Path
from urllib.parse import quote

import numpy as np
import yaml

from runner.analysis.registry import METRICS, ROBOT_METRICS
from runner.analysis.verdict import STATUSES
from runner.batch.plan import consistency_folder
from runner.figures import COMPARISON_FIGURES, RUN_FIGURES
from runner.figures.labels import join, variant_factors, variant_label
from runner.report.formats import KEY_METRICS
from runner.results import write_atomically

ROWS_FILE = "rows.json"
#: libyaml's safe loader where PyYAML has it: the same values, read 8 times faster (a batch's report
#: reads every run's scenario.resolved.yaml after the last run, while nothing else runs).
SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
CONSISTENCY = consistency_folder("")  # the suffix of a variant's consistency folder
NOT_JUDGED = "not judged"  # a folder shown without a recorded verdict
#: What a figure's PNG is linked to beside it when written: its PDF, and Table 1's CSV and Markdown.
ALSO_AS = (".pdf", ".csv", ".md")
STATUS_CLASS = {"passed": "pass", "failed": "fail", "error": "err", "not run": "none", "new": "new",
                "unchecked": "unch", NOT_JUDGED: "none"}  # fmt: skip

CSS = """
body{font:15px/1.45 system-ui,sans-serif;margin:0 auto;max-width:1180px;padding:0 16px 48px;color:#222}
h1{font-size:1.5em}h2{font-size:1.25em;margin-top:2.2em;border-top:1px solid #ccc;padding-top:.8em}
h3{font-size:1.05em;margin:1.2em 0 .4em}
.scroll{overflow-x:auto}table{border-collapse:collapse;font-size:.9em}
th,td{padding:3px 8px;border-bottom:1px solid #e3e3e3;text-align:left;vertical-align:top}
td.n{text-align:right;font-variant-numeric:tabular-nums}th{background:#f4f4f4}
.badge{display:inline-block;padding:0 7px;border-radius:9px;font-weight:600;font-size:.85em}
.pass{background:#d9f2dd;color:#11621f}.fail{background:#fbdada;color:#8f1010}
.err{background:#e8d6f5;color:#53137a}.none{background:#eee;color:#444}
.new{background:#d6e6fa;color:#0b3d7a}.unch{background:#fdf1c7;color:#5e4600}
.verdict td{white-space:nowrap}
.verdict td.name{white-space:normal;overflow-wrap:anywhere;min-width:7em;max-width:22em}
.verdict tr>:first-child{position:sticky;left:0;z-index:1;background:#fff}
.verdict th:first-child{background:#f4f4f4}
.verdict .reasons>td{position:static;white-space:normal}
.reasons td{border-bottom:1px solid #ccc;padding-top:0}.reasons ul{margin:0 0 4px;padding-left:20px}
.reasons td>div{position:sticky;left:8px;max-width:calc(100vw - 48px);overflow-wrap:anywhere}
h2,h3,p,figcaption{overflow-wrap:anywhere}
.bad{color:#8f1010;font-weight:600}.muted{color:#666}
.media{display:flex;flex-wrap:wrap;gap:12px;align-items:flex-start}
video{max-width:100%;height:auto;background:#000}
.figs{display:grid;grid-template-columns:repeat(auto-fill,minmax(300px,1fr));gap:10px}
figure{margin:0}figure img{width:100%;height:auto;border:1px solid #ddd}
figcaption{font-size:.85em;color:#555}
"""


def write_html_report(
    report_dir: Path,
    report_rows: list[dict],
    folders: dict[str, list[Path]],
    comparisons: dict[str, Path] | None = None,
    consistency: dict[str, Path] | None = None,
) -> Path:
    """Write `report_dir`/index.html (and rows.json, poster frames) for these rows; returns the page.

    `folders` maps each row's scenario (variant) to its results folders, one per seed in seed order
    (the first is the one shown; none: nothing was written); `comparisons` each group to the
    comparison folder and `consistency` each variant to the consistency folder this batch wrote.
    """
    report_dir = Path(report_dir)
    (report_dir / "media").mkdir(parents=True, exist_ok=True)
    comparisons, consistency = comparisons or {}, consistency or {}
    rel = lambda f: _rel(f, report_dir)  # noqa: E731
    kept = {"rows": report_rows, "folders": {s: [rel(f) for f in fs or []] for s, fs in folders.items()},
            "comparisons": {g: rel(f) for g, f in comparisons.items()},
            "consistency": {v: rel(f) for v, f in consistency.items()}}  # fmt: skip
    _write(report_dir / ROWS_FILE, json.dumps(kept, indent=2, default=str) + "\n")
    report_rows = sorted(report_rows, key=_severity)
    scenarios = list(dict.fromkeys(r["scenario"] for r in report_rows))
    parts = [_verdict_table(report_rows, scenarios)]
    for index, scenario in enumerate(scenarios):
        seeds = [Path(f) for f in folders.get(scenario) or []]
        parts.append(_scenario_section(index, scenario, seeds, consistency.get(scenario), report_dir))
    parts += [_comparison(group, Path(folder), report_dir) for group, folder in comparisons.items()]
    page = report_dir / "index.html"
    _write(page, _page("".join(parts), report_rows))
    return page


def folders_of(rows: list[dict], results: list) -> dict[str, list[Path]]:
    """Each row's scenario and the results folders of its seeds that this batch wrote, in seed order."""
    written: dict[str, list[Path]] = {}
    for result in sorted(results, key=lambda r: r.seed):
        if result.out_dir:
            written.setdefault(result.group, []).append(Path(result.out_dir))
    return {row["scenario"]: written.get(row["scenario"], []) for row in rows}


def batch_folders(written: list[Path]) -> dict[str, dict[str, Path]]:
    """The comparison and consistency folders among the files a batch wrote, by group and by variant:
    the keyword arguments of `write_html_report` (only this batch's, not what `--out` held before)."""
    folders = sorted({Path(p).parent for p in written})
    return {
        "comparisons": {f.name.removeprefix("compare-"): f for f in folders if f.name.startswith("compare-")},
        "consistency": {f.name.removesuffix(CONSISTENCY): f for f in folders if f.name.endswith(CONSISTENCY)},
    }


def _severity(row: dict) -> int:
    """A row's place in the table: the order of STATUSES (most severe first), then "not judged"."""
    order = list(STATUSES)
    return order.index(row["status"]) if row["status"] in order else len(order)


def read_results(dirs: list[Path]) -> tuple[list[dict], dict[str, list[Path]], dict[str, dict[str, Path]]]:
    """Rows, folders and the batch's comparison and consistency folders for `runner report DIR...`: a
    DIR holding report/rows.json gives its recorded verdict; a results folder (with metrics.json),
    or a folder of them, is shown as not judged."""
    rows: list[dict] = []
    folders: dict[str, list[Path]] = {}
    extras: dict[str, dict[str, Path]] = {"comparisons": {}, "consistency": {}}
    for directory in map(Path, dirs):
        kept = directory / "report" / ROWS_FILE
        if kept.is_file():
            content = json.loads(kept.read_text(encoding="utf-8"))
            rows += content["rows"]
            for scenario, rel in content["folders"].items():  # 0.1 kept one folder or None
                rels = [rel] if isinstance(rel, str) else rel or []
                folders[scenario] = [(kept.parent / r).resolve() for r in rels]
            for key in ("comparisons", "consistency"):
                extras[key].update({k: (kept.parent / r).resolve() for k, r in content.get(key, {}).items()})
            continue
        candidates = [directory] if (directory / "metrics.json").is_file() else sorted(directory.iterdir())
        for folder in (c for c in candidates if (c / "metrics.json").is_file()):
            metrics = json.loads((folder / "metrics.json").read_text(encoding="utf-8"))
            rows += _unjudged_rows(folder, metrics)
            folders[metrics["scenario"]] = [folder.resolve()]
    return rows, folders, extras


def _unjudged_rows(folder: Path, metrics: dict) -> list[dict]:
    variant = _scenario_dict(folder).get("variant") or {}
    reasons = [f"run: {metrics['failure']}"] if metrics.get("failure") else []
    return [
        {"scenario": metrics["scenario"], "variant": variant, "robot": robot, "seeds": 1,
         "metrics": {m: values.get(m) for _, m, _, _ in KEY_METRICS}, "status": NOT_JUDGED,
         "reasons": reasons, "wall_time": 0.0}
        for robot, values in metrics["robots"].items()
    ]  # fmt: skip


def _page(body: str, report_rows: list[dict]) -> str:
    counts: dict[str, int] = {}
    for row in report_rows:  # in the table's order
        counts[row["status"]] = counts.get(row["status"], 0) + 1
    summary = ", ".join(f"{n} {s}" for s, n in counts.items()) or "no rows"
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        '<link rel="icon" href="data:,">'  # no favicon request: a static server would answer 404'
        f"<title>runner report</title><style>{CSS}</style></head><body>"
        f"<h1>runner report</h1><p>{_e(summary)}</p>{body}</body></html>\n"
    )


def _verdict_table(report_rows: list[dict], scenarios: list[str]) -> str:
    head = ["status", "scenario", "variant", "robot", "seeds", *(h for h, _, _, _ in KEY_METRICS)]
    lines: list = []
    for row in report_rows:
        status = row["status"]
        anchor = f"s{scenarios.index(row['scenario'])}"
        lines.append(
            [f'<span class="badge {STATUS_CLASS.get(status, "none")}">{_e(status)}</span>',
             _Name(f'<a href="#{anchor}">{_wrappable(row["scenario"])}</a>'),
             _Name(_e(join(variant_factors(row.get("variant") or {})))), _Name(_wrappable(row["robot"])),
             _seeds(row),
             *(_num(row["metrics"].get(m), scale) for _, m, scale, _ in KEY_METRICS)]
        )  # fmt: skip
        details = _reasons(row) + _baseline(row)
        if details:
            lines.append(_Wide(f"<div>{details}</div>"))
    return f"<h2>Verdict</h2>{_table(head, lines, 'verdict')}"


def _seeds(row: dict) -> _Num:
    """The seeds cell: how many were asked, and "k of n (partial)" when the metrics are over fewer."""
    if row.get("partial"):
        return _Num(f'<span class="bad">{_e(row.get("aggregated"))} of {_e(row["seeds"])} (partial)</span>')
    return _Num(_e(row.get("seeds", "")))


def _reasons(row: dict) -> str:
    lines = list(row.get("reasons") or [])
    return "<ul>" + "".join(f"<li>{_e(line)}</li>" for line in lines) + "</ul>" if lines else ""


def _baseline(row: dict) -> str:
    """Baseline against now, one line per compared statistic, regressions first and open."""
    comparisons = sorted((row.get("baseline") or {}).get("comparisons", []), key=lambda c: bool(c["passed"]))
    if not comparisons:
        return ""
    failed = sum(not c["passed"] for c in comparisons)
    head = ["metric", "statistic", "baseline", "now", "allowed", "unit", "verdict"]
    lines = [
        [_e(c["metric"]), _e(c["statistic"]), _num(c["baseline"]),
         _Num("absent") if c.get("absent") else _num(c["now"]), _e(c["allowed"]),
         _e(_unit(c["metric"])), "ok" if c["passed"] else '<span class="bad">regression</span>']
        for c in comparisons
    ]  # fmt: skip
    summary = f"baseline vs now: {len(comparisons)} compared, {failed} regressed"
    return f"<details{' open' if failed else ''}><summary>{summary}</summary>{_table(head, lines)}</details>"


def _scenario_section(
    index: int, scenario: str, seeds: list[Path], consistency: Path | None, report_dir: Path
) -> str:
    """A variant: the spread over its seeds (several), then its first seed's video, figures, metrics
    and events, labelled with that seed, and its Monte Carlo consistency figures."""
    title = f'<h2 id="s{index}">{_e(scenario)}</h2>'
    seeds = [f for f in seeds if (f / "metrics.json").is_file()]
    if not seeds:
        return title + '<p class="muted">no results folder was written</p>'
    folder = seeds[0]
    metrics = json.loads((folder / "metrics.json").read_text(encoding="utf-8"))
    spec = _scenario_dict(folder)
    parts = [title, f"<p>{_e(variant_label(spec))}</p>" if spec.get("variant") else ""]
    shown = ""  # which seed the video, figures and tables are of, when there are several
    if len(seeds) > 1:
        parts.append(_seed_spread(seeds))
        shown = f"seed {spec.get('seed', '?')}, 1 of {len(seeds)}"
        every = ", ".join(str(_scenario_dict(f).get("seed", "?")) for f in seeds)
        parts.append(f'<p class="shown">Below: one seed, {_e(shown)} (seeds {_e(every)}); the table'
                     " above is over all of them.</p>")  # fmt: skip
    if metrics.get("failure"):
        parts.append(f'<p class="bad">run ended early: {_e(metrics["failure"])}</p>')
    link = f'<a href="{_href(folder, report_dir)}/">{_e(folder.name)}/</a>'
    parts.append(f'<p class="muted">results: {link}</p>')
    of = f" ({shown})" if shown else ""
    parts.append(_video(folder, report_dir, index, f"Video{of}"))
    figures = [f for f in (folder / f"{n}.png" for n in RUN_FIGURES) if f.is_file()]
    parts.append(_figures(figures, report_dir, f"Figures{of}"))
    parts.append(_metrics_table(metrics, f"Metrics{of}"))
    parts.append(_events_table(folder))
    if consistency is not None:
        figures = sorted(consistency.glob("*.png"))
        title = f"Monte Carlo consistency over {len(seeds)} seeds"
        parts.append(_figures(figures, report_dir, title))
    return "".join(parts)


def _seed_spread(seeds: list[Path]) -> str:
    """The key metrics of each robot over the seeds: median, min and max (nulls left out, counted)."""
    runs = [json.loads((f / "metrics.json").read_text(encoding="utf-8")).get("robots") or {} for f in seeds]
    head = ["robot", "metric", "median", "min", "max", "unit", "seeds with a value"]
    lines = []
    for robot in dict.fromkeys(r for run in runs for r in run):
        for _, metric, _, _ in KEY_METRICS:
            values = [v for run in runs if isinstance(v := (run.get(robot) or {}).get(metric), int | float)]
            if values:
                stats = (float(np.median(values)), min(values), max(values))
                lines.append([_e(robot), _e(metric), *map(_num, stats), _e(_unit(metric)),
                              _Num(f"{len(values)} of {len(runs)}")])  # fmt: skip
    return f"<h3>Over {len(seeds)} seeds</h3>{_table(head, lines)}" if lines else ""


def _video(folder: Path, report_dir: Path, index: int, title: str = "Video") -> str:
    """The run's video as run.json names it (else the folder's only mp4), with a poster frame."""
    info = _json(folder / "run.json").get("video") or {}
    found = sorted(folder.glob("*.mp4"))
    video = folder / str(info["path"]) if "path" in info else (found[0] if len(found) == 1 else None)
    if video is None or not video.is_file():
        return ""
    try:
        frames, fps, (width, height) = int(info["frames"]), float(info["fps"]), map(int, info["size"])
    except (KeyError, TypeError, ValueError):  # an older or newer run.json: show the video alone
        frames, fps, width, height = 0, 0.0, 0, 0
    poster = report_dir / "media" / f"poster-{index}.jpg"
    if not _extract_poster(video, frames / fps / 2 if fps > 0 else 0.0, poster):
        poster = folder / "trajectory.png"  # drawn from the figure when no frame could be read
    size = f' width="{width}" height="{height}"' if width and height else ""
    attributes = size + (f' poster="{_href(poster, report_dir)}"' if poster.is_file() else "")
    attributes += f' src="{_href(video, report_dir)}"'
    caption = f"{frames} frames at {fps:g} fps ({frames / fps:g} s), {width}x{height}" if fps > 0 else ""
    if info.get("framing"):  # the camera follows the robots: say why
        caption = f"{caption}. {info['framing']}" if caption else str(info["framing"])
    element = f'<video controls muted playsinline preload="metadata"{attributes}>'
    return f'<h3>{_e(title)}</h3><div class="media">{element}</video></div><p class="muted">{_e(caption)}</p>'


def _extract_poster(video: Path, t: float, out: Path) -> bool:
    """One frame of `video` at `t` s as a JPEG, with the ffmpeg bundled by imageio-ffmpeg."""
    from imageio_ffmpeg import get_ffmpeg_exe

    command = [get_ffmpeg_exe(), "-v", "error", "-y", "-ss", f"{t:.3f}", "-i", str(video),
               "-frames:v", "1", "-q:v", "3", str(out)]  # fmt: skip
    done = subprocess.run(command, capture_output=True, timeout=60, check=False)
    return done.returncode == 0 and out.is_file() and out.stat().st_size > 0


def _figures(figures: list[Path], report_dir: Path, title: str = "Figures") -> str:
    if not figures:
        return ""
    items = []
    for png in figures:
        others = [f for f in (png.with_suffix(s) for s in ALSO_AS) if f.is_file()]  # the PDF, a table's text
        links = ", ".join(f'<a href="{_href(f, report_dir)}">{f.suffix[1:].upper()}</a>' for f in others)
        link = f" ({links})" if links else ""
        items.append(
            f'<figure><img src="{_href(png, report_dir)}" alt="{_e(png.stem)}">'
            f"<figcaption>{_e(png.stem)}{link}</figcaption></figure>"
        )
    return f'<h3>{_e(title)}</h3><div class="figs">{"".join(items)}</div>'


def _comparison(group: str, folder: Path, report_dir: Path) -> str:
    figures = [f for f in (folder / f"{n}.png" for n in COMPARISON_FIGURES) if f.is_file()]
    return f"<h2>Comparison: {_e(group)}</h2>" + _figures(figures, report_dir) if figures else ""


def _metrics_table(metrics: dict, title: str = "Metrics") -> str:
    robots = metrics.get("robots") or {}
    if not robots:
        return ""
    head = ["metric", *robots, "unit", "meaning"]
    names = list(ROBOT_METRICS) + (["min_robot_distance"] if len(robots) > 1 else [])
    lines = [
        [_e(m), *(_num(v.get(m) if m in ROBOT_METRICS else metrics.get(m)) for v in robots.values()),
         _e(_unit(m)), _e(METRICS[m].description)]
        for m in names
    ]  # fmt: skip
    out = f"<h3>{_e(title)}</h3>{_table(head, lines)}"
    after = [[_e(robot), _num(d.get("t")), _e(d.get("label", "")), _num(d.get("peak_position_error")),
              _num(d.get("recovery_time"))]
             for robot, v in robots.items() for d in v.get("disturbances") or []]  # fmt: skip
    if after:
        head = [
            "robot",
            "t (s)",
            "disturbance",
            *(f"{m} ({_unit(m)})" for m in ("peak_position_error", "recovery_time")),
        ]
        out += f"<h3>After each disturbance</h3>{_table(head, after)}"
    return out


def _events_table(folder: Path) -> str:
    events = _events(folder / "trace.npz")
    if not events:
        return '<h3>Disturbance events</h3><p class="muted">none</p>'
    head = ["t (s)", "robot", "kind", "phase", "label"]
    lines = [
        [_num(e.get("t")), *(_e(e.get(k, "")) for k in ("robot", "kind", "phase", "label"))] for e in events
    ]
    return f"<h3>Disturbance events</h3>{_table(head, lines)}"


class _Num(str):
    """A table cell (HTML) holding a number: right-aligned."""


class _Name(str):
    """A table cell (HTML) holding a name: wraps anywhere, so a long one cannot widen the table."""


class _Wide(str):
    """A table line (HTML) spanning every column: the reasons under a verdict."""


def _table(head: list[str], lines: list, css_class: str = "") -> str:
    """A scrolling table: `head` is plain text; each line is a list of HTML cells or a _Wide line."""
    th = "".join(f"<th>{_e(h)}</th>" for h in head)
    body = []
    for line in lines:
        if isinstance(line, _Wide):
            body.append(f'<tr class="reasons"><td colspan="{len(head)}">{line}</td></tr>')
        else:
            cells = (f"<td{_CELL_CLASS.get(type(c), '')}>{c}</td>" for c in line)
            body.append(f"<tr>{''.join(cells)}</tr>")
    return f'<div class="scroll"><table class="{css_class}"><tr>{th}</tr>{"".join(body)}</table></div>'


_CELL_CLASS: dict[type, str] = {_Num: " class=n", _Name: ' class="name"'}


def _events(npz: Path) -> list[dict]:
    """The events recorded in trace.npz (only its metadata is read); none if it cannot be read."""
    try:
        with np.load(npz) as content:
            return list(json.loads(str(content["meta"])).get("events", []))
    except (OSError, ValueError, KeyError):
        return []


def _scenario_dict(folder: Path) -> dict:
    try:
        text = (folder / "scenario.resolved.yaml").read_text(encoding="utf-8")
        return yaml.load(text, Loader=SAFE_LOADER) or {}
    except (OSError, yaml.YAMLError):
        return {}


def _json(path: Path) -> dict:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}


def _unit(metric: str) -> str:
    return METRICS[metric].unit if metric in METRICS else ""


def _num(value, scale: float = 1.0) -> _Num:
    """A number cell: 4 significant digits of value x scale; a dash for null."""
    if value is None:
        return _Num("–")
    if isinstance(value, bool) or not isinstance(value, int | float):
        return _Num(_e(value))
    return _Num(str(value) if isinstance(value, int) and scale == 1.0 else f"{value * scale:.4g}")


def _wrappable(name: str) -> str:
    """A name, escaped, that a narrow column breaks after its "_" first (`a__mu=0.1__seed=2`)."""
    return _e(name).replace("_", "_<wbr>")


def _e(value) -> str:
    return html.escape(str(value), quote=True)


def _rel(path: Path, start: Path) -> str:
    return Path(os.path.relpath(Path(path).resolve(), Path(start).resolve())).as_posix()


def _href(path: Path, report_dir: Path) -> str:
    """A relative URL from the page to `path`, percent-encoded and HTML-escaped."""
    return _e(quote(_rel(path, report_dir)))


def _write(path: Path, text: str) -> None:
    write_atomically(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))
