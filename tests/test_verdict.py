"""The one verdict function, case by case, without simulating: plain metrics dicts in, rows out."""

import json
import signal

import pytest

from runner.analysis.baselines import load_baseline, summarise, write_baseline
from runner.analysis.criteria import Criterion
from runner.analysis.verdict import SeedRun, Variant, decide

UNITS = {"rms_position_error": "m", "settling_time": "s", "g_final": "1", "min_robot_distance": "m"}


def metrics(rms=0.05, settle=2.0, g=30.0, robots=("robot",)):
    one = {"rms_position_error": rms, "settling_time": settle, "g_final": g}
    return {"units": UNITS, "robots": {r: dict(one) for r in robots}, "min_robot_distance": None}


def finished(seed=0, failure=None, **kw):
    return SeedRun(seed, "finished", metrics(**kw), failure, 1.5)


def variant(*runs, name="a", seeds=(0,), robots=("robot",), **kw):
    return Variant(name, {}, robots, seeds, runs, **kw)


def baseline_file(tmp_path, name="a", seeds=(0,), **kw):
    path = tmp_path / f"{name}.json"
    write_baseline(path, name, list(seeds), summarise([metrics(**kw) for _ in seeds]))
    return path


def test_all_passed_exits_0():
    verdict = decide([variant(finished())])
    assert verdict.exit_code == 0 and [r["status"] for r in verdict.rows] == ["passed"]
    row = verdict.rows[0]
    assert {"scenario", "robot", "variant", "seeds", "status", "reasons", "metrics", "wall_time"} <= set(row)
    assert row["metrics"]["rms_position_error"] == 0.05 and row["wall_time"] == 1.5


def test_nothing_to_run_exits_2_with_a_message():
    verdict = decide([])
    assert verdict.exit_code == 2 and "nothing to run" in verdict.message


def test_a_missing_baseline_is_a_failed_row(tmp_path):
    missing = load_baseline(tmp_path / "a.json")
    verdict = decide([variant(finished())], "check", {"a": missing})
    (row,) = verdict.rows
    assert verdict.exit_code == 1 and row["status"] == "failed"
    assert row["reasons"] == [f"no baseline {tmp_path / 'a.json'} (make one with: runner bless)"]


def test_a_regression_fails_with_baseline_and_now(tmp_path):
    base = load_baseline(baseline_file(tmp_path, g=30.0))
    verdict = decide([variant(finished(g=10.0))], "check", {"a": base})
    (row,) = verdict.rows
    assert row["status"] == "failed" and any("g_final (median)" in r for r in row["reasons"])
    compared = {c["metric"]: c for c in row["baseline"]["comparisons"]}
    assert (compared["g_final"]["baseline"], compared["g_final"]["now"], compared["g_final"]["passed"]) == (
        30.0, 10.0, False,
    )  # fmt: skip
    assert decide([variant(finished(g=30.0))], "check", {"a": base}).exit_code == 0


@pytest.mark.parametrize(
    "content, says",
    [
        ('{"version": 1, "seeds": 1, "robots": {"robot": {"g_final": {"med', "is unreadable"),
        ("", "is unreadable"),
        ("[1, 2]", "is not a JSON object"),
        ('{"version": 1, "seeds": 1, "robots": {}, "scenario": {}}', "has no robots"),
        ('{"version": 1, "seeds": 1, "scenario": {"min_robot_distance": null},'
         ' "robots": {"robot": {"g_final": {"median": NaN, "p90": 1}}}}', "is unreadable"),
        ('{"version": 1, "seeds": 1, "scenario": {"min_robot_distance": null},'
         ' "robots": {"robot": {"g_final": {"median": "x", "p90": 1}}}}', "robot.g_final"),
        ('{"version": 1, "seeds": 1, "scenario": {"min_robot_distance": null},'
         ' "robots": {"robot": {"no_such_metric": null}}}', "unknown metric"),
    ],
)  # fmt: skip
def test_a_corrupt_baseline_is_an_error_row_naming_the_file(tmp_path, content, says):
    path = tmp_path / "a.json"
    path.write_text(content)
    verdict = decide([variant(finished())], "check", {"a": load_baseline(path)})
    (row,) = verdict.rows
    assert verdict.exit_code == 1 and row["status"] == "error"
    assert str(path) in row["reasons"][0] and says in row["reasons"][0]


def test_a_null_baseline_is_refused(tmp_path):
    path = tmp_path / "a.json"
    write_baseline(path, "a", [0], summarise([metrics(rms=None, settle=None, g=None)]))
    verdict = decide([variant(finished())], "check", {"a": load_baseline(path)})
    assert verdict.rows[0]["status"] == "error" and "every statistic is null" in verdict.rows[0]["reasons"][0]


def test_bless_refuses_a_run_that_failed_or_gave_nothing():
    diverged = variant(finished(failure="left the bounds", rms=None, settle=None, g=None))
    verdict = decide([diverged], "bless")
    assert verdict.bless == [] and verdict.exit_code == 1
    assert verdict.rows[0]["reasons"] == ["seed 0: left the bounds", "not blessed: a run failed"]
    nulls = decide([variant(finished(rms=None, settle=None, g=None))], "bless")
    assert nulls.bless == [] and "not blessed: every statistic is null" in nulls.rows[0]["reasons"]
    good = decide([variant(finished())], "bless")
    assert [(name, seeds) for name, seeds, _ in good.bless] == [("a", [0])] and good.exit_code == 0


def test_a_seed_set_mismatch_is_an_error_row_saying_so(tmp_path):
    base = load_baseline(baseline_file(tmp_path, seeds=(0, 1, 2, 3, 4)))
    runs = [finished(seed=s) for s in (0, 1, 2)]
    (row,) = decide([variant(*runs, seeds=(0, 1, 2))], "check", {"a": base}).rows
    assert row["status"] == "error"
    assert "made over seeds [0, 1, 2, 3, 4], this run has seeds [0, 1, 2]" in row["reasons"][0]
    old = tmp_path / "old.json"  # a baseline written before seed lists were stored: the count
    content = json.loads(baseline_file(tmp_path, seeds=(0, 1, 2, 3, 4)).read_text())
    del content["seed_list"]
    old.write_text(json.dumps(content))
    (row,) = decide([variant(*runs, seeds=(0, 1, 2))], "check", {"a": load_baseline(old)}).rows
    assert row["status"] == "error" and "5 seeds" in row["reasons"][0]


def test_crash_is_an_error_divergence_and_dead_worker_are_failures():
    crashed = variant(SeedRun(0, "crashed", None, "crashed: ZeroDivisionError: boom", 0.1), name="c")
    died = variant(SeedRun(0, "died", None, "its worker process was killed by SIGKILL", 0.0), name="d")
    diverged = variant(finished(failure="tipped over"), name="t")
    verdict = decide([crashed, died, diverged])
    assert [r["status"] for r in verdict.rows] == ["error", "failed", "failed"] and verdict.exit_code == 1
    invalid = variant(SeedRun(0, "invalid", None, "no joint named x", 0.0))
    assert decide([invalid]).exit_code == 2


def test_criteria_apply_to_the_robot_that_breaks_them():
    v = variant(finished(robots=("a", "b")), robots=("a", "b"),
                robot_criteria={"b": {"g_final": Criterion(max=20)}})  # fmt: skip
    rows = decide([v]).rows
    assert [r["status"] for r in rows] == ["passed", "failed"]
    assert rows[1]["reasons"] == ["criterion failed: b: g_final = 30 1, expected <= 20"]


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_stopped_batch_lists_what_did_not_run(signum, code):
    half = variant(finished(seed=0), name="half", seeds=(0, 1))
    verdict = decide([variant(finished()), half, variant(name="none")], stopped=signum)
    assert verdict.exit_code == code
    assert [r["status"] for r in verdict.rows] == ["passed", "not run", "not run"]
    assert verdict.rows[1]["reasons"][0].endswith("1 of 2 seeds finished")
    assert "2 of 3 rows not run" in verdict.message
