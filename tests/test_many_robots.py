"""Fifty robots in one world (tests/scenarios/grid50.yaml): all run to the end, none collides or diverges."""

import math
from pathlib import Path

import numpy as np
import pytest

import runner

GRID = Path(__file__).resolve().parent / "scenarios" / "grid50.yaml"


@pytest.fixture(scope="module")
def result():
    return runner.run(GRID)


def test_the_file_is_the_grid_its_comment_describes(result):
    robots = result.scenario.robots
    assert len(robots) == 50
    for i, robot in enumerate(robots):
        centre = (3.0 * (i % 10) - 13.5, 3.0 * (i // 10) - 6.0)
        assert robot.path.origin == centre and robot.path.radius == 1.0
        assert robot.path.start_angle == pytest.approx(2 * math.pi * i / 50, abs=1e-4)
        start = (robot.initial_pose.x - centre[0], robot.initial_pose.y - centre[1])
        assert math.hypot(*start) == pytest.approx(1.2, abs=1e-3)


def test_fifty_robots_run_to_the_end_apart_and_converging(result):
    assert result.trace.failure is None
    assert result.metrics["min_robot_distance"] > 1.0  # the chassis is 0.35 m across: nobody came close
    ticks = round(result.scenario.duration / 0.1)
    for i, robot in enumerate(result.trace.robots):
        assert len(robot["t"]) == ticks
        assert np.all(np.isfinite(robot.data[:, :12]))
        centre = (3.0 * (i % 10) - 13.5, 3.0 * (i // 10) - 6.0)
        assert np.max(np.hypot(robot["x"] - centre[0], robot["y"] - centre[1])) < 1.4  # stays in its cell
        assert np.max(np.abs(robot["qx"])) < 0.05 and np.max(np.abs(robot["qy"])) < 0.05  # upright
        metrics = result.metrics["robots"][robot.name]
        assert metrics["max_position_error"] < 0.25
        assert metrics["final_position_error"] < 0.05  # from 0.2 m: each one converges
