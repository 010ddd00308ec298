"""`runner calibrate`: UMBmark's formulas and the least-squares geometry on synthetic odometry errors
(pure numpy), the PyBullet squares of the bundled robot and of a cylinder-wheel variant, and lint's
warning about cylinder wheels."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from runner.assets import BUNDLED_URDF
from runner.cli import main
from runner.core import calibration
from runner.scenario.urdf_check import robot_model

CYLINDER_URDF = Path(__file__).parent / "data" / "diffbot_cylinder_wheels.urdf"
RADIUS, TRACK = 0.05, 0.28
JOINTS = ("left_wheel_joint", "right_wheel_joint")


# --- a robot with known errors, driven by its nominal odometry, simulated exactly ---------------------


def kinematic_square(radii, track, side, clockwise, steps=100):
    """Wheel angles (N, 2) and true poses (N, 3) of a robot with wheel `radii` and `track` (m) that
    drives a square of `side` by its nominal odometry (RADIUS, TRACK), as UMBmark's robot does: each
    wheel turns by what the nominal geometry needs, the true pose follows the true geometry exactly
    (constant wheel rates within a segment: each step is an exact arc)."""
    turn = -1.0 if clockwise else 1.0
    leg = np.array([side / RADIUS] * 2)
    corner = np.array([-turn, turn]) * 0.25 * math.pi * TRACK / RADIUS
    angles, poses = [np.zeros(2)], [np.zeros(3)]
    for segment in [leg, corner] * 4:
        for _ in range(steps):
            rim = np.asarray(radii) * segment / steps
            ds, dtheta = rim.mean(), (rim[1] - rim[0]) / track
            x, y, theta = poses[-1]
            chord = ds if dtheta == 0.0 else 2.0 * ds / dtheta * math.sin(0.5 * dtheta)
            middle = theta + 0.5 * dtheta
            poses.append(
                np.array([x + chord * math.cos(middle), y + chord * math.sin(middle), theta + dtheta])
            )
            angles.append(angles[-1] + segment / steps)
    return np.array(angles), np.array(poses)


def return_error(radii, track, side, clockwise):
    """Eq 1: true end - odometry's end, m."""
    angles, poses = kinematic_square(radii, track, side, clockwise)
    return poses[-1, :2] - calibration.odometry(angles, RADIUS, TRACK)[-1, :2]


def with_errors(e_d, e_b):
    """Radii (left, right) with D_R / D_L = e_d about the nominal mean, and the track b_nominal e_b."""
    left = 2.0 * RADIUS / (1.0 + e_d)
    return (left, left * e_d), TRACK * e_b


def test_umbmark_centres_of_gravity_give_the_hand_derived_angles_and_factors():
    # alpha = 0.01, beta = 0.02 rad on a 4 m square: x_cw = y_cw = -2 L (alpha + beta) = -0.24,
    # x_ccw = -y_ccw = 2 L (beta - alpha) = 0.08; by hand R = 2 / sin(0.01) = 200.0033 m,
    # E_d = (R + 0.14) / (R - 0.14) = 1.0014010, E_b = 90 / (90 - 0.5730 deg) = 1.0064070.
    cw, ccw = np.array([[-0.24, -0.24]]), np.array([[0.08, -0.08]])
    u = calibration.umbmark(cw, ccw, 4.0, RADIUS, TRACK)
    assert u.alpha == pytest.approx(0.01, rel=1e-12) and u.beta == pytest.approx(0.02, rel=1e-12)
    assert u.e_d == pytest.approx(1.0014010, abs=1e-7) and u.e_b == pytest.approx(1.0064070, abs=1e-7)
    assert (u.c_left, u.c_right) == pytest.approx((0.9993000, 1.0007000), abs=1e-7)
    assert u.radii == pytest.approx((RADIUS * 0.9993000, RADIUS * 1.0007000), abs=1e-8)
    assert u.track == pytest.approx(TRACK * 1.0064070, abs=1e-8)
    assert u.e_max_syst == pytest.approx(math.hypot(0.24, 0.24))


def test_umbmark_gives_back_the_diameter_ratio_and_track_error_of_a_simulated_robot():
    """To the order of the paper's formulas: E_b's miss is of order alpha (1 % of the 1 % error, 4
    times less at a quarter of it); E_d's stays near 0.1 % of its error, the spot turns' sideways shift
    of a robot with unequal wheels (first order in E_d - 1, but a turn's rim travel over the legs')."""
    misses = []
    for e_d, e_b in ((1.002, 1.01), (1.0005, 1.0025)):
        radii, track = with_errors(e_d, e_b)
        cw = np.array([return_error(radii, track, 4.0, True)])
        ccw = np.array([return_error(radii, track, 4.0, False)])
        u = calibration.umbmark(cw, ccw, 4.0, RADIUS, TRACK)
        assert u.beta > 0.0  # the right wheel is the larger: the legs curve left
        misses.append(((u.e_d - 1.0) / (e_d - 1.0) - 1.0, (u.e_b - 1.0) / (e_b - 1.0) - 1.0))
    (d_big, b_big), (d_small, b_small) = np.abs(misses)
    assert b_big < 0.03 and b_small < b_big / 3.0
    assert d_big < 0.003 and d_small < 0.002


def test_umbmark_sees_a_scale_common_to_both_wheels_only_as_a_track_error():
    radii, track = (RADIUS * 1.01, RADIUS * 1.01), TRACK
    cw, ccw = ([return_error(radii, track, 4.0, cw)] for cw in (True, False))
    u = calibration.umbmark(np.array(cw), np.array(ccw), 4.0, RADIUS, TRACK)
    assert u.e_d == pytest.approx(1.0, abs=1e-6)
    assert u.e_b == pytest.approx(1.0 / 1.01, rel=2e-3)  # the corners turn 1 % too far


def segments_of(angles, poses, steps=100):
    bounds = range(0, len(poses), steps)
    cut = list(zip(bounds, bounds[1:], strict=False))
    motion = np.array([calibration.segment_motion(poses[a : b + 1]) for a, b in cut])
    d_phi = np.array([angles[b] - angles[a] for a, b in cut])
    return d_phi, motion[:, 0], motion[:, 1], np.arange(len(cut)) % 2 == 0


def test_least_squares_gives_back_both_radii_and_the_track_including_a_common_scale():
    radii, track = (0.0507, 0.0503), 0.2870
    runs = [segments_of(*kinematic_square(radii, track, 2.0, cw)) for cw in (True, False)]
    d_phi, distance, heading, straight = (np.concatenate(parts) for parts in zip(*runs, strict=True))
    fit = calibration.least_squares(d_phi, distance, heading, straight)
    assert fit.radii == pytest.approx(radii, rel=1e-7)
    assert fit.track == pytest.approx(track, rel=1e-7)
    assert fit.distance_rms < 1e-9 and fit.heading_rms < 1e-9


def test_odometry_and_segment_motion_on_hand_drawn_moves():
    # 10 rad on both wheels of r = 0.05 m: 0.5 m ahead; then the right wheel alone 0.28 pi / 0.05 rad
    # (a rim arc of 0.28 pi m): half a turn about the left wheel, ending 0.28 m to the left, facing back.
    ramp = np.linspace(0.0, 1.0, 1001)[:, None]
    angles = np.vstack([ramp * [10.0, 10.0], [10.0, 10.0] + ramp[1:] * [0.0, 0.28 * math.pi / 0.05]])
    poses = calibration.odometry(angles, RADIUS, TRACK)
    assert poses[1000] == pytest.approx([0.5, 0.0, 0.0], abs=1e-12)
    assert poses[-1] == pytest.approx([0.5, 0.28, math.pi], abs=1e-6)  # midpoint steps: chords, 4e-7 short
    distance, heading = calibration.segment_motion(poses[1000:])
    assert distance == pytest.approx(0.5 * 0.28 * math.pi, rel=1e-6) and heading == pytest.approx(math.pi)
    sideways = np.column_stack((np.zeros(11), np.linspace(0.0, 1.0, 11), np.zeros(11)))
    assert calibration.segment_motion(sideways) == (0.0, 0.0)  # slip is no forward distance


# --- PyBullet ------------------------------------------------------------------------------------------


def test_bundled_robot_with_sphere_wheels_calibrates_to_its_urdf():
    from runner.sim.calibrate import calibrate

    result = calibrate(robot_model(str(BUNDLED_URDF), JOINTS), side=0.5, runs=1)
    for radii, track in (
        (result.umbmark.radii, result.umbmark.track),
        (result.effective.radii, result.effective.track),
    ):
        assert radii == pytest.approx((RADIUS, RADIUS), rel=2e-4)
        assert track == pytest.approx(TRACK, rel=2e-4)


def test_cylinder_wheels_roll_long_in_turns_and_exactly_on_the_legs():
    from runner.sim.calibrate import calibrate, turn_radius

    result = calibrate(robot_model(str(CYLINDER_URDF), JOINTS), side=0.5, runs=1)
    assert result.effective.radii == pytest.approx((RADIUS, RADIUS), rel=2e-4)
    assert turn_radius(result) > RADIUS * 1.002
    assert result.effective.track < TRACK / 1.002


def test_cli_prints_the_table_and_writes_the_same_json_every_time(tmp_path, capsys):
    outputs = [tmp_path / "a.json", tmp_path / "b.json"]
    for out in outputs:
        assert main(["calibrate", str(BUNDLED_URDF), "--side", "0.3", "--runs", "1", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "UMBmark" in text and "least squares" in text and "E_b = 90 deg / (90 deg - alpha)" in text
    assert outputs[0].read_bytes() == outputs[1].read_bytes()
    figures = json.loads(outputs[0].read_text())
    assert figures["least_squares"]["radii_m"] == pytest.approx([RADIUS, RADIUS], rel=1e-3)
    assert [run["direction"] for run in figures["runs"]] == ["cw", "ccw"]


def test_a_scenario_s_robot_calibrates_as_its_run_loads_it_and_a_bare_urdf_takes_motor_limits(
    tmp_path, write_yaml, capsys
):
    """A URDF without <limit> (as many ROS packages ship) drives with the limits a scenario's
    `motors:` or the command line give; a scenario of several robots needs --robot."""
    bare = tmp_path / "bare.urdf"
    bare.write_text(
        BUNDLED_URDF.read_text(encoding="utf-8").replace('<limit effort="0.3" velocity="20.0"/>', "")
    )
    assert "<limit effort=" not in bare.read_text()
    common = ["--side", "0.3", "--runs", "1", "--json"]
    assert main(["calibrate", str(bare), *common, str(tmp_path / "x.json")]) == 2
    assert "have no <limit velocity=...> above 0" in capsys.readouterr().err
    assert main(["calibrate", str(bare), "--max-wheel-speed", "20", "--max-wheel-torque", "0.3",
                 *common, str(tmp_path / "urdf.json")]) == 0  # fmt: skip
    robot = f"urdf: {bare}, motors: {{max_speed: 20, max_torque: 0.3}}"
    path = "path: {type: circle, radius: 1.0, period: 20}"
    one = write_yaml(f"duration: 2\nrobot: {{{robot}}}\n{path}\n", "one.yaml")
    assert main(["calibrate", str(one), *common, str(tmp_path / "scenario.json")]) == 0
    assert (tmp_path / "urdf.json").read_bytes() == (tmp_path / "scenario.json").read_bytes()
    two = write_yaml(
        f"duration: 2\nrobots:\n- {{name: a, {robot}, {path}}}\n- {{name: b, {path}}}\n", "two.yaml"
    )
    capsys.readouterr()
    assert main(["calibrate", str(two), *common, str(tmp_path / "two.json")]) == 2
    assert capsys.readouterr().err == f"{two}: several robots: choose one with --robot (robots: a, b)\n"
    assert main(["calibrate", str(two), "--robot", "c", *common, str(tmp_path / "two.json")]) == 2
    assert capsys.readouterr().err == f"{two}: no robot named 'c' (robots: a, b)\n"
    assert main(["calibrate", str(two), "--robot", "a", *common, str(tmp_path / "two.json")]) == 0
    assert (tmp_path / "two.json").read_bytes() == (tmp_path / "scenario.json").read_bytes()


def test_cli_refuses_bad_input_in_one_line(tmp_path, capsys):
    bad, robot = tmp_path / "x.urdf", str(BUNDLED_URDF)
    bad.write_text("robot: no\n")
    cases = [
        (["nope.urdf"], "nope.urdf: no such file 'nope.urdf'"),
        ([str(bad)], f"{bad}: not a URDF: XML syntax error at line 1, column 1"),
        ([robot, "--left-wheel-joint", "wheel_l"], f"{robot}: the URDF has no joint named 'wheel_l'"),
        ([robot, "--right-wheel-joint", "rear_caster_joint"],
         f"{robot}: joint 'rear_caster_joint' is 'fixed'; a wheel joint is continuous or revolute"),
    ]  # fmt: skip
    for args, line in cases:
        assert main(["calibrate", *args, "--json", str(tmp_path / "out.json")]) == 2
        assert capsys.readouterr().err == line + "\n"
    assert not (tmp_path / "out.json").exists()


# --- lint ----------------------------------------------------------------------------------------------


def test_lint_warns_about_cylinder_wheels_and_points_to_calibrate(write_yaml, capsys):
    body = "duration: 2\npath: {type: circle, radius: 1.0, period: 20}\n"
    cylinders = write_yaml(f"robot: {{urdf: {CYLINDER_URDF}}}\n" + body)
    assert main(["lint", str(cylinders)]) == 0
    assert capsys.readouterr().err == (
        f"{cylinders}:1:9: robot.urdf: warning: wheel joint(s) 'left_wheel_joint', 'right_wheel_joint' "
        f"collide as cylinders, which PyBullet rolls long in turns: `runner calibrate {CYLINDER_URDF}` "
        "measures the effective radii and track\n"
    )
    assert main(["lint", "--strict", str(cylinders)]) == 2
    assert capsys.readouterr().err.count("warning:") == 1
    spheres = write_yaml(body, "spheres.yaml")
    assert main(["lint", "--strict", str(spheres)]) == 0
    assert "warning" not in capsys.readouterr().err


def test_a_robot_that_cannot_drive_its_square_is_refused_not_waited_for(tmp_path, capsys):
    weak = tmp_path / "weak.urdf"
    text = BUNDLED_URDF.read_text(encoding="utf-8")
    assert text.count('effort="0.3"') == 2
    weak.write_text(text.replace('effort="0.3"', 'effort="0.0001"'), encoding="utf-8")
    assert main(["calibrate", str(weak), "--side", "0.1", "--runs", "1"]) == 2
    assert capsys.readouterr().err == (
        f"{weak}: leg 1 of the cw square did not end in 9.33333 s: do the wheels reach the ground, "
        "and can their motors turn them?\n"
    )
