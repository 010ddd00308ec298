"""Scenario validation: exact one-line messages with file, line, column and key path; exit code 2."""

import json

import pytest

from runner.cli import main
from runner.errors import ScenarioError
from runner.scenario.load import load_scenario

VALID = """
name: ok
duration: 2
robot:
  initial_pose: {x: 0.5, y: 0.0, theta: 1.0}
path:
  type: circle
  radius: 1.0
  period: 20
controller:
  mu: 0.3
"""


def problems(path):
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    return info.value.problems


def test_short_form_becomes_one_robot_with_defaults(write_yaml):
    scenario = load_scenario(write_yaml(VALID))
    (robot,) = scenario.robots
    assert robot.name == "robot" and robot.path.radius == 1.0 and robot.controller.params.mu == 0.3
    assert robot.controller.params.g_init == 30.0 and robot.controller.Ts == 0.1
    assert robot.urdf.endswith("diffbot.urdf")
    assert scenario.steps_per_tick(robot) == 24


def test_name_defaults_to_the_file_stem(write_yaml):
    assert load_scenario(write_yaml(VALID.replace("name: ok\n", ""), "my_run.yaml")).name == "my_run"


@pytest.mark.parametrize(
    "change, message",
    [
        (("radius: 1.0", "radius: -1"), "s.yaml:7:3: path.radius: must be > 0.0 (got -1)"),
        (("radius: 1.0", "raduis: 1.0"), "s.yaml:7:3: path.raduis: unknown key; did you mean 'radius'?"),
        (
            ("mu: 0.3", "mu: fast"),
            "s.yaml:10:3: controller.mu: must be a number, not a string (got 'fast')",
        ),
        (
            ("type: circle", "type: spiral"),
            "s.yaml:5:1: path: unknown type 'spiral'; expected one of "
            "'circle', 'sinusoid', 'line', 'figure_eight', 'waypoints'",
        ),
        (("duration: 2", "duration: 0"), "s.yaml:2:1: duration: must be > 0.0 (got 0)"),
        (("duration: 2\n", ""), "s.yaml:1:1: duration: required key is missing"),
        (
            ("mu: 0.3", "Ts: 0.11"),
            "s.yaml:10:3: controller.Ts: the control period must be a whole number of physics steps of "
            "1/240 s (got 0.11 s = 26.4 steps)",
        ),
        (
            ("  initial_pose", "  colour: red\n  initial_pose"),
            "s.yaml:4:3: robot.colour: unknown key; did you mean 'color'?",
        ),
        (
            ("  initial_pose", "  wibble: 1\n  initial_pose"),
            "s.yaml:4:3: robot.wibble: unknown key (allowed: color, criteria, estimator, initial_pose, "
            "left_wheel_joint, motors, name, packages, right_wheel_joint, sensors, speed_profile, urdf, "
            "xacro_args)",
        ),
        (("period: 20", "period: 20\n  speed: 1"), "s.yaml:5:1: path: give speed or period, not both"),
        (("mu: 0.3", "mu: 0.3\n  mu: 0.4"), "s.yaml:11:3: controller.mu: duplicate key"),
    ],
)
def test_invalid_files_are_refused_with_exact_messages(write_yaml, change, message):
    path = write_yaml(VALID.replace(*change))
    assert problems(path) == [f"{path.parent}/{message}"]


def test_yaml_syntax_errors_point_at_the_problem(write_yaml):
    path = write_yaml(VALID.replace("radius: 1.0", "radius: [1.0"))
    (line,) = problems(path)
    assert line.startswith(f"{path}:8:") and "invalid YAML" in line


def test_every_problem_is_reported_in_file_order(write_yaml):
    text = VALID.replace("radius: 1.0", "radius: 0").replace("mu: 0.3", "mu: -1\n  zeta: 2")
    found = problems(write_yaml(text))
    assert [p.split(": ")[1] for p in found] == ["path.radius", "controller.mu", "controller.zeta"]


def test_missing_urdf_is_reported_at_its_key(write_yaml):
    (line,) = problems(write_yaml(VALID.replace("  initial_pose", "  urdf: nowhere.urdf\n  initial_pose")))
    assert ":4:3: robot.urdf: no such file" in line


def test_cli_prints_one_line_exits_2_and_writes_nothing(write_yaml, tmp_path, capsys):
    path = write_yaml(VALID.replace("radius: 1.0", "radius: -1"))
    out = tmp_path / "out"
    assert main([str(path), "--out", str(out), "--no-video"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "path.radius: must be > 0.0" in err[0]
    assert not out.exists()


def test_every_error_of_a_multi_robot_file_at_once_with_its_column(write_yaml):
    text = """
duration: 5
robots:
  - name: a
    path: {type: line}
  - name: b
    path: {type: line}
    sensors:
      encoders: {ticks_per_rev: -5, scale_eror: [0, 0]}
      gyro: {rate: 7}
    estimator: odometri
"""
    path = write_yaml(text)
    assert problems(path) == [
        f"{path}:8:18: robots[1].sensors.encoders.ticks_per_rev: must be > 0 (got -5)",
        f"{path}:8:37: robots[1].sensors.encoders.scale_eror: unknown key; did you mean 'scale_error'?",
        f"{path}:9:14: robots[1].sensors.gyro.rate: the sample period must be a whole number of physics "
        "steps of 1/240 s (got 0.142857 s = 34.2857 steps)",
        f"{path}:10:5: robots[1].estimator: unknown estimator type 'odometri'; did you mean 'odometry'? "
        "(known: truth, odometry, ekf, iekf; or module:Class)",
    ]


def test_sensor_rates_must_divide_the_physics_rate(write_yaml):
    path = write_yaml(VALID.replace("  initial_pose", "  sensors: {gyro: {rate: 7}}\n  initial_pose"))
    assert problems(path) == [
        f"{path}:4:20: robot.sensors.gyro.rate: the sample period must be a whole number of physics steps "
        "of 1/240 s (got 0.142857 s = 34.2857 steps)"
    ]


def test_lint_and_schema_commands(write_yaml, capsys):
    good, bad = write_yaml(VALID, "good.yaml"), write_yaml(VALID.replace("mu: 0.3", "mu: x"), "bad.yaml")
    assert main(["lint", str(good)]) == 0
    assert capsys.readouterr().out.strip() == f"{good}: ok"
    assert main(["lint", str(good), str(bad)]) == 2
    assert "controller.mu" in capsys.readouterr().err
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert {"robots", "disturbances", "duration"} <= set(schema["properties"])
