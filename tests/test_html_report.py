"""The HTML report: written after every batch and by `runner report`, escaped, and loading in a real
browser (headless Chromium over the DevTools pipe) from a static server and from file://."""

from __future__ import annotations

import fcntl
import functools
import html.parser
import io
import json
import os
import re
import select
import shutil
import subprocess
import threading
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import quote, unquote

import numpy as np
import pytest

from runner.analysis.verdict import STATUSES
from runner.cli import main
from runner.report.html import write_html_report

SCENARIO = """
name: {name}
duration: 2
robot:
  initial_pose: {{x: 1.3, y: 0.0, theta: 1.5707963}}
path: {{type: circle, radius: 1.0, period: 20}}
video: {{size: [160, 120], fps: 10}}
"""
HOSTILE = """x<script>alert("pwn")</script>&'"""
HOSTILE_FOLDER = """x<script>"&'"""  # a file name cannot hold "/"


@pytest.fixture(scope="module")
def batch(tmp_path_factory):
    """A tiny batch run through the CLI: a push (an event) and a criterion that fails."""
    root = tmp_path_factory.mktemp("batch")
    (root / "kick.yaml").write_text(
        SCENARIO.format(name="kick") + "disturbances: [{type: push, at: 1.0, impulse: [1.0, 0.0, 0.0]}]\n"
    )
    strict = SCENARIO.format(name="strict") + "criteria: {rms_position_error: {max: 0.001}}\n"
    (root / "strict.yaml").write_text(strict)
    out = root / "out"
    assert main([str(root / "kick.yaml"), str(root / "strict.yaml"), "--jobs", "2", "--out", str(out)]) == 1
    return out


def test_a_batch_writes_the_report_beside_its_results(batch):
    page = (batch / "report" / "index.html").read_text(encoding="utf-8")
    figures = [f for run in ("kick", "strict") for f in (batch / run).glob("*.png")]  # paper's and reviewer's
    assert page.count("<video") == 2 and page.count("<img") == len(figures) == 19
    assert "rms_position_error = " in page and "expected &lt;= 0.001" in page  # the reason line, escaped
    assert "push 1 N s" in page  # the disturbance event
    assert "RMS of the true position error against the reference" in page  # the registry's meaning
    assert "<script" not in page and "http://" not in page and "https://" not in page
    links = re.findall(r'(?:src|href|poster)="([^"#]+)"', page)
    assert links.pop(0) == "data:,"  # the empty favicon: no request
    for link in links:
        assert not link.startswith("/") and ":" not in link  # relative
        assert (batch / "report" / unquote(link)).resolve().exists(), link
    assert len(list((batch / "report" / "media").glob("poster-*.jpg"))) == 2


def test_runner_report_renders_the_recorded_verdict_again_and_loose_folders_unjudged(batch, tmp_path):
    assert main(["report", str(batch), "--out", str(tmp_path / "again")]) == 0
    again = (tmp_path / "again" / "index.html").read_text(encoding="utf-8")
    assert again.count("badge fail") == 1 and again.count("badge unch") == 1  # kick has no criterion
    assert "expected &lt;= 0.001" in again
    assert main(["report", str(batch / "kick"), "--out", str(tmp_path / "loose")]) == 0
    loose = (tmp_path / "loose" / "index.html").read_text(encoding="utf-8")
    assert "not judged" in loose and "<video" in loose
    assert main(["report", str(tmp_path / "nothing-here")]) == 2


class _Attributes(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags: list[tuple[str, dict]] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))


def test_every_name_and_message_is_escaped(tmp_path):
    folder = tmp_path / HOSTILE_FOLDER
    folder.mkdir()
    robot = {"rms_position_error": 0.1, "disturbances": [{"t": 1.0, "label": HOSTILE}]}
    metrics = {"scenario": HOSTILE, "failure": HOSTILE, "robots": {HOSTILE: robot}}
    (folder / "metrics.json").write_text(json.dumps(metrics))
    scenario = {"name": HOSTILE, "variant": {HOSTILE: HOSTILE}}
    (folder / "scenario.resolved.yaml").write_text(json.dumps(scenario))
    (folder / "gain.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    meta = {"events": [{"t": 1.0, "robot": HOSTILE, "kind": HOSTILE, "phase": "start", "label": HOSTILE}]}
    with open(folder / "trace.npz", "wb") as out:
        np.savez(out, meta=np.array(json.dumps(meta)))
    row = {"scenario": HOSTILE, "variant": {HOSTILE: HOSTILE}, "robot": HOSTILE, "seeds": 1, "metrics": {},
           "status": "failed", "reasons": [HOSTILE], "wall_time": 0.0,
           "baseline": {"file": HOSTILE, "seeds": [1], "comparisons": [
               {"robot": None, "metric": HOSTILE, "statistic": HOSTILE, "baseline": 1.0, "now": 2.0,
                "allowed": HOSTILE, "passed": False}]}}  # fmt: skip
    page = write_html_report(tmp_path / "report", [row], {HOSTILE: [folder]}).read_text(encoding="utf-8")
    assert "<script" not in page.lower()
    assert page.count("x&lt;script&gt;alert(&quot;pwn&quot;)&lt;/script&gt;&amp;&#x27;") >= 12
    parser = _Attributes()
    parser.feed(page)
    img = next(attrs for tag, attrs in parser.tags if tag == "img")
    assert img["src"] == "../x%3Cscript%3E%22%26%27/gain.png" and img["alt"] == "gain"
    allowed = "html head meta link title style body h1 h2 h3 p a div table tr th td span ul li details"
    assert {tag for tag, _ in parser.tags} <= {*allowed.split(), "summary", "figure", "img", "figcaption"}


def test_new_unchecked_and_partial_rows_read_as_such_and_older_rows_json_still_renders(tmp_path):
    def row(scenario, status, **extra):
        return {"scenario": scenario, "variant": {}, "robot": "robot", "seeds": 3, "metrics": {},
                "status": status, "reasons": [f"{status}: why"], "wall_time": 0.0, **extra}  # fmt: skip

    rows = [row("n", "new", aggregated=3, partial=False), row("u", "unchecked", aggregated=3, partial=False),
            row("k", "error", aggregated=2, partial=True),
            row("old", "passed")]  # fmt: skip  # "old": as 0.1's rows.json has it, no aggregated or partial
    rows[0]["baseline"] = {"file": "b/n.json", "seeds": [0], "comparisons": [
        {"robot": "robot", "metric": "rms_position_error", "statistic": "median", "baseline": 0.1,
         "now": None, "allowed": "the metric in this run", "passed": False, "absent": True}]}  # fmt: skip
    page = write_html_report(tmp_path / "report", rows, dict.fromkeys("nuk")).read_text(encoding="utf-8")
    assert page.count('class="badge new"') == 1 and page.count('class="badge unch"') == 1
    assert "2 of 3 (partial)" in page and page.count("(partial)") == 1
    assert "<td class=n>absent</td>" in page
    assert "1 error, 1 new, 1 unchecked, 1 passed" in page  # the table's order: most severe first
    (tmp_path / "old").mkdir()
    kept = {"rows": [row("old", "passed")], "folders": {"old": None}}
    (tmp_path / "old" / "report").mkdir()
    (tmp_path / "old" / "report" / "rows.json").write_text(json.dumps(kept))
    assert main(["report", str(tmp_path / "old"), "--out", str(tmp_path / "again")]) == 0
    assert 'class="badge pass"' in (tmp_path / "again" / "index.html").read_text(encoding="utf-8")


# --- the page in a real browser ------------------------------------------------------------------

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--autoplay-policy=no-user-gesture-required", "--remote-debugging-pipe"]  # fmt: skip

#: Waits for every video to have data (then seeks it: the server must answer Range requests) and
#: every image to load, and reports what the page holds.
PROBE = """(async () => {
  const sleep = ms => new Promise(r => setTimeout(r, ms));
  const videos = [...document.querySelectorAll('video')];
  const until = Date.now() + 30000;
  while (Date.now() < until && videos.some(v => v.readyState < 2 && !v.error)) await sleep(100);
  const seeked = await Promise.all(videos.map(v => new Promise(r => {
    if (v.error || !isFinite(v.duration)) return r(false);
    const t = setTimeout(() => r(false), 10000);
    const done = () => { clearTimeout(t); r(Math.abs(v.currentTime - v.duration / 2) < 0.2); };
    v.addEventListener('seeked', done, {once: true});
    v.currentTime = v.duration / 2;
  })));
  const load = src => new Promise(r => { const i = new Image(); i.onload = () => r(i.naturalWidth);
                                         i.onerror = () => r(0); i.src = src; });
  const images = [...document.images];
  await Promise.all(images.map(i => i.complete ? 0 : new Promise(r => { i.onload = i.onerror = r; })));
  return {videos: videos.map((v, k) => ({readyState: v.readyState, duration: v.duration, seeked: seeked[k],
                                         poster: v.poster})),
          posters: await Promise.all(videos.map(v => load(v.poster))),
          images: images.map(i => ({src: i.currentSrc, width: i.naturalWidth})),
          scripts: document.scripts.length};
})()"""


class DevTools:
    """Chromium driven over --remote-debugging-pipe: JSON messages, NUL-separated, on fds 3 and 4."""

    def __init__(self, profile: Path):
        commands, self._commands = os.pipe()
        self._answers, answers = os.pipe()
        commands, answers = _above_9(commands), _above_9(answers)  # so that 3<& and 4>& cannot clash
        script = f'exec "$0" "$@" 3<&{commands} 4>&{answers}'  # bash: dash takes one-digit fds only
        self.process = subprocess.Popen(
            ["bash", "-c", script, CHROMIUM, *FLAGS, f"--user-data-dir={profile}", "about:blank"],
            pass_fds=(commands, answers), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        os.close(commands)
        os.close(answers)
        self.buffer, self.last_id, self.events = b"", 0, []

    def call(self, method: str, params: dict | None = None, session: str | None = None) -> dict:
        self.last_id += 1
        message = {"id": self.last_id, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = session
        os.write(self._commands, json.dumps(message).encode() + b"\0")
        while True:
            answer = self._next(60.0)
            if answer.get("id") == self.last_id:
                assert "error" not in answer, answer
                return answer["result"]
            self.events.append(answer)

    def wait_for(self, method: str, timeout: float = 60.0) -> dict:
        while not any(e.get("method") == method for e in self.events):
            self.events.append(self._next(timeout))
        return next(e for e in self.events if e.get("method") == method)

    def _next(self, timeout: float) -> dict:
        while b"\0" not in self.buffer:
            ready, _, _ = select.select([self._answers], [], [], timeout)
            chunk = os.read(self._answers, 1 << 16) if ready else b""
            assert chunk, "Chromium did not answer"
            self.buffer += chunk
        message, self.buffer = self.buffer.split(b"\0", 1)
        return json.loads(message)

    def open(self, url: str, expression: str = PROBE, width: int | None = None) -> tuple[dict, list[str]]:
        """Load `url` in a new tab (`width` px wide: a narrow screen); (what `expression` found,
        console errors and failed loads). The page itself stays script-free: DevTools evaluates it."""
        target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = self.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        for domain in ("Runtime", "Log", "Page"):
            self.call(f"{domain}.enable", session=session)
        if width is not None:
            screen = {"width": width, "height": 900, "deviceScaleFactor": 1, "mobile": False}
            self.call("Emulation.setDeviceMetricsOverride", screen, session)
        self.events.clear()
        self.call("Page.navigate", {"url": url}, session)
        self.wait_for("Page.loadEventFired")
        probe = {"expression": expression, "awaitPromise": True, "returnByValue": True}
        found = self.call("Runtime.evaluate", probe, session)["result"]["value"]
        return found, _errors(self.events)

    def close(self) -> None:
        self.process.kill()
        self.process.wait(10)
        os.close(self._commands)
        os.close(self._answers)


def _above_9(fd: int) -> int:
    moved = fcntl.fcntl(fd, fcntl.F_DUPFD, 10)
    os.close(fd)
    return moved


def _errors(events: list[dict]) -> list[str]:
    out = []
    for event in events:
        method, params = event.get("method"), event.get("params", {})
        if method == "Runtime.exceptionThrown":
            out.append(json.dumps(params["exceptionDetails"]))
        elif method == "Runtime.consoleAPICalled" and params["type"] in ("error", "assert"):
            out.append(json.dumps(params["args"]))
        elif method == "Log.entryAdded" and params["entry"]["level"] == "error":
            out.append(params["entry"]["text"] + " " + params["entry"].get("url", ""))
    return out


class RangeHandler(SimpleHTTPRequestHandler):
    """A static server that answers `Range: bytes=a-b` (python's own does not), so videos can seek."""

    def log_message(self, *args):
        pass

    def send_head(self):
        path = self.translate_path(self.path)
        match = re.fullmatch(r"bytes=(\d*)-(\d*)", self.headers.get("Range", ""))
        if match is None or not os.path.isfile(path):
            return super().send_head()
        size = os.path.getsize(path)
        start = int(match[1]) if match[1] else max(0, size - int(match[2] or 0))
        end = min(int(match[2]), size - 1) if match[1] and match[2] else size - 1
        with open(path, "rb") as source:
            source.seek(start)
            body = source.read(end - start + 1)
        self.send_response(206)
        self.send_header("Content-Type", self.guess_type(path))
        self.send_header("Accept-Ranges", "bytes")
        self.send_header("Content-Range", f"bytes {start}-{end}/{size}")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        return io.BytesIO(body)


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (.ci/run installs it)")
def test_the_page_plays_in_chromium_from_a_server_and_from_file(batch, tmp_path):
    server = ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(RangeHandler, directory=str(batch)))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    browser = DevTools(tmp_path / "profile")
    try:
        for url in (f"http://127.0.0.1:{server.server_port}/report/index.html",
                    (batch / "report" / "index.html").as_uri()):  # fmt: skip
            found, errors = browser.open(url)
            assert errors == [], url
            assert found["scripts"] == 0
            assert len(found["videos"]) == 2 and len(found["images"]) == 19, url  # the paper's and reviewer's
            for video in found["videos"]:
                assert video["readyState"] >= 2 and video["duration"] == pytest.approx(2.0, abs=0.15), url
                assert video["poster"].endswith(".jpg")
            assert all(width > 0 for width in found["posters"]), url
            assert all(image["width"] > 0 for image in found["images"]), (url, found["images"])
            if url.startswith("http"):
                assert all(video["seeked"] for video in found["videos"])
    finally:
        browser.close()
        server.shutdown()
        server.server_close()


# --- this batch only; seeds and consistency ------------------------------------------------------

GROUP = """
name: grp
group: grp
seed: 7
seeds: 2
duration: 1
robot:
  initial_pose: {x: 1.3, y: 0.0, theta: 1.5707963}
  sensors: {fix: {rate: 2, noise: 0.02}}
  estimator: {type: ekf}
path: {type: circle, radius: 1.0, period: 20}
matrix: {controller.mu: [0.1, 0.3]}
"""


@pytest.fixture
def quick_figures(monkeypatch):
    """Stand-ins for matplotlib (what the report shows of the figures is tested here, not them)."""
    from runner.figures import consistency, plots

    def written(*names):
        def write(_, out_dir):
            for name in names:
                (out_dir / name).write_bytes(b"\x89PNG\r\n\x1a\n")
            return [out_dir / name for name in names]

        return write

    comparison = written("compare_trajectory.png", "compare_trajectory.pdf")
    monkeypatch.setattr(plots, "write_comparison_figures", comparison)
    monkeypatch.setattr(consistency, "write_consistency_figures", written("robot_nees.png", "robot_nees.pdf"))


def test_a_report_shows_its_own_batch_only_with_each_variants_seeds_and_consistency(tmp_path, quick_figures):
    (tmp_path / "grp.yaml").write_text(GROUP)
    (tmp_path / "other.yaml").write_text(SCENARIO.format(name="other"))
    out = tmp_path / "out"
    assert main([str(tmp_path / "grp.yaml"), "--out", str(out), "--no-video"]) == 0
    page = (out / "report" / "index.html").read_text(encoding="utf-8")
    assert "<h2>Comparison: grp</h2>" in page and 'src="../compare-grp/compare_trajectory.png"' in page
    for mu in ("0.1", "0.3"):  # each variant: its consistency figures (PDF linked) and its seeds' spread
        folder = quote(f"grp__mu={mu}__consistency")
        assert f'src="../{folder}/robot_nees.png"' in page and f'href="../{folder}/robot_nees.pdf"' in page
        rms = [json.loads((out / f"grp__mu={mu}__seed={s}" / "metrics.json").read_text())["robots"]["robot"]
               ["rms_position_error"] for s in (7, 8)]  # fmt: skip
        cells = "".join(f"<td class=n>{v:.4g}</td>" for v in (np.median(rms), min(rms), max(rms)))
        assert f"<td>rms_position_error</td>{cells}<td>m</td><td class=n>2 of 2</td>" in page
    assert page.count("Below: one seed, seed 7, 1 of 2 (seeds 7, 8)") == 2
    assert page.count("<h3>Figures (seed 7, 1 of 2)</h3>") == 2
    assert page.count("<h3>Metrics (seed 7, 1 of 2)</h3>") == 2

    assert main([str(tmp_path / "other.yaml"), "--out", str(out), "--no-video"]) == 0
    assert (out / "compare-grp").is_dir() and (out / "grp__mu=0.1__consistency").is_dir()  # left alone...
    for again in ((), ("report", str(out), "--out", str(tmp_path / "again"))):
        if again:
            assert main(list(again)) == 0
        folder = Path(again[-1]) if again else out / "report"
        page = (folder / "index.html").read_text(encoding="utf-8")
        assert "grp" not in page and "Comparison" not in page and "consistency" not in page  # ...not shown
        assert '<h2 id="s0">other</h2>' in page and "Over " not in page  # one seed: no spread
    kept = json.loads((out / "report" / "rows.json").read_text())
    assert [r["scenario"] for r in kept["rows"]] == ["other"]
    assert kept["comparisons"] == {} and kept["consistency"] == {} and list(kept["folders"]) == ["other"]


# --- the page for CI readers ---------------------------------------------------------------------

LONG = "a_scenario_name_long_enough_to_push_every_column_off_a_phone__gain=0.5__seed_count=3"


def ci_rows() -> list[dict]:
    """One row per status, in the opposite of the table's order, one of them with a long name."""

    def row(status, scenario):
        return {"scenario": scenario, "variant": {"controller.mu": 0.1}, "robot": "robot_" + scenario[:30],
                "seeds": 1, "metrics": {"rms_position_error": 0.0123, "settling_time": 4.5},
                "status": status, "reasons": [f"{status}: why, in words long enough to wrap on a phone"],
                "wall_time": 0.0}  # fmt: skip

    return [row(s, LONG if s == "failed" else s.replace(" ", "_")) for s in reversed(STATUSES)]


def test_failed_and_error_rows_come_first_in_the_order_of_the_statuses(tmp_path):
    page = write_html_report(tmp_path / "report", ci_rows(), {}).read_text(encoding="utf-8")
    verdict = page.split("<table", 2)[1]
    assert re.findall(r'class="badge \w+">([^<]+)</span>', verdict) == list(STATUSES)
    assert re.search(r"<tr><th>status</th><th>scenario</th>", verdict)
    assert "_<wbr>" in verdict and "<wbr>" not in page.split("<h2", 3)[-1]  # names break at "_" there


#: Where the verdict table's status badges are, with its wrapper scrolled to either end.
LAYOUT = """(() => {
  const table = document.querySelector('table.verdict'), wrapper = table.parentElement;
  const badges = () => [...table.querySelectorAll('.badge')].map(b => {
    const r = b.getBoundingClientRect(); return [r.left, r.right]; });
  const start = badges();
  wrapper.scrollLeft = wrapper.scrollWidth;
  return {view: document.documentElement.clientWidth, page: document.documentElement.scrollWidth,
          scrolls: wrapper.scrollWidth > wrapper.clientWidth, start, end: badges(),
          statuses: [...table.querySelectorAll('.badge')].map(b => b.textContent)};
})()"""


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (.ci/run installs it)")
def test_the_status_of_every_row_stays_in_view_at_960_and_400_px(tmp_path):
    page = write_html_report(tmp_path / "report", ci_rows(), {})
    browser = DevTools(tmp_path / "profile")
    try:
        for width in (960, 400):
            found, errors = browser.open(page.as_uri(), LAYOUT, width)
            view = found["view"]  # the width less a scroll bar
            assert errors == [] and width - 20 <= view <= width, width
            assert found["statuses"] == list(STATUSES), width
            assert found["page"] <= view, width  # the table scrolls in its wrapper, not the page
            if width == 400:
                assert found["scrolls"]  # so the end position below is a scrolled one
            for left, right in found["start"] + found["end"]:
                assert left >= 0 and right <= view, (width, found)
    finally:
        browser.close()
