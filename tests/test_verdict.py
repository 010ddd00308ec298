"""The one verdict function, case by case, without simulating: plain metrics dicts in, rows out."""

import json
import re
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
    verdict = decide([variant(finished(), criteria={"rms_position_error": Criterion(max=0.1)})])
    assert verdict.exit_code == 0 and [r["status"] for r in verdict.rows] == ["passed"]
    row = verdict.rows[0]
    assert {"scenario", "robot", "variant", "seeds", "status", "reasons", "metrics", "wall_time"} <= set(row)
    assert row["metrics"]["rms_position_error"] == 0.05 and row["wall_time"] == 1.5


def test_nothing_to_run_exits_2_with_a_message():
    verdict = decide([])
    assert verdict.exit_code == 2 and "nothing to run" in verdict.message


def test_a_missing_baseline_is_a_new_row_that_strict_fails(tmp_path):
    missing = load_baseline(tmp_path / "a.json")
    verdict = decide([variant(finished())], "check", {"a": missing})
    (row,) = verdict.rows
    assert verdict.exit_code == 0 and row["status"] == "new"
    assert row["reasons"] == [f"new: no baseline {tmp_path / 'a.json'} (make one with: runner bless)"]
    strict = decide([variant(finished())], "check", {"a": missing}, strict=True)
    (row,) = strict.rows
    assert strict.exit_code == 1 and row["status"] == "failed"
    assert row["reasons"] == [
        f"new (--strict fails it): no baseline {tmp_path / 'a.json'} (make one with: runner bless)"
    ]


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


def test_crash_and_dead_worker_are_errors_divergence_is_a_failure():
    crashed = variant(SeedRun(0, "crashed", None, "crashed: ZeroDivisionError: boom", 0.1), name="c")
    died = variant(SeedRun(0, "died", None, "its worker process was killed by SIGKILL", 0.0), name="d")
    diverged = variant(finished(failure="tipped over"), name="t")
    verdict = decide([crashed, died, diverged])
    assert [r["status"] for r in verdict.rows] == ["error", "error", "failed"] and verdict.exit_code == 1
    invalid = variant(SeedRun(0, "invalid", None, "no joint named x", 0.0))
    assert decide([invalid]).exit_code == 2


def test_criteria_apply_to_the_robot_that_breaks_them():
    v = variant(finished(robots=("a", "b")), robots=("a", "b"),
                robot_criteria={"b": {"g_final": Criterion(max=20)}})  # fmt: skip
    rows = decide([v]).rows
    assert [r["status"] for r in rows] == ["unchecked", "failed"]  # a has no criterion
    assert rows[1]["reasons"] == ["criterion failed: b: g_final = 30, expected <= 20"]


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_stopped_batch_lists_what_did_not_run(signum, code):
    half = variant(finished(seed=0), name="half", seeds=(0, 1))
    verdict = decide([variant(finished()), half, variant(name="none")], stopped=signum)
    assert verdict.exit_code == code
    assert [r["status"] for r in verdict.rows] == ["unchecked", "not run", "not run"]
    assert verdict.rows[1]["reasons"][0].endswith("1 of 2 seeds finished")
    assert verdict.rows[1]["partial"] and verdict.rows[1]["metrics"]["rms_position_error"] == 0.05
    assert "2 of 3 rows not run" in verdict.message


def check_rows(tmp_path, base_runs, now_runs, strict=False, **kw):
    """check: `now_runs` (metrics dicts, one per seed) against a baseline blessed from `base_runs`."""
    path = tmp_path / "a.json"
    seeds = list(range(len(base_runs)))
    write_baseline(path, "a", seeds, summarise(base_runs))
    robots = tuple(now_runs[0]["robots"])
    runs = [SeedRun(s, "finished", m, None, 1.0) for s, m in zip(seeds, now_runs, strict=True)]
    v = variant(*runs, seeds=tuple(seeds), robots=robots, **kw)
    return decide([v], "check", {"a": load_baseline(path)}, strict=strict)


def test_a_robot_of_the_baseline_the_run_lacks_is_a_failed_row_naming_it(tmp_path):
    verdict = check_rows(tmp_path, [metrics(robots=("a", "b"))], [metrics(robots=("a", "c"))])
    rows = {r["robot"]: r for r in verdict.rows}
    assert [r["robot"] for r in verdict.rows] == ["a", "c", "b"] and verdict.exit_code == 1
    assert rows["a"]["status"] == "passed" and rows["c"]["status"] == "new"
    assert rows["b"]["status"] == "failed" and rows["b"]["metrics"] == {} and rows["b"]["wall_time"] == 0.0
    assert rows["b"]["reasons"] == [
        f"b is in baseline {tmp_path / 'a.json'} but not in this run (removed or renamed?)"
    ]
    assert rows["c"]["reasons"] == [f"new: c is not in baseline {tmp_path / 'a.json'} (runner bless adds it)"]


def test_a_robot_new_to_the_baseline_is_new_and_strict_fails_it(tmp_path):
    verdict = check_rows(tmp_path, [metrics(robots=("a",))], [metrics(robots=("a", "b"))])
    assert [r["status"] for r in verdict.rows] == ["passed", "new"] and verdict.exit_code == 0
    strict = check_rows(tmp_path, [metrics(robots=("a",))], [metrics(robots=("a", "b"))], strict=True)
    assert [r["status"] for r in strict.rows] == ["passed", "failed"] and strict.exit_code == 1


def with_metric(name, value, robots=("robot",)):
    m = metrics(robots=robots)
    for r in robots:
        m["robots"][r][name] = value
    m["units"] = {**UNITS, name: "1"}
    return m


@pytest.mark.parametrize("metric", ["rms_position_error", "nees_in_95", "g_final", "mean_nees"])
def test_a_metric_the_run_lacks_fails_whichever_way_is_better(tmp_path, metric):
    now = metrics()
    now["robots"]["robot"].pop(metric, None)
    (row,) = check_rows(tmp_path, [with_metric(metric, 0.5)], [now]).rows
    assert row["status"] == "failed"
    said = rf"{metric} \(median\): baseline 0\.5\b.*, now absent"  # the unit after 0.5, if any
    assert any(re.search(said, r) for r in row["reasons"]), row["reasons"]


@pytest.mark.parametrize(
    "metric", ["rms_position_error", "nees_in_95", "g_final", "mean_nees", "settling_time"]
)
def test_a_number_that_became_null_fails_whichever_way_is_better(tmp_path, metric):
    (row,) = check_rows(tmp_path, [with_metric(metric, 0.5)], [with_metric(metric, None)]).rows
    assert row["status"] == "failed"
    said = rf"{metric} \(median\): baseline 0\.5\b.*, now null"
    assert any(re.search(said, r) for r in row["reasons"]), row["reasons"]


def test_null_is_judged_by_what_it_means_for_the_metric(tmp_path):
    # settling_time: null is "never settled", worse than settling at any time
    never, settled = with_metric("settling_time", None), with_metric("settling_time", 4.0)
    assert check_rows(tmp_path, [settled], [never]).rows[0]["status"] == "failed"
    assert check_rows(tmp_path, [never], [settled]).rows[0]["status"] == "passed"  # it settles now
    # mean_nees: null is "no covariance": gaining one is a change of set-up, as is losing it
    assert (
        check_rows(tmp_path, [with_metric("mean_nees", None)], [with_metric("mean_nees", 3.0)]).exit_code == 1
    )
    # min_robot_distance (higher is better): null is "one robot", so two robots where one was fails
    one = metrics(robots=("a", "b"))
    two = {**one, "min_robot_distance": 1.5}
    assert check_rows(tmp_path, [two], [one]).exit_code == 1
    assert check_rows(tmp_path, [one], [two]).exit_code == 1
    assert check_rows(tmp_path, [two], [two]).exit_code == 0


@pytest.mark.parametrize(
    "robots, says",
    [
        ('{"robot": {}}', "has robot robot with no metrics: bless it again"),
        (
            '{"robot": {"g_final": null, "no_such_metric": null}}',
            "names an unknown metric robot.no_such_metric",
        ),
    ],
)
def test_a_baseline_robot_without_metrics_or_with_unknown_ones_is_an_error_row(tmp_path, robots, says):
    path = tmp_path / "a.json"
    path.write_text(
        '{"version": 1, "seeds": 1, "scenario": {"min_robot_distance": null}, "robots": ' + robots + "}"
    )
    verdict = decide([variant(finished())], "check", {"a": load_baseline(path)})
    (row,) = verdict.rows
    assert row["status"] == "error" and row["reasons"] == [f"baseline {path} {says}"]
    assert verdict.exit_code == 1


def test_nothing_checked_is_unchecked_not_passed_and_exits_0(tmp_path):
    for mode in ("run", "bless"):
        verdict = decide([variant(finished())], mode)
        (row,) = verdict.rows
        assert row["status"] == "unchecked" and verdict.exit_code == 0
        assert row["reasons"] == ["unchecked: no criterion applies and no baseline was compared"]
    scenario_wide = variant(finished(robots=("a", "b")), robots=("a", "b"),
                            criteria={"min_robot_distance": Criterion(min=0.5)})  # fmt: skip
    assert [r["status"] for r in decide([scenario_wide]).rows] == ["failed", "failed"]  # null: one robot
    base = load_baseline(baseline_file(tmp_path))
    assert decide([variant(finished())], "check", {"a": base}).rows[0]["status"] == "passed"


def test_a_dead_worker_is_an_error_and_the_seeds_that_finished_keep_their_metrics(tmp_path):
    killed = SeedRun(2, "died", None, "its worker process was killed by SIGKILL", 0.0, attempts=2)
    runs = [finished(seed=0, rms=0.04), finished(seed=1, rms=0.06), killed]
    v = variant(*runs, seeds=(0, 1, 2), criteria={"rms_position_error": Criterion(max=0.01)})
    (row,) = decide([v]).rows
    assert row["status"] == "error" and row["partial"] and row["aggregated"] == 2 and row["seeds"] == 3
    assert row["metrics"]["rms_position_error"] == pytest.approx(0.05)  # the median of the two
    assert row["reasons"] == [
        "seed 2: its worker process was killed by SIGKILL (after 2 attempts)",
        "not judged: the aggregate is over 2 of 3 seeds (partial),"
        " so neither criteria nor baseline were checked",
    ]
    base = load_baseline(baseline_file(tmp_path, seeds=(0, 1, 2), rms=0.001))
    (row,) = decide([v], "check", {"a": base}).rows
    assert row["status"] == "error" and row["baseline"]["comparisons"] == []  # not compared as if complete
    blessed = decide([v], "bless")
    assert blessed.bless == [] and blessed.rows[0]["status"] == "error"


def test_a_seed_that_finished_on_its_retry_says_so_and_counts():
    retried = SeedRun(1, "finished", metrics(), None, 1.0, attempts=2)
    v = variant(finished(seed=0), retried, seeds=(0, 1), criteria={"rms_position_error": Criterion(max=0.1)})
    verdict = decide([v])
    (row,) = verdict.rows
    assert row["status"] == "passed" and not row["partial"] and verdict.exit_code == 0
    assert row["reasons"] == ["seed 1: its worker died; retried, it finished on attempt 2"]


def test_nothing_to_run_has_no_rows_and_nothing_to_bless_and_a_bad_mode_is_refused():
    verdict = decide([])
    assert (verdict.rows, verdict.bless) == ([], [])
    with pytest.raises(ValueError, match=r"mode must be one of \('run', 'bless', 'check'\) \(got 'judge'\)"):
        decide([variant(finished())], "judge")
    assert decide([variant(finished())]).message is None  # a batch that was not stopped says nothing


@pytest.mark.parametrize("stopped, why", [(signal.SIGTERM, " (stopped by SIGTERM)"), (None, "")])
def test_seeds_that_did_not_run_come_first_in_the_reasons_saying_what_stopped_them(stopped, why):
    crashed = SeedRun(1, "crashed", metrics(), "crashed: boom", 0.1)  # its metrics are not aggregated
    (row,) = decide([variant(finished(seed=0), crashed, seeds=(0, 1, 2))], stopped=stopped).rows
    assert row["reasons"][:2] == [f"not run{why}: 2 of 3 seeds finished", "seed 1: crashed: boom"]
    assert (row["aggregated"], row["partial"]) == (1, True)


def test_a_baseline_shown_with_a_row_names_its_file_and_seeds_and_only_check_reads_one(tmp_path):
    verdict = check_rows(tmp_path, [metrics(), metrics()], [metrics(), metrics()])
    (row,) = verdict.rows
    assert (row["baseline"]["file"], row["baseline"]["seeds"]) == (str(tmp_path / "a.json"), [0, 1])
    path = tmp_path / "a.json"
    older = {k: v for k, v in json.loads(path.read_text(encoding="utf-8")).items() if k != "seed_list"}
    path.write_text(json.dumps(older), encoding="utf-8")
    v = variant(finished(seed=0), finished(seed=1), seeds=(0, 1))
    (row,) = decide([v], "check", {"a": load_baseline(path)}).rows
    assert row["baseline"]["seeds"] == 2  # a file without its seed list: only the count
    for mode in ("run", "bless"):
        (row,) = decide([variant(finished())], mode, {"a": load_baseline(path)}).rows
        assert row["baseline"] is None and row["status"] == "unchecked"
    (row,) = decide([variant(finished())], "check", {}).rows
    assert row["reasons"] == ["new: no baseline for a (make one with: runner bless)"]


def test_a_robot_of_the_baseline_is_a_failed_row_even_when_no_seed_finished(tmp_path):
    path = baseline_file(tmp_path, robots=("robot", "gone"))
    crashed = SeedRun(0, "crashed", None, "crashed: boom", 0.1)
    rows = decide([variant(crashed)], "check", {"a": load_baseline(path)}).rows
    assert [(r["robot"], r["status"], r["aggregated"]) for r in rows] == [
        ("robot", "error", 0),
        ("gone", "failed", 0),
    ]
    half = variant(finished(seed=0), SeedRun(1, "crashed", None, "crashed: boom", 0.1), seeds=(0, 1))
    two = load_baseline(baseline_file(tmp_path, seeds=(0, 1), robots=("robot", "gone")))
    rows = decide([half], "check", {"a": two}).rows  # partial: not compared, but the gone robot fails
    assert [(r["robot"], r["status"]) for r in rows] == [("robot", "error"), ("gone", "failed")]


def test_the_scenario_wide_distance_is_checked_against_its_criterion_by_its_median():
    near = metrics(robots=("a", "b")) | {"min_robot_distance": 0.3}
    far = metrics(robots=("a", "b")) | {"min_robot_distance": 0.9}
    runs = [SeedRun(s, "finished", m, None, 1.0) for s, m in enumerate([near, near, far])]
    v = variant(
        *runs, seeds=(0, 1, 2), robots=("a", "b"), criteria={"min_robot_distance": Criterion(min=0.5)}
    )
    rows = decide([v]).rows
    assert [r["status"] for r in rows] == ["failed", "failed"]
    assert rows[0]["reasons"] == ["criterion failed: min_robot_distance = 0.3 m, expected >= 0.5 m"]


def test_the_baseline_a_row_shows_is_its_file_seeds_and_comparisons(tmp_path):
    path = tmp_path / "a.json"
    path.write_text("{", encoding="utf-8")
    (row,) = decide([variant(finished())], "check", {"a": load_baseline(path)}).rows
    assert row["baseline"] == {"file": str(path), "seeds": None, "comparisons": []}  # unusable
    (row,) = check_rows(tmp_path, [metrics()], [metrics(rms=0.5)]).rows
    (rms,) = [c for c in row["baseline"]["comparisons"] if c["metric"] == "rms_position_error"]
    assert rms == {"robot": "robot", "metric": "rms_position_error", "statistic": "median", "baseline": 0.05,
                   "now": 0.5, "allowed": "<= 0.0545", "passed": False, "absent": False}  # fmt: skip
    assert row["robots_in_scenario"] == 1


def test_a_baseline_file_records_its_variant_s_name_beside_the_scenario_metrics(tmp_path):
    path = tmp_path / "circle__mu=0.1.json"
    summary = summarise([metrics()])
    write_baseline(path, "circle__mu=0.1", [0], summary)
    content = json.loads(path.read_text())
    assert content["name"] == "circle__mu=0.1"
    assert content["scenario"] == summary["scenario"]
