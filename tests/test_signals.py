"""Clean stops with real processes: `runner` started in its own session, signalled, then checked for
its exit code, its reports, its staging folders and any process of the session still alive."""

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import psutil
import pytest

SCENARIO = """
name: {name}
duration: {duration}
robot:
  initial_pose: {{x: 1.3, y: 0.0, theta: 1.5707963}}
path: {{type: circle, radius: 1.0, period: 20}}
"""
#: Generous bounds, s: the machine may be shared and slow.
STARTUP, STOP = 60.0, 15.0


@pytest.fixture
def batch(tmp_path):
    """Four scenarios of about half a second of wall time each (on a quiet machine), in tmp_path/suite."""
    folder = tmp_path / "suite"
    folder.mkdir()
    for name in "abcd":
        (folder / f"{name}.yaml").write_text(SCENARIO.format(name=name, duration=20))
    return folder


def start(tmp_path, *args) -> subprocess.Popen:
    """`python -m runner ARGS` in a new session, output into tmp_path/stdout and stderr."""
    return subprocess.Popen(
        [sys.executable, "-m", "runner", *map(str, args)],
        stdout=open(tmp_path / "stdout", "w"),  # noqa: SIM115 (closed with the process)
        stderr=open(tmp_path / "stderr", "w"),  # noqa: SIM115
        start_new_session=True,
    )


def until(condition, timeout: float, what: str):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = condition()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def finished_lines(tmp_path) -> list[str]:
    return [line for line in (tmp_path / "stdout").read_text().splitlines() if " -> " in line]


def session(sid: int) -> list[psutil.Process]:
    """The live processes (zombies are not) of session `sid`."""
    alive = []
    for process in psutil.process_iter():
        try:
            if os.getsid(process.pid) == sid and process.status() != psutil.STATUS_ZOMBIE:
                alive.append(process)
        except (OSError, psutil.Error):
            continue
    return alive


def assert_no_survivors(sid: int) -> None:
    until(lambda: not session(sid), STOP, f"the processes of session {sid} to end: {session(sid)}")


def pool_workers(runner: subprocess.Popen) -> list[psutil.Process]:
    """The batch's worker processes: the children of its forkserver."""
    workers = []
    for child in psutil.Process(runner.pid).children():
        if "forkserver" in " ".join(child.cmdline()):
            workers += child.children()
    return workers


def leftovers(out: Path) -> list[str]:
    return [p.name for p in out.iterdir() if p.name.startswith(".")] if out.exists() else []


@pytest.mark.parametrize(
    "how, jobs, code",
    [
        ("SIGINT to the group", 2, 130),
        ("SIGINT to the main process", 2, 130),
        ("SIGTERM", 2, 143),
        ("SIGTERM", 1, 143),  # runs in the runner's own process
    ],
)
def test_a_signal_stops_the_batch_and_writes_the_reports_for_what_finished(batch, tmp_path, how, jobs, code):
    out, report, junit = tmp_path / "out", tmp_path / "r.json", tmp_path / "j.xml"
    runner = start(tmp_path, batch, "--out", out, "--jobs", jobs, "--no-video", "--no-figures",
                   "--json", report, "--junit", junit)  # fmt: skip
    until(lambda: finished_lines(tmp_path), STARTUP, "a first finished run")
    if how == "SIGINT to the group":
        os.killpg(runner.pid, signal.SIGINT)
    else:
        runner.send_signal(signal.SIGINT if "SIGINT" in how else signal.SIGTERM)
    assert runner.wait(STOP) == code
    rows = json.loads(report.read_text())["rows"]
    status = {r["scenario"]: r["status"] for r in rows}
    assert sorted(status) == list("abcd") and junit.is_file()
    passed = {name for name, s in status.items() if s == "unchecked"}  # ran: no criterion, no baseline
    assert passed and "not run" in status.values() and set(status.values()) <= {"unchecked", "not run"}
    # Queued work stopped; every folder left is one the batch reported (a run's folder is swapped in
    # as the batch hears it: one cut off by the stop leaves none).
    written = {p.name for p in out.iterdir() if not p.name.startswith(".") and p.name != "report"}
    assert (out / "report" / "index.html").is_file()  # the HTML report, for what finished
    assert passed == written and len(written) < 4
    assert all((out / name / "run.json").is_file() for name in written)
    assert leftovers(out) == []
    assert_no_survivors(runner.pid)


#: `python -c HELD ARGS`: the runner with the work of tests/held_work.py in its workers.
HELD = "import sys; from runner.batch import preload; preload.WORK = 'held_work:run_job'; " \
       "from runner.cli import main; sys.exit(main())"  # fmt: skip


def reported(tmp_path, out: Path, report: Path) -> tuple[set, set, set]:
    """The run folders left in `out`, the runs whose line was printed, and the runs the JSON counts."""
    folders = {p.name for p in out.iterdir() if not p.name.startswith(".") and p.name != "report"}
    printed = {line.split(":")[0] for line in finished_lines(tmp_path) if " s: " in line}
    counted = {r["scenario"] for r in json.loads(report.read_text())["rows"] if r["status"] != "not run"}
    return folders, printed, counted


def test_a_run_done_but_not_yet_heard_when_the_batch_stops_leaves_no_folder(tmp_path):
    """`held` has finished and written its folder, staged, and its result has not reached the batch
    when SIGTERM comes (tests/held_work.py holds it there): the batch's process swaps a folder in only
    as it reports its run, so `held` leaves no folder; every folder left is one printed and counted."""
    folder = tmp_path / "suite"
    folder.mkdir()
    (folder / "a.yaml").write_text(SCENARIO.format(name="a", duration=1))
    (folder / "held.yaml").write_text(SCENARIO.format(name="held", duration=1))
    out, report = tmp_path / "out", tmp_path / "r.json"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(Path(__file__).parent), *sys.path])}
    flags = ["--out", out, "--jobs", 2, "--no-video", "--no-figures", "--json", report]
    runner = subprocess.Popen(
        [sys.executable, "-c", HELD, folder, *map(str, flags)], env=env, start_new_session=True,
        stdout=open(tmp_path / "stdout", "w"), stderr=open(tmp_path / "stderr", "w"),  # noqa: SIM115
    )  # fmt: skip
    ready = lambda: (tmp_path / "held.held").exists() and finished_lines(tmp_path)  # noqa: E731
    until(lambda: ready() or runner.poll() is not None, STARTUP, "a's line and held's run done")
    runner.send_signal(signal.SIGTERM)
    assert runner.wait(STOP) == 143, (tmp_path / "stderr").read_text()
    assert reported(tmp_path, out, report) == ({"a"}, {"a"}, {"a"})
    assert leftovers(out) == []
    assert_no_survivors(runner.pid)


def test_a_run_done_as_the_stop_comes_in_the_batch_s_own_process_leaves_no_folder(tmp_path, monkeypatch):
    """--jobs 1: SIGTERM as `held`'s run returns, its folder staged: the stop interrupts the batch
    before it hears the run, and the staged folder goes with it."""
    from runner.batch import worker
    from runner.cli import main

    real = worker.run_job

    def stopped_as_it_returns(job):
        result = real(job)
        if job.scenario.name == "held":
            os.kill(os.getpid(), signal.SIGTERM)  # the handler raises here, before the batch hears it
        return result

    monkeypatch.setattr(worker, "run_job", stopped_as_it_returns)
    folder = tmp_path / "suite"
    folder.mkdir()
    for name in ("a", "held", "z"):  # in this order: a is heard, z never starts
        (folder / f"{name}.yaml").write_text(SCENARIO.format(name=name, duration=1))
    out, report = tmp_path / "out", tmp_path / "r.json"
    with open(tmp_path / "stdout", "w") as stdout, contextlib.redirect_stdout(stdout):
        code = main([str(folder), "--out", str(out), "--jobs", "1", "--no-video", "--no-figures",
                     "--json", str(report)])  # fmt: skip
    assert code == 143
    assert reported(tmp_path, out, report) == ({"a"}, {"a"}, {"a"})
    assert leftovers(out) == []


def test_a_dead_worker_s_run_is_run_again_and_its_row_says_so(batch, tmp_path):
    """Killed as the out-of-memory killer would: an infrastructure failure, not the run's. The run is
    deterministic, so its second attempt gives what the first would have: the rows are as they would
    have been, and the retried one notes it."""
    out, report = tmp_path / "out", tmp_path / "r.json"
    runner = start(tmp_path, batch, "--out", out, "--jobs", 2, "--no-video", "--no-figures", "--json", report)
    until(lambda: finished_lines(tmp_path), STARTUP, "a first finished run")
    victim = until(lambda: pool_workers(runner), STOP, "a worker")[0]
    victim.send_signal(signal.SIGKILL)
    assert runner.wait(STARTUP) == 0
    rows = json.loads(report.read_text())["rows"]
    assert [r["status"] for r in rows] == ["unchecked"] * 4  # ran: no criterion, no baseline
    notes = [reason for r in rows for reason in r["reasons"] if "retried" in reason]
    assert len(notes) == 1 and "its worker died; retried, it finished on attempt 2" in notes[0], rows
    retried = [line for line in finished_lines(tmp_path) if "retried" in line]
    assert len(retried) == 1 and "its first attempt's worker died" in retried[0], finished_lines(tmp_path)
    assert len([p for p in out.iterdir() if not p.name.startswith(".") and p.name != "report"]) == 4
    assert leftovers(out) == []
    assert_no_survivors(runner.pid)


def test_a_run_whose_worker_is_killed_twice_stays_died(tmp_path):
    """Both runs' workers killed, then the workers of both retries: each is killed twice, so each row
    says why, and that it was retried; nothing half-written is left."""
    folder = tmp_path / "suite"
    folder.mkdir()
    for name in "ab":  # long enough (seconds of wall time) to be killed while running
        (folder / f"{name}.yaml").write_text(SCENARIO.format(name=name, duration=200))
    out, report = tmp_path / "out", tmp_path / "r.json"
    flags = ["--jobs", 2, "--no-video", "--no-figures", "--json", report]
    runner = start(tmp_path, folder, "--out", out, *flags)
    first = until(lambda: len(pool_workers(runner)) == 2 and pool_workers(runner), STARTUP, "two workers")
    for worker in first:
        worker.send_signal(signal.SIGKILL)
    gone = {w.pid for w in first}

    def new_workers():
        workers = [w for w in pool_workers(runner) if w.pid not in gone]
        return workers if len(workers) == 2 else None

    second = until(new_workers, STARTUP, "two new workers, for the retries")
    for worker in second:
        worker.send_signal(signal.SIGKILL)
    assert runner.wait(STARTUP) == 1
    rows = json.loads(report.read_text())["rows"]
    assert [r["status"] for r in rows] == ["error"] * 2  # the machine, not a regression
    why = "its worker process was killed by SIGKILL (out of memory?) (after 2 attempts)"
    assert all(why in r["reasons"][0] for r in rows), rows
    lines = (tmp_path / "stdout").read_text().splitlines()
    died = [line for line in lines if "failed: its worker process was killed by SIGKILL" in line]
    assert len(died) == 2 and all("retried" in line for line in died), lines
    assert [p.name for p in out.iterdir()] == ["report"] and leftovers(out) == []
    assert_no_survivors(runner.pid)


def test_workers_die_with_a_killed_parent_and_the_next_run_cleans_up(batch, tmp_path):
    out = tmp_path / "out"
    runner = start(tmp_path, batch, "--out", out, "--jobs", 2, "--no-video", "--no-figures")
    until(lambda: len(pool_workers(runner)) == 2, STARTUP, "two workers")
    stale = out / f".a.partial-{runner.pid}"  # as a worker killed while writing would leave it
    out.mkdir(exist_ok=True)
    stale.mkdir()
    (stale / "trace.npz").write_bytes(b"half")
    runner.send_signal(signal.SIGKILL)
    runner.wait()
    assert_no_survivors(runner.pid)
    done = subprocess.run(
        [sys.executable, "-m", "runner", batch / "b.yaml", "--out", out, "--no-video", "--no-figures",
         "--set", "duration=0.5"], capture_output=True, text=True, check=True,
    )  # fmt: skip
    line = next(line for line in done.stdout.splitlines() if "stale" in line)
    assert f".a.partial-{runner.pid}" in line and leftovers(out) == []


def test_render_workers_die_with_a_killed_parent(tmp_path):
    scenario = tmp_path / "v.yaml"
    scenario.write_text(SCENARIO.format(name="v", duration=60) + "video: {size: [64, 48], jobs: 2}\n")
    runner = start(tmp_path, scenario, "--out", tmp_path / "out", "--no-figures")

    def renderers():
        return [p for p in psutil.Process(runner.pid).children() if "spawn" in " ".join(p.cmdline())]

    until(lambda: len(renderers()) == 2, STARTUP, "two render processes")
    runner.send_signal(signal.SIGKILL)
    runner.wait()
    assert_no_survivors(runner.pid)


def test_a_reader_that_closes_the_pipe_ends_the_command_quietly():
    """`runner schema | head -1`: the schema (~140 kB) overflows the pipe, the write fails, and the
    command ends as SIGPIPE would (exit 141) with nothing on stderr, not a BrokenPipeError traceback."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "runner", "schema"], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    assert proc.stdout.readline().strip() == b"{"
    proc.stdout.close()
    _, stderr = proc.communicate(timeout=60)
    assert (proc.returncode, stderr) == (128 + signal.SIGPIPE, b"")


# Signals at any moment: loading, the pool's start, runs, comparison figures and reports.

TINY = SCENARIO + "group: g\nmatrix: {{controller.mu: [0.1, 0.3]}}\n"  # two variants: comparison figures
#: The signal of each moment of the sweep, and whom it is sent to: Ctrl-C reaches the whole process
#: group; CI systems send SIGTERM to the process, or to its group.
MODES = [("SIGINT", "group"), ("SIGTERM", "process"), ("SIGTERM", "group")]
MOMENTS = 20


def handles_signals(pid: int) -> bool:
    """Whether process `pid` catches SIGTERM, and does not hold it back: the runner's own code is in
    charge (before, during the interpreter's start-up, a signal ends it as its default action does)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text().splitlines()
    except OSError:
        return False
    masks = {line[:6]: int(line.split()[1], 16) for line in status if line[:6] in ("SigCgt", "SigBlk")}
    bit = 1 << (signal.SIGTERM - 1)
    return bool(masks["SigCgt"] & bit) and not masks["SigBlk"] & bit


def pending(signum: int, pid: int | str = "self") -> bool:
    """Whether signal `signum` sent to process `pid` (this one) waits to be delivered."""
    try:
        status = Path(f"/proc/{pid}/status").read_text().splitlines()
    except OSError:  # gone
        return False
    shared = int(next(line for line in status if line.startswith("ShdPnd:")).split()[1], 16)
    return bool(shared & (1 << (signum - 1)))


def tiny_batch(tmp_path, hogs: int = 0):
    """Start the tiny batch (two variants and two plain scenarios, --jobs 2, every report asked for),
    with `hogs` busy processes alongside; returns the runner and the moment it handles signals."""
    folder = tmp_path / "suite"
    folder.mkdir(exist_ok=True)
    (folder / "m.yaml").write_text(TINY.format(name="m", duration=1))
    for name in "ab":
        (folder / f"{name}.yaml").write_text(SCENARIO.format(name=name, duration=1))
    reports = {"--junit": tmp_path / "j.xml", "--json": tmp_path / "r.json", "--markdown": tmp_path / "r.md"}
    busy = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(hogs)]
    try:
        args = [folder, "--out", tmp_path / "out", "--jobs", 2, "--no-video", "--set", "duration=1"]
        runner = start(tmp_path, *args, *(x for pair in reports.items() for x in pair))
        until(lambda: handles_signals(runner.pid) or runner.poll() is not None, STARTUP, "signal handlers")
        return runner, time.monotonic(), busy
    except BaseException:
        for hog in busy:
            hog.kill()
        raise


def assert_stopped_cleanly(tmp_path, runner, signum: int) -> None:
    """Exit 128 + signum (or 0: it finished first), one line and no traceback, every report absent or
    well-formed and of what finished, no staging left anywhere, no process of the batch alive."""
    code = runner.wait(STARTUP)
    stderr = (tmp_path / "stderr").read_text()
    assert code in (0, 128 + signum) and "Traceback" not in stderr, (code, stderr)
    assert "retried" not in (tmp_path / "stdout").read_text()  # workers the stop ended are not retried
    junit, summary, md = tmp_path / "j.xml", tmp_path / "r.json", tmp_path / "r.md"
    if junit.exists():
        assert ET.parse(junit).getroot().tag == "testsuite"
    if summary.exists():
        rows = json.loads(summary.read_text())["rows"]
        assert {r["status"] for r in rows} <= {"unchecked", "not run"} and len(rows) == 4
    if md.exists():
        lines = md.read_text().splitlines()
        assert lines[0].startswith("| scenario") and all(line.startswith("|") for line in lines[:6])
    page = tmp_path / "out" / "report" / "index.html"
    if page.exists():
        assert page.read_text().endswith("</body></html>\n")
    if code == 0:
        assert junit.exists() and summary.exists() and md.exists() and page.exists()
        assert json.loads(summary.read_text())["exit_code"] == 0 and stderr == "", stderr
    assert not [p for p in tmp_path.rglob(".*") if ".partial-" in p.name or ".old-" in p.name]
    assert_no_survivors(runner.pid)


@pytest.fixture(scope="module")
def lifetime(tmp_path_factory):
    """How long the tiny batch takes, s, from the moment it handles signals to its exit."""
    tmp_path = tmp_path_factory.mktemp("calibration")
    runner, ready, _ = tiny_batch(tmp_path)
    assert runner.wait(STARTUP) == 0, (tmp_path / "stderr").read_text()
    return time.monotonic() - ready


def signal_at(tmp_path, lifetime: float, moment: int, hogs: int = 0) -> None:
    """Signal the tiny batch at `moment` of MOMENTS evenly spaced over its life, with the mode of that
    moment, and check it stopped cleanly."""
    name, whom = MODES[moment % len(MODES)]
    signum = getattr(signal, name)
    runner, ready, busy = tiny_batch(tmp_path, hogs)
    try:
        time.sleep(max(0.0, ready + lifetime * moment / MOMENTS - time.monotonic()))
        with contextlib.suppress(ProcessLookupError):  # it may have finished already
            os.killpg(runner.pid, signum) if whom == "group" else os.kill(runner.pid, signum)
        assert_stopped_cleanly(tmp_path, runner, signum)
    finally:
        for hog in busy:
            hog.kill()
            hog.wait()


@pytest.mark.parametrize("moment", [1, 5, 10, 15])
def test_a_signal_at_a_few_moments_stops_the_batch_cleanly(tmp_path, lifetime, moment):
    signal_at(tmp_path, lifetime, moment)


@pytest.mark.slow
@pytest.mark.parametrize("moment", range(MOMENTS))
def test_a_signal_at_any_of_twenty_moments_stops_the_batch_cleanly(tmp_path, lifetime, moment):
    signal_at(tmp_path, lifetime, moment)


@pytest.mark.slow
@pytest.mark.parametrize("moment", range(0, MOMENTS, 2))
def test_a_signal_while_the_machine_is_busy_stops_the_batch_cleanly(tmp_path, lifetime, moment):
    """Two busy processes alongside: the forkserver's start (loading the simulator) takes longer,
    and the moments early in the batch's life fall into it."""
    signal_at(tmp_path, lifetime, moment, hogs=2)


@pytest.mark.parametrize("when", ["as it loads", "while it runs"])
def test_the_first_of_two_signals_wins(batch, tmp_path, when):
    """SIGTERM, then a Ctrl-C at once (a CI job cancelled, then its user impatient): SIGTERM's exit
    code and message, every report whole, no traceback."""
    out, report = tmp_path / "out", tmp_path / "r.json"
    runner = start(tmp_path, batch, "--out", out, "--jobs", 2, "--no-video", "--no-figures", "--json", report)
    until(lambda: handles_signals(runner.pid), STARTUP, "signal handlers")
    if when == "while it runs":
        until(lambda: finished_lines(tmp_path), STARTUP, "a first finished run")
    runner.send_signal(signal.SIGTERM)
    until(lambda: not pending(signal.SIGTERM, runner.pid), STOP, "SIGTERM to be delivered")
    os.killpg(runner.pid, signal.SIGINT)
    assert runner.wait(STARTUP) == 143
    stderr = (tmp_path / "stderr").read_text()
    assert "interrupted by SIGTERM" in stderr and "SIGINT" not in stderr and "Traceback" not in stderr
    if when == "while it runs":
        summary = json.loads(report.read_text())
        assert summary["exit_code"] == 143 and "not run" in {r["status"] for r in summary["rows"]}
    assert leftovers(out) == []
    assert_no_survivors(runner.pid)


def test_the_first_of_two_signals_wins_though_python_handles_them_in_the_order_of_their_numbers():
    """SIGTERM, then SIGINT, both while this process is inside one C call: Python calls SIGINT's
    handler first when the call returns, yet the stop request says SIGTERM, and raises it once."""
    import hashlib
    import threading

    from runner.batch.signals import Interrupted, stop_request

    for rounds, wait in ((2**20, 0.05), (2**22, 0.2), (2**24, 1.0)):  # until the call outlasts both
        with stop_request() as stop:
            together = []

            def send_both(stop=stop, together=together, wait=wait):
                time.sleep(wait)  # the main thread is in the C call by then, most likely: `together` says
                os.kill(os.getpid(), signal.SIGTERM)
                until(lambda: not pending(signal.SIGTERM), STOP, "SIGTERM to be delivered")
                os.kill(os.getpid(), signal.SIGINT)
                until(lambda: not pending(signal.SIGINT), STOP, "SIGINT to be delivered")
                together.append(stop.signum is None)  # no handler has run yet: both wait for Python

            stop.raising = True
            sender = threading.Thread(target=send_both)
            with pytest.raises(Interrupted) as raised:
                sender.start()
                hashlib.pbkdf2_hmac("sha256", b"key", b"salt", rounds)  # C, without the GIL
                time.sleep(STOP)  # not reached: the handlers run before
            sender.join()
        both_in_the_call = together == [True]
        if both_in_the_call:
            break
    assert both_in_the_call and raised.value.signum == signal.SIGTERM and stop.signum == signal.SIGTERM
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # the old handlers are back
