"""Controller and estimator plug-ins: found by name, validated at lint, faults kept in their run, recorded."""

import json
from importlib.metadata import EntryPoint
from pathlib import Path

import numpy as np
import pytest

import runner
from runner import plugins
from runner.cli import main
from runner.errors import ScenarioError
from runner.scenario import user_schema
from runner.scenario.load import load_scenario

#: A module of plug-ins, written where the tests import it from (`plugtest:Class` in scenarios).
PLUGINS = '''
import math

from pydantic import BaseModel, Field

from runner.core.control import tracking_error
from runner.core.plugins import Command


class SteerParams(BaseModel):
    gain: float = Field(2.0, gt=0, description="heading gain, 1/s")
    noise: float = Field(0.0, ge=0, description="std of a random turn rate, rad/s")
    fail_at: float | None = None
    nan_at: float | None = None


class Steer:
    """Feed-forward and heading feedback: a small controller to test the protocol with."""

    Params = SteerParams

    def __init__(self, params, context):
        self.p, self.rng, self.e2 = params, context.rng, 0.0

    def step(self, t, reference, pose, period):
        if self.p.fail_at is not None and t >= self.p.fail_at:
            return self.explode(t)
        if self.p.nan_at is not None and t >= self.p.nan_at:
            return Command(math.nan, 0.0)
        e1, self.e2, e3 = tracking_error(reference, pose)
        w = reference.w + 4.0 * reference.v * self.e2 + self.p.gain * e3 + self.p.noise * self.rng.normal()
        return Command(reference.v * math.cos(e3) + e1, w)

    def explode(self, t):
        raise ZeroDivisionError(f"steer gave up at t = {t:.1f}")

    def recorded(self):
        return {"e2_seen": self.e2}


class EchoParams(BaseModel):
    pass


class Echo:
    """An estimator that believes the truth and records how many readings it got."""

    Params = EchoParams

    def __init__(self, params, context):
        self.count = 0

    covariance = None

    def update(self, measurements):
        self.count = len(measurements.readings)
        return measurements.truth

    def recorded(self):
        return {"readings": self.count}


class NoParams:
    def step(self, t, reference, pose, period):
        return Command(0.0, 0.0)
'''


@pytest.fixture(autouse=True)
def plugtest(tmp_path, monkeypatch, fresh_plugins):
    """The module `plugtest` importable, and the plug-in caches cleared around each test."""
    (tmp_path / "plugtest.py").write_text(PLUGINS, encoding="utf-8")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(plugins, "entry_points", lambda group: [])  # whatever is installed here


def scenario(write_yaml, controller: str, estimator: str = "truth", duration: float = 4.0):
    return write_yaml(
        f"""
duration: {duration}
robot:
  initial_pose: {{x: 1.2, y: 0.0, theta: 1.5707963}}
  controller: {controller}
  estimator: {estimator}
path: {{type: circle, radius: 1.0, period: 20}}
"""
    )


def problems(path) -> list[str]:
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    return [p.replace(f"{path}:", "s.yaml:") for p in info.value.problems]


def test_module_class_plug_ins_run_and_what_they_record_is_in_the_trace(write_yaml):
    path = scenario(write_yaml, "{type: 'plugtest:Steer', gain: 3.0, Ts: 0.05}", "{type: 'plugtest:Echo'}")
    loaded = load_scenario(path)
    controller = loaded.robots[0].controller
    assert (controller.type, controller.Ts, controller.params.gain) == ("plugtest:Steer", 0.05, 3.0)
    result = runner.run(loaded)
    robot = result.trace.robots[0]
    assert result.trace.failure is None
    assert robot.columns[-2:] == ("controller.e2_seen", "estimator.readings")
    np.testing.assert_array_equal(robot["controller.e2_seen"], robot["e2"])  # eq 7, as the runner has it
    assert set(robot["estimator.readings"]) == {1.0}  # one encoder reading per tick
    assert result.metrics["robots"]["robot"]["g_final"] is None  # no gain g recorded
    error = np.hypot(robot["x_ref"] - robot["x"], robot["y_ref"] - robot["y"])
    assert error[-1] < 0.5 * error[0]  # it does steer onto the path


def test_a_plug_in_s_randomness_is_the_runs_seeded_generator(write_yaml):
    path = scenario(write_yaml, "{type: 'plugtest:Steer', noise: 0.5}")
    first, again = (runner.run(load_scenario(path)).trace.robots[0]["w_cmd"] for _ in range(2))
    np.testing.assert_array_equal(first, again)
    other = runner.run(load_scenario(path, ["seed=1"])).trace.robots[0]["w_cmd"]
    assert not np.array_equal(first, other)


def test_a_plug_in_that_raises_fails_its_run_naming_its_own_line_with_the_traceback_kept(
    write_yaml, tmp_path
):
    path = scenario(write_yaml, "{type: 'plugtest:Steer', fail_at: 1.0}")
    trace = runner.run(load_scenario(path)).trace
    line = next(i for i, text in enumerate(PLUGINS.splitlines(), 1) if "raise ZeroDivisionError" in text)
    assert trace.failure == (
        "controller 'plugtest:Steer' raised ZeroDivisionError: steer gave up at t = 1.0 "
        f"(plugtest.py:{line}) during step() at t = 1.00 s"
    )
    assert len(trace.robots[0]["t"]) == 10  # the ticks before it are kept
    out = tmp_path / "out"
    assert main([str(path), "--out", str(out), "--no-video", "--no-figures"]) == 1
    folder = out / path.stem
    assert "ZeroDivisionError" in (folder / "traceback.txt").read_text(encoding="utf-8")
    metrics = json.loads((folder / "metrics.json").read_text(encoding="utf-8"))
    assert metrics["failure"] == trace.failure


def test_a_non_finite_command_ends_the_run_as_a_divergence(write_yaml):
    trace = runner.run(load_scenario(scenario(write_yaml, "{type: 'plugtest:Steer', nan_at: 2.0}"))).trace
    assert (
        trace.failure
        == "robot 'robot': controller 'plugtest:Steer' commanded v = nan m/s, w = 0 rad/s at t = 2.00 s"
    )
    assert trace.detail is None and len(trace.robots[0]["t"]) == 20


def test_bad_parameters_of_a_plug_in_are_lint_errors_at_their_keys(write_yaml):
    path = scenario(write_yaml, "{type: 'plugtest:Steer', gain: -1, gian: 2, Ts: 0.013}")
    assert problems(path) == [
        "s.yaml:4:40: robot.controller.gain: must be > 0.0 (got -1)",
        "s.yaml:4:50: robot.controller.gian: unknown key; did you mean 'gain'?",
        "s.yaml:4:59: robot.controller.Ts: the control period must be a whole number of physics steps of "
        "1/240 s (got 0.013 s = 3.12 steps)",
    ]


def test_an_unknown_type_is_a_lint_error_with_a_did_you_mean(write_yaml):
    assert problems(scenario(write_yaml, "{type: adaptiv}")) == [
        "s.yaml:4:16: robot.controller.type: unknown controller type 'adaptiv'; did you mean 'adaptive'? "
        "(known: adaptive, kanayama, pure_pursuit; or module:Class)"
    ]
    assert problems(scenario(write_yaml, "{}", "{type: 'plugtest:Missing'}")) == [
        "s.yaml:5:15: robot.estimator.type: estimator 'plugtest:Missing' does not load: "
        "AttributeError: module 'plugtest' has no attribute 'Missing'"
    ]
    assert problems(scenario(write_yaml, "{type: 'plugtest:NoParams'}")) == [
        "s.yaml:4:16: robot.controller.type: controller 'plugtest:NoParams' is not a controller plug-in: "
        "it needs a Params pydantic model, a method recorded()"
    ]


def fake_entry_points(monkeypatch, **targets):
    """Installed distributions' `runner.controllers` entry points, name -> "module:Class"."""
    points = [EntryPoint(name, target, "runner.controllers") for name, target in targets.items()]
    monkeypatch.setattr(
        plugins, "entry_points", lambda group: points if group == "runner.controllers" else []
    )


def test_an_entry_point_is_a_name_listed_with_its_parameters_and_in_the_schema(
    monkeypatch, write_yaml, capsys
):
    fake_entry_points(monkeypatch, steer="plugtest:Steer")
    assert (
        load_scenario(scenario(write_yaml, "{type: steer, gain: 1.5}")).robots[0].controller.params.gain
        == 1.5
    )
    assert main(["plugins"]) == 0
    out = capsys.readouterr().out
    assert "  steer: an entry point, plugtest:Steer\n    gain = 2.0: heading gain, 1/s\n" in out
    assert "  adaptive (the default): built-in, runner.core.control:AdaptiveController\n" in out
    members = user_schema.user_schema()["$defs"]["ControllerChoice"]["anyOf"]
    steer = next(m for m in members if m["properties"]["type"]["const"] == "steer")
    assert steer["required"] == ["type"] and steer["properties"]["gain"]["exclusiveMinimum"] == 0
    assert {"Ts", "g_init", "mu"} <= set(members[0]["properties"])  # adaptive, its type optional
    assert problems(scenario(write_yaml, "{type: steer, gian: 2}")) == [
        "s.yaml:4:29: robot.controller.gian: unknown key; did you mean 'gain'?"
    ]


def test_an_entry_point_may_not_take_a_built_in_s_name(monkeypatch, write_yaml, capsys):
    fake_entry_points(monkeypatch, adaptive="plugtest:Steer")
    with pytest.raises(plugins.PluginError, match="controller 'adaptive' is registered twice: by built-in"):
        plugins.installed("controller")
    assert main(["plugins"]) == 2


def test_the_docs_your_own_controller_yaml_lints(monkeypatch, write_yaml):
    """Every scenario snippet of the docs' "Your own controller" loads (with the example plug-in)."""
    from docblocks import DOCS, blocks

    root = Path(__file__).resolve().parents[1]
    monkeypatch.syspath_prepend(str(root / "examples" / "custom_controller" / "src"))
    fake_entry_points(monkeypatch, proportional="proportional_controller:ProportionalController")
    page = blocks(DOCS / "how-to" / "own-controller.md")
    snippets = [b.text for b in page if b.lang == "yaml" and b.text.startswith("robot:\n  controller:")]
    assert len(snippets) == 2
    for snippet in snippets:
        text = snippet + "duration: 1\npath: {type: circle, radius: 1.0, period: 20}\n"
        assert load_scenario(write_yaml(text)).robots[0].controller.type in ("adaptive", "proportional")


def test_the_built_ins_are_plug_ins_found_like_any_other():
    """No special path: each built-in loads by its "module:Class" target and keeps its protocol."""
    from runner.core.control import AdaptiveController
    from runner.estimation.estimators import EkfFusion, IekfFusion, OdometryEstimator, TruthEstimator

    assert plugins.resolve("controller", "adaptive") is AdaptiveController
    assert plugins.resolve("controller", "runner.core.control:AdaptiveController") is AdaptiveController
    found = [plugins.resolve("estimator", name) for name in ("truth", "odometry", "ekf", "iekf")]
    assert found == [TruthEstimator, OdometryEstimator, EkfFusion, IekfFusion]
    assert {name: info.origin for name, info in plugins.installed("estimator").items()} == dict.fromkeys(
        ("truth", "odometry", "ekf", "iekf"), "built-in"
    )
