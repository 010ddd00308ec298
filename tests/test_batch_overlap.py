"""The local batch keeps its serial part short (issue 23): the workers' forkserver loads the simulator
while the batch's process reads the scenarios, that process never loads the simulator or matplotlib
itself, and the workers take the costliest jobs first. (How fast it is: benchmarks/bench_batch.py.)"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from test_signals import SCENARIO  # a short circle, named and timed by the test

from runner.batch import jobs as batch
from runner.batch import preload
from runner.batch.signals import stop_request
from runner.cli import main
from runner.scenario import load
from runner.scenario.load import load_scenario


@pytest.fixture
def suite(tmp_path):
    """Two one-second scenarios, one with two variants of a group (a comparison to draw with figures)."""
    folder = tmp_path / "suite"
    folder.mkdir()
    (folder / "a.yaml").write_text(SCENARIO.format(name="a", duration=1))
    (folder / "m.yaml").write_text(
        SCENARIO.format(name="m", duration=1) + "group: g\nmatrix: {controller.mu: [0.1, 0.3]}\n"
    )
    return folder


def test_the_batch_process_loads_neither_the_simulator_nor_matplotlib_when_workers_run(suite, tmp_path):
    out = tmp_path / "out"
    probe = (
        "import json, sys\n"
        "from runner.cli import main\n"
        f"code = main([{str(suite)!r}, '--jobs', '2', '--out', {str(out)!r}, '--no-video', '--no-figures'])\n"
        "heavy = ('runner.api', 'runner.sim', 'pybullet', 'matplotlib', 'cv2')\n"
        "print(json.dumps([code, sorted(m for m in heavy if m in sys.modules)]))\n"
    )
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300)
    assert json.loads(done.stdout.splitlines()[-1]) == [0, []], done.stderr
    assert sorted(p.name for p in out.iterdir()) == ["a", "m__mu=0.1", "m__mu=0.3", "report"]


def test_the_workers_start_before_the_scenarios_load(suite, tmp_path, monkeypatch):
    events = []
    real_start, real_load = preload.start_workers, load.load_scenarios

    def start(figures=True):
        events.append(("workers", figures))
        return real_start(figures)

    def loaded(path, *args, **kwargs):
        events.append(("load", path.name))
        return real_load(path, *args, **kwargs)

    monkeypatch.setattr(preload, "start_workers", start)
    monkeypatch.setattr(load, "load_scenarios", loaded)
    out = str(tmp_path / "out")
    assert main([str(suite), "--jobs", "2", "--out", out, "--no-video", "--no-figures"]) == 0
    assert events[:3] == [("workers", False), ("load", "a.yaml"), ("load", "m.yaml")]


def test_no_workers_start_for_one_file_before_it_is_known_to_make_several_jobs(
    write_yaml, tmp_path, monkeypatch
):
    events = []
    monkeypatch.setattr(preload, "start_workers", lambda figures=True: events.append("workers"))
    assert main([str(write_yaml(SCENARIO.format(name="one", duration=1))), "--jobs", "2",
                 "--out", str(tmp_path / "out"), "--no-video"]) == 0  # fmt: skip
    assert events == []  # one job: it runs in the command's own process


def test_workers_take_the_costliest_jobs_first_and_the_results_keep_the_job_order(write_yaml, monkeypatch):
    durations = {"short": 1, "long": 4, "tie_a": 2, "video": 2, "tie_b": 2}
    scenarios = []
    for name, duration in durations.items():
        text = SCENARIO.format(name=name, duration=duration) + f"video: {{enabled: {name == 'video'}}}\n"
        scenarios.append(load_scenario(write_yaml(text, f"{name}.yaml")))
    taken = []

    def pool(tasks, workers, work, *, on_done, **_):
        assert work == preload.WORK
        for position, job in reversed(list(enumerate(tasks))):  # they may come back in any order
            taken.insert(0, job.scenario.name)
            result = batch.JobResult(job.scenario.name, job.group, 0, "finished", {}, None, 0.0, None)
            on_done(position, result)

    monkeypatch.setattr(batch, "run_pool", pool)
    monkeypatch.setattr(preload, "start_workers", lambda figures=True: None)
    heard = []
    with stop_request() as stop:
        results = batch.run_jobs(batch.jobs_for(scenarios, None, None), 2, stop, heard.append)
    # a video counts as VIDEO_COST robots more; ties keep their order
    assert taken == ["video", "long", "tie_a", "tie_b", "short"]
    assert [r.job_name for r in results] == list(durations)
    assert [r.job_name for r in heard] == ["short", "tie_b", "tie_a", "long", "video"]


def test_the_workers_preload_the_simulator_but_not_the_ekf(monkeypatch):
    """filterpy loads scipy.stats (0.65 s): preloaded, it would hold back every worker, while most runs
    need none. The work's module must not load it either."""
    import multiprocessing
    import multiprocessing.forkserver

    asked = []
    context = multiprocessing.get_context("forkserver")
    monkeypatch.setattr(context, "set_forkserver_preload", asked.append)
    monkeypatch.setattr(multiprocessing.forkserver, "ensure_running", lambda: None)
    preload.start_workers(figures=False)
    assert asked == [[preload.WORK.partition(":")[0]]]
    module = preload.WORK.partition(":")[0]
    probe = f"import sys, {module}; print(sorted({{'filterpy', 'scipy.stats'}} & set(sys.modules)))"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300)
    assert done.stdout.strip() == "[]", done.stdout + done.stderr


def test_a_worker_keeps_the_memory_a_run_frees_for_the_next_one(tmp_path):
    """glibc handed a run's freed memory back to the kernel, so that each run in a worker faulted it
    in again (7,400 page faults a run on the paper's circle, every run); kept, a worker's runs after
    its first fault in a few pages. Page faults are counted by the kernel: no clock is involved."""
    (tmp_path / "s.yaml").write_text(SCENARIO.format(name="again", duration=2))
    faults = tmp_path / "faults"
    work = "import sys; from runner.batch import preload; preload.WORK = 'fault_work:run_job'; " \
           "from runner.cli import main; sys.exit(main())"  # fmt: skip
    command = [sys.executable, "-c", work, str(tmp_path / "s.yaml"), "--seeds", "6", "--jobs", "2"]
    env = {**os.environ, "FAULTS": str(faults), "PYTHONPATH": str(Path(__file__).parent)}
    command += ["--no-video", "--no-figures", "--out", str(tmp_path / "out")]
    done = subprocess.run(command, capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stderr
    runs: dict[str, list[int]] = {}
    for line in faults.read_text().splitlines():
        pid, count = line.split()
        runs.setdefault(pid, []).append(int(count))
    later = [count for counts in runs.values() for count in counts[1:]]
    assert len(later) >= 3 and max(later) < 1000, runs
