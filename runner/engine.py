"""The two-rate loop: physics every 1/physics_hz, control every Ts per robot, zero-order hold between.

`run(scenario)` builds a World, puts the robots in it, and returns the Trace of every tick.
"""

from __future__ import annotations

import math

import numpy as np

from runner.control import AdaptiveController, Pose
from runner.drive import wheel_speeds
from runner.errors import SimulationError
from runner.estimation import Measurements, TruthEstimator
from runner.scenario import RobotSpec, Scenario
from runner.trace import COLUMNS, RobotTrace, Trace
from runner.world import SimRobot, World, yaw_of


class Agent:
    """One robot in the loop: sensing, estimation, control and its own record."""

    def __init__(self, spec: RobotSpec, body: SimRobot, steps_per_tick: int, ticks: int):
        self.spec = spec
        self.body = body
        self.steps_per_tick = steps_per_tick
        self.controller = AdaptiveController(spec.controller)
        self.estimator = TruthEstimator()
        self.record = np.full((ticks, len(COLUMNS)), np.nan)
        self.tick_count = 0

    def tick(self, t: float) -> None:
        """Read the world, estimate, control, command the wheels (held until the next tick), record."""
        (x, y, z), quat = self.body.base_state()
        truth = Pose(x, y, yaw_of(quat))
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(truth.theta)):
            raise SimulationError(f"robot {self.spec.name!r}: non-finite pose at t = {t:.3f} s")
        believed = self.estimator.update(Measurements(t, truth))
        ref = self.spec.path.reference(t)
        out = self.controller.step(ref, believed)
        left, right = wheel_speeds(out.v, out.w, self.body.geometry)
        self.body.set_wheel_speeds(left, right)
        self.record[self.tick_count] = (
            t, ref.x, ref.y, ref.theta, ref.v, ref.w,
            x, y, truth.theta,
            believed.x, believed.y, believed.theta,
            out.e1, out.e2, out.e3, out.J, out.g, out.dJdt, out.g_bound,
            out.v, out.w, left, right,
            z, *quat,
        )  # fmt: skip
        self.tick_count += 1


def run(scenario: Scenario) -> Trace:
    """Simulate `scenario` and return its Trace. Deterministic: same scenario, same Trace, bit for bit."""
    physics_steps = round(scenario.duration * scenario.physics_hz)
    with World(scenario.physics_hz) as world:
        agents = []
        for spec in scenario.robots:
            start = spec.initial_pose
            body = world.add_robot(
                spec.urdf, Pose(start.x, start.y, start.theta), spec.left_wheel_joint, spec.right_wheel_joint
            )
            steps = scenario.steps_per_tick(spec)
            agents.append(Agent(spec, body, steps, math.ceil(physics_steps / steps)))
        for step in range(physics_steps):
            t = step / scenario.physics_hz
            for agent in agents:
                if step % agent.steps_per_tick == 0:
                    agent.tick(t)
            world.step()
    return Trace(
        scenario.model_dump(mode="json"),
        tuple(RobotTrace(a.spec.name, a.record) for a in agents),
    )
