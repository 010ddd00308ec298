"""Each disturbance measurably acts on the trace, and not before its time."""

import re

import numpy as np
import pytest

import runner
from runner.scenario.schema import load_scenario
from runner.trace.record import COLUMN

BASE = """
name: d
duration: 6
robot:
  initial_pose: {x: 1.0, y: 0.0, theta: 1.5707963}
path: {type: circle, radius: 1.0, period: 20}
"""


def run(write_yaml, disturbances=""):
    text = BASE + (f"disturbances:\n{disturbances}" if disturbances else "")
    return runner.run(load_scenario(write_yaml(text, "d.yaml")))


def pose(result):
    robot = result.trace.robots[0]
    return robot["t"], np.column_stack([robot["x"], robot["y"], robot["theta"]])


@pytest.mark.parametrize(
    "disturbance, column, effect",
    [
        ("  - {type: push, at: 3.0, impulse: [0.0, 2.0, 0.0]}", "x", 0.002),
        # against the direction of travel at t = 3 s, and more than the motors can hold (12 N)
        ("  - {type: force, at: 3.0, duration: 1.0, force: [10.5, -7.6, 0.0]}", "x", 0.05),
        # cruising with velocity-controlled wheels, a payload only shows in the motor commands
        ("  - {type: payload, at: 3.0, mass: 5.0}", "wl_motor", 1e-3),
        ("  - {type: motor, at: 3.0, speed_scale: 0.2}", "x", 0.05),
        # cruising, the commands barely change: a lag or a delay only shifts them a little
        ("  - {type: actuator_lag, at: 3.0, time_constant: 0.5}", "wl_motor", 5e-4),
        ("  - {type: link, at: 3.0, latency: 0.3}", "wl_motor", 5e-4),
        ("  - {type: link, at: 3.0, drop_prob: 0.5}", "cmd_dropped", 0.5),
    ],
)
def test_acts_after_its_time_and_not_before(write_yaml, disturbance, column, effect):
    calm, hit = run(write_yaml), run(write_yaml, disturbance)
    t = calm.trace.robots[0]["t"]
    before, after = t < 3.0, t > 3.05
    a, b = calm.trace.robots[0][column], hit.trace.robots[0][column]
    np.testing.assert_array_equal(a[before], b[before])
    assert np.max(np.abs(a[after] - b[after])) > effect
    (start, *_) = hit.trace.events
    assert start["t"] == 3.0 and start["phase"] == "start"


def test_a_payload_slows_the_torque_limited_start(write_yaml):
    """From rest 0.4 m off the path, a robot three times as heavy takes longer to converge."""
    start = "initial_pose: {x: 1.0, y: 0.0, theta: 1.5707963}"
    off = "initial_pose: {x: 1.4, y: 0.0, theta: 0.0}"
    light = runner.run(load_scenario(write_yaml(BASE.replace(start, off), "light.yaml")))
    heavy_text = BASE.replace(start, off) + "disturbances:\n  - {type: payload, mass: 7.0}\n"
    heavy = runner.run(load_scenario(write_yaml(heavy_text, "heavy.yaml")))
    assert (
        heavy.metrics["robots"]["robot"]["settling_time"] > light.metrics["robots"]["robot"]["settling_time"]
    )


def test_zone_trigger_fires_on_entering(write_yaml):
    # The circle passes (0, 1) at t = 5 s; the zone around it fires when the robot gets there.
    hit = run(write_yaml, "  - {type: payload, mass: 2.0, zone: {center: [0.0, 1.0], radius: 0.1}}")
    (event,) = hit.trace.events
    assert event["t"] == pytest.approx(5.0, abs=0.35)
    assert np.hypot(event["x"], event["y"] - 1.0) <= 0.1


def test_friction_patch_makes_wheels_slip_only_inside(write_yaml):
    patch = """  - type: friction_patch
    zone: {center: [0.0, 1.0], size: [0.6, 0.6]}
    longitudinal_friction: 0.005
    lateral_friction: 0.002
"""
    calm, icy = run(write_yaml), run(write_yaml, patch)
    enter, *_ = icy.trace.events
    assert enter["kind"] == "friction_patch" and 3.5 < enter["t"] < 5.0
    t = calm.trace.robots[0]["t"]
    before = t < enter["t"]
    np.testing.assert_array_equal(pose(calm)[1][before], pose(icy)[1][before])
    assert icy.metrics["robots"]["robot"]["disturbances"][0]["peak_position_error"] > 0.05
    assert calm.metrics["robots"]["robot"]["max_position_error"] < 0.02


def test_a_window_ends_and_is_undone(write_yaml):
    hit = run(write_yaml, "  - {type: link, at: 1.0, duration: 1.0, drop_prob: 1.0}")
    dropped = hit.trace.robots[0]["cmd_dropped"]
    t = hit.trace.robots[0]["t"]
    assert np.all(dropped[(t >= 1.0) & (t < 2.0)] == 1) and np.all(dropped[t >= 2.05] == 0)
    assert [e["phase"] for e in hit.trace.events] == ["start", "end"]


def test_recovery_metrics(write_yaml):
    hit = run(write_yaml, "  - {type: push, at: 2.0, impulse: [0.0, 3.0, 0.0]}")
    (d,) = hit.metrics["robots"]["robot"]["disturbances"]
    assert d["kind"] == "push" and d["t"] == 2.0
    assert d["peak_position_error"] > 0.05
    assert 0.0 < d["recovery_time"] < 4.0


def test_a_payload_that_blows_the_solver_up_is_a_divergence_not_a_run_of_garbage(write_yaml):
    """1e308 kg (found by the slow fuzz): PyBullet's wheel angles go NaN while the base pose stays
    finite; the encoders cast NaN to counts. The run now ends there, failed, with the reason."""
    path = write_yaml("""
name: heavy
duration: 3
disturbances:
  - {type: payload, mass: 1.0e+308, at: 1.0}
path: {type: circle, radius: 1.0, period: 20}
""")
    trace = runner.run(load_scenario(path)).trace
    assert re.fullmatch(r"robot 'robot': non-finite wheel angles at t = 1\.\d\d s", trace.failure)
    assert np.all(np.isfinite(trace.robots[0].data[:, [COLUMN["enc_l"], COLUMN["phi_l"]]]))
