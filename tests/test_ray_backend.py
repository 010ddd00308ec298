"""The batch on Ray (`--backend ray`): the same bytes, the same failures and the same JUnit as a local batch.

One local Ray of 2 CPUs serves the whole module (starting one costs seconds). Without the Ray extra
the tests that need Ray are skipped, saying so in pytest's summary (`-rs`), and the others still run.
"""

import importlib.util
import re
import sys

import pytest

from runner.batch.jobs import jobs_for
from runner.cli import main
from runner.results import folder_files
from runner.scenario.load import load_scenario

needs_ray = pytest.mark.skipif(
    importlib.util.find_spec("ray") is None,
    reason="Ray is not installed: it is an optional extra; README's install has it"
    " (pip install -c constraints.txt -e '.[dev,ray,docs]')",
)

SCENARIO = """
name: sweep
duration: 1.5
robot:
  initial_pose: {x: 1.3, y: 0.0, theta: 1.5707963}
path: {type: circle, radius: 1.0, period: 20}
controller: {g_init: 30, mu: 0.3}
seeds: 2
matrix:
  controller.mu: [0.1, 0.3]
"""
# Diverged at t = 0: the robot starts outside its bounds.
AWAY = """
name: away
duration: 1.5
robot:
  initial_pose: {x: 1.3, y: 0.0, theta: 1.5707963}
path: {type: circle, radius: 1.0, period: 20}
guards: {bounds: 0.1}
"""


def test_without_ray_the_backend_is_a_one_line_usage_error(tmp_path, monkeypatch, capsys):
    (tmp_path / "s.yaml").write_text(SCENARIO)
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError
    code = main([str(tmp_path / "s.yaml"), "--backend", "ray", "--out", str(tmp_path / "out"), "--no-video"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "pip install" in err and "[ray]" in err
    assert not (tmp_path / "out" / "sweep__controller.mu=0.1__seed=1").exists()


def test_address_without_the_ray_backend_is_a_usage_error(tmp_path, capsys):
    (tmp_path / "s.yaml").write_text(SCENARIO)
    assert main([str(tmp_path / "s.yaml"), "--address", "auto", "--out", str(tmp_path / "out")]) == 2
    assert "--backend ray" in capsys.readouterr().err


@needs_ray
def test_a_ray_cluster_that_is_not_there_is_a_one_line_usage_error(tmp_path, monkeypatch, capsys):
    (tmp_path / "s.yaml").write_text(SCENARIO)
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    args = [str(tmp_path / "s.yaml"), "--backend", "ray", "--address", "auto", "--out", str(tmp_path / "out")]
    assert main(args) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if "cannot join Ray" in line]
    assert len(err) == 1 and "auto" in err[0]


@needs_ray
def test_an_address_where_nothing_listens_fails_in_seconds_not_minutes(tmp_path, capsys):
    """Ray's own join retries for minutes; a closed local port is refused at once."""
    import socket

    (tmp_path / "s.yaml").write_text(SCENARIO)
    with socket.socket() as probe:  # a port that was free a moment ago: nothing listens there
        probe.bind(("127.0.0.1", 0))
        address = f"127.0.0.1:{probe.getsockname()[1]}"
    args = [str(tmp_path / "s.yaml"), "--backend", "ray", "--address", address]
    assert main([*args, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"cannot join Ray at {address}: nothing accepts a connection" in err[0]


@pytest.fixture(scope="module")
def local_ray():
    """The ray module, with a local Ray started."""
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


def times_out(text: str) -> str:
    return re.sub(r'time="[^"]*"', 'time=""', text)


@needs_ray
def test_a_ray_batch_writes_the_bytes_of_a_local_one_and_reports_a_failure_alike(local_ray, tmp_path, capsys):
    suite = tmp_path / "suite"
    suite.mkdir()
    (suite / "sweep.yaml").write_text(SCENARIO)
    (suite / "away.yaml").write_text(AWAY)
    outs = {}
    for backend, flags in (("local", ["--jobs", "1"]), ("ray", ["--backend", "ray"])):
        out, junit = tmp_path / backend, tmp_path / f"{backend}.xml"
        args = [str(suite), *flags, "--out", str(out), "--junit", str(junit), "--no-video", "--no-figures"]
        assert main(args) == 1  # `away` diverged
        outs[backend] = (out, times_out(junit.read_text()), capsys.readouterr().out)
    (local, local_junit, local_lines), (remote, ray_junit, ray_lines) = outs["local"], outs["ray"]

    names = sorted(p.name for p in local.iterdir() if p.name.startswith("sweep"))
    assert len(names) == 4 and names == sorted(p.name for p in remote.iterdir() if p.name.startswith("sweep"))
    for name in names:
        for file in ("metrics.json", "timeseries.csv"):
            assert (remote / name / file).read_bytes() == (local / name / file).read_bytes(), (name, file)
        tree = sorted(p.relative_to(remote / name).as_posix() for p in (remote / name).rglob("*"))
        assert tree == sorted(p.relative_to(local / name).as_posix() for p in (local / name).rglob("*"))
    assert ray_junit == local_junit
    away = [re.sub(r"^away: [0-9.]+ s: | -> .*$", "", line) for line in (local_lines + ray_lines).splitlines()
            if line.startswith("away: ")]  # fmt: skip
    assert len(away) == 2 and away[0] == away[1] and "left the bounds" in away[0]
    assert re.search(r"^away\s+robot\s.*failed$", ray_lines, re.M)
    for name in names:  # a progress line per finished run, naming its folder on the driver
        assert f"{name}: " in ray_lines and f"-> {remote / name}/" in ray_lines
    assert not [p for p in remote.iterdir() if p.name.startswith(".")]  # no staging left


@needs_ray
def test_a_task_whose_worker_dies_is_a_died_result(local_ray, tmp_path):
    from runner.batch.ray_backend import _finish

    (tmp_path / "away.yaml").write_text(AWAY)
    job = jobs_for([load_scenario(tmp_path / "away.yaml")], None, tmp_path / "out")[0]

    @local_ray.remote(max_retries=0)
    def killed():
        import os

        os._exit(9)

    done, heard = {}, []
    _finish(local_ray, killed.remote(), job, 0, done, heard.append)
    assert done[0].kind == "died" and "worker died" in done[0].failure and heard == [done[0]]
    assert not (tmp_path / "out").exists()


@needs_ray
def test_sigterm_cancels_the_outstanding_tasks_and_keeps_what_finished(local_ray, tmp_path):
    """In a process of its own (with its own local Ray), as a CI job would stop it.

    Two runs have ended before their lines are read, as under load: the output is read through its one
    buffered reader to the end (`communicate` after `readline` loses the lines readline read ahead,
    which once failed this test with a folder "not printed")."""
    import json
    import signal
    import subprocess
    import threading
    import time

    longer = SCENARIO.replace("duration: 1.5", "duration: 4").replace("seeds: 2", "seeds: 4")
    (tmp_path / "s.yaml").write_text(longer)
    out, summary = tmp_path / "out", tmp_path / "s.json"
    flags = ["--backend", "ray", "--jobs", "2", "--no-video", "--no-figures"]
    command = [sys.executable, "-m", "runner.cli", str(tmp_path / "s.yaml"), *flags]
    command += ["--out", str(out), "--json", str(summary)]
    runs = lambda: [p for p in out.iterdir() if p.name.startswith("sweep")] if out.is_dir() else []  # noqa: E731
    batch = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    watchdog = threading.Timer(120, batch.kill)  # a batch that hangs fails the test, not hangs it
    watchdog.start()
    try:
        while len(runs()) < 2 and batch.poll() is None:
            time.sleep(0.05)
        first = ""
        while " s: " not in first and batch.poll() is None:  # the first finished run's line (Ray
            first += batch.stdout.readline()  # may print a line of its own before it)
        batch.send_signal(signal.SIGTERM)
        rest = batch.stdout.read()
        batch.wait()
    finally:
        watchdog.cancel()
        batch.kill()
    assert batch.returncode == 143 and " s: " in first, first + rest
    report = json.loads(summary.read_text())
    assert report["exit_code"] == 143 and [row["status"] for row in report["rows"]] == ["not run"] * 2
    finished = runs()
    assert 2 <= len(finished) < 8 and len(finished) == first.count(" s: ") + rest.count(" s: "), first + rest
    assert all((p / "metrics.json").is_file() for p in finished)
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no staging left


@needs_ray
def test_a_task_done_but_not_yet_heard_when_the_batch_stops_leaves_no_folder(
    local_ray, tmp_path, monkeypatch
):
    """As with local workers (test_signals): `held` has run on its worker when SIGTERM comes, before
    the driver hears it; the driver writes a folder only as it reports its run, so `held` leaves none."""
    import os
    import signal
    import time

    from runner.batch import ray_backend
    from runner.batch.signals import stop_request

    real, driver, out = ray_backend.run_on_worker, os.getpid(), tmp_path / "out"

    def held(job, urdfs):
        result = real(job, urdfs)
        if job.scenario.name == "held":
            while not (out / "a").is_dir():  # a's run reported first, so that one run is
                time.sleep(0.05)
            os.kill(driver, signal.SIGTERM)
            time.sleep(600)  # cancelled by the stopped batch
        return result

    monkeypatch.setattr(ray_backend, "run_on_worker", held)
    for name in ("a", "held"):
        text = AWAY.replace("away", name) + "video: {enabled: false}\nfigures: false\n"
        (tmp_path / f"{name}.yaml").write_text(text)
    scenarios = [load_scenario(tmp_path / f"{name}.yaml") for name in ("a", "held")]
    heard = []
    with stop_request() as stop:
        results = ray_backend.run_ray(jobs_for(scenarios, None, out), 2, stop, heard.append)
    assert stop.signum == signal.SIGTERM and heard == results and [r.job_name for r in results] == ["a"]
    assert [p.name for p in out.iterdir()] == ["a"]


@needs_ray
def test_a_urdf_with_meshes_runs_on_ray_from_any_working_directory(
    local_ray, tmp_path, monkeypatch, mesh_urdf
):
    """The task carries the URDF's tree (../meshes/body.obj too): the worker's copy loads, and the
    results folder holds the same tree as a local run's."""
    package = mesh_urdf.parent.parent
    scenario = "name: meshy\nduration: 1\nrobot: {urdf: urdf/meshbot.urdf}\n"
    (package / "s.yaml").write_text(scenario + "path: {type: circle, radius: 1.0, period: 20}\n")
    monkeypatch.chdir(tmp_path)  # not the package: relative mesh names must not resolve by luck
    flags = ["--no-video", "--no-figures", "--out", str(tmp_path / "out")]
    assert main([str(package / "s.yaml"), "--backend", "ray", "--jobs", "1", *flags]) == 0
    assert main([str(package / "s.yaml"), "--jobs", "1", *flags[:-1], str(tmp_path / "local")]) == 0
    tree = tmp_path / "out" / "meshy" / "robots"
    assert (tree / "meshbot" / "meshes" / "body.obj").read_bytes() == (
        package / "meshes" / "body.obj"
    ).read_bytes()
    assert folder_files(tree) == folder_files(tmp_path / "local" / "meshy" / "robots")


@needs_ray
@pytest.mark.parametrize("deaths", [1, 2])
def test_a_task_whose_worker_dies_is_run_once_more(local_ray, tmp_path, monkeypatch, deaths):
    """The task's Ray worker process ends mid-task (as a lost node or the out-of-memory killer would
    end it): the job runs again; a second death is a "died" result, after 2 attempts."""
    from runner.batch import ray_backend
    from runner.batch.signals import stop_request

    real = ray_backend.run_on_worker

    def dies(job, urdfs):
        if job.attempt <= deaths:
            import os

            os._exit(9)
        return real(job, urdfs)

    monkeypatch.setattr(ray_backend, "run_on_worker", dies)
    (tmp_path / "away.yaml").write_text(AWAY + "video: {enabled: false}\nfigures: false\n")
    jobs = jobs_for([load_scenario(tmp_path / "away.yaml")], None, tmp_path / "out")
    heard = []
    with stop_request() as stop:
        (result,) = ray_backend.run_ray(jobs, 1, stop, heard.append)
    assert heard == [result] and result.attempts == 2
    if deaths == 1:
        assert result.kind == "finished" and "left the bounds" in result.failure, result
        assert (tmp_path / "out" / "away" / "metrics.json").is_file()
    else:
        assert result.kind == "died" and "its Ray worker died" in result.failure
        assert not (tmp_path / "out").exists()
