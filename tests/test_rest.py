"""Where a robot's weight rests (runner.sim.rest): measured in PyBullet, warned about when the driven
wheels carry too little of it to grip."""

import re

import pytest

from runner.assets import BUNDLED_URDF
from runner.cli import main
from runner.scenario.urdf_check import robot_model
from runner.sim.rest import LOW_WHEEL_SHARE, rest

JOINTS = ("left_wheel_joint", "right_wheel_joint")


def lowered_casters(tmp_path, drop: float):
    """The bundled robot with both caster spheres `drop` m lower (the front skid rides 3 mm up)."""
    text = BUNDLED_URDF.read_text(encoding="utf-8")

    def lower(match: re.Match) -> str:
        x, y, z = map(float, match.group(2).split())
        return f'{match.group(1)}{x:g} {y:g} {z - drop:g}"'

    text, n = re.subn(r'(<joint name="(?:front|rear)_caster_joint".*?<origin xyz=")([^"]*)"', lower, text,
                      flags=re.DOTALL)  # fmt: skip
    assert n == 2
    path = tmp_path / "low_casters.urdf"
    path.write_text(text, encoding="utf-8")
    return path


def test_the_bundled_robot_rests_four_fifths_on_its_wheels_and_one_fifth_on_its_rear_caster():
    found = rest(robot_model(str(BUNDLED_URDF), JOINTS))
    assert found.shares["left_wheel"] == pytest.approx(found.shares["right_wheel"], rel=1e-3)
    assert found.wheels == pytest.approx(0.8, abs=0.02)  # the URDF's comment: "about a fifth"
    assert found.shares["rear_caster"] == pytest.approx(0.2, abs=0.02)
    assert "front_caster" not in found.shares  # 3 mm up: an anti-tip skid
    assert sum(found.shares.values()) == pytest.approx(1.0)
    assert found.warning() is None


def test_casters_that_reach_below_the_wheels_carry_the_weight_and_are_named(tmp_path):
    found = rest(robot_model(str(lowered_casters(tmp_path, 0.008)), JOINTS))
    assert found.wheels < LOW_WHEEL_SHARE
    warning = found.warning()
    assert warning is not None and "'rear_caster'" in warning and "'front_caster'" in warning
    assert warning.startswith(f"at rest the driven wheels carry {found.wheels:.0%} of the weight")


def test_the_measure_is_the_same_every_time(tmp_path):
    model = robot_model(str(lowered_casters(tmp_path, 0.003)), JOINTS)
    assert rest.__wrapped__(model) == rest.__wrapped__(model)  # measured twice, not cached


def test_lint_warns_at_the_robot_s_urdf_key_and_strict_lint_refuses_it(tmp_path, write_yaml, capsys):
    low = lowered_casters(tmp_path, 0.008)
    path = "path: {type: circle, radius: 1.0, period: 20}\n"
    scenario = write_yaml(f"duration: 2\nrobot: {{urdf: {low}}}\n" + path)
    assert main(["lint", str(scenario)]) == 0
    err = capsys.readouterr().err
    assert err.startswith(f"{scenario}:2:9: robot.urdf: warning: at rest the driven wheels carry ")
    assert err.count("\n") == 1 and "'rear_caster'" in err
    assert main(["lint", "--strict", str(scenario)]) == 2
    bundled = write_yaml("duration: 2\n" + path, "bundled.yaml")
    assert main(["lint", "--strict", str(bundled)]) == 0


def test_a_run_says_it_too_on_stderr_and_in_run_json(tmp_path, write_yaml, capsys):
    """`runner check` in CI may never lint: the run itself says why such a robot does not drive."""
    import json

    low = lowered_casters(tmp_path, 0.008)
    path = "path: {type: circle, radius: 1.0, period: 20}\n"
    scenario = write_yaml(f"name: low\nduration: 1\nrobot: {{urdf: {low}}}\n" + path)
    out = tmp_path / "out"
    assert main([str(scenario), "--jobs", "1", "--no-video", "--no-figures", "--out", str(out)]) == 0
    err = [line for line in capsys.readouterr().err.splitlines() if "weight" in line]
    assert len(err) == 1 and err[0].startswith("low: robot: at rest the driven wheels carry ")
    record = json.loads((out / "low" / "run.json").read_text())["robots"]["robot"]
    assert record["stance"] == err[0].removeprefix("low: robot: ")
    bundled = write_yaml("name: fine\nduration: 1\n" + path, "bundled.yaml")
    assert main([str(bundled), "--jobs", "1", "--no-video", "--no-figures", "--out", str(out)]) == 0
    assert "weight" not in capsys.readouterr().err
    assert "stance" not in json.loads((out / "fine" / "run.json").read_text())["robots"]["robot"]


def test_a_robot_that_touches_nothing_is_said_to_instead_of_listing_no_links():
    from runner.sim.rest import Rest

    assert Rest({}, 0.0).warning() == (
        "at rest no link touches the ground: it fell through the floor or floats above it"
    )
