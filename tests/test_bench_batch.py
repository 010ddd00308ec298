"""The batch benchmark's arithmetic: the bounds it derives from measured CPU times (issue 23)."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
from bench_batch import Batch, Run, longest_first, split  # noqa: E402


def test_longest_first_puts_each_run_on_the_worker_that_frees_up_first():
    assert longest_first([1, 1, 1, 1], 2) == 2
    assert longest_first([3, 2, 2, 1], 2) == 4  # 3+1 and 2+2
    assert longest_first([6, 1, 1], 2) == 6  # one long run ends last, whatever the rest


def test_the_bounds_come_from_the_serial_part_the_imbalance_and_what_jobs_n_overlaps():
    # 10 s of CPU: runs of 4 s and 4 s, so 2 s serial (s = 0.2); 1.5 s of it before the first run,
    # 1 s of which loads the simulator: at jobs 2 it goes beside the other 0.5 s
    even = Batch(10.0, 10.0, 1.0, [Run("a", 2.0, 6.0, 1.5, 4.0), Run("b", 6.0, 10.0, 5.5, 4.0)])
    slower = Batch(6.0, 1.0, 0.0, [Run("a", 0.5, 5.5, 0.2, 5.0), Run("b", 0.5, 5.5, 0.2, 5.0)])  # together
    amdahl, balanced, overlapped, shared = even.bounds(slower, 2)
    assert amdahl == pytest.approx(1 / (0.2 + 0.8 / 2))
    assert balanced == pytest.approx(10 / (2 + 4))
    assert overlapped == pytest.approx(10 / (2 - 0.5 + 4))
    assert shared == pytest.approx(10 / (2 - 0.5 + 5))
    uneven = Batch(10.0, 10.0, 1.0, [Run("r", 2.0, 8.0, 1.5, 6.0), Run("r", 8.0, 10.0, 7.5, 2.0)])
    assert uneven.bounds(slower, 2)[1] == pytest.approx(10 / (2 + 6))  # the 6 s run is the parallel part
    assert (uneven.before, uneven.after, uneven.serial) == (2.0, 0.0, 2.0)


def test_the_files_split_into_groups_of_about_equal_cpu_time_by_their_runs():
    """The independent batches that measure what the machine allows: each file whole in one group."""
    scenarios = Path(__file__).resolve().parent.parent / "scenarios"
    runs = [Run("circle_drift", 0, 0, 0, 5.0), Run("convoy", 0, 0, 0, 3.0), Run("push", 0, 0, 0, 1.5),
            Run("push", 0, 0, 0, 1.5), Run("sine", 0, 0, 0, 1.0)]  # fmt: skip
    first, second = split(scenarios, runs, 2)
    names = [{path.stem for path in group} for group in (first, second)]
    assert "circle_drift" in names[0] and {"convoy", "push"} <= names[1] and "sine" in names[0]
    shipped = [path for path in scenarios.rglob("*.yaml") if not path.name.startswith("_")]
    assert sorted(first + second) == sorted(shipped)
