"""Where a robot's weight rests: the share of the ground's normal force each link carries, measured in
PyBullet with the robot standing still.

A robot description can load, pass every check and still not drive: fixed caster spheres that reach
as low as the wheels (linorobot2's `2wd` as it ships) take the weight off the wheels, which then spin
in place. What the solver does with four or more contacts is its own business, so the shares are
measured, not derived from the geometry: the robot settles in a world of its own, its motors hold the
wheels, and the contact forces are summed per link. A share of the weight too small for the wheels
to grip is a warning at lint (at the robot's `urdf` key) and in every run (run.json's
`robots.<name>.stance`, and a line on stderr).
"""

from __future__ import annotations

import functools
from collections import defaultdict
from dataclasses import dataclass

import pybullet

from runner.core.geometry import Pose
from runner.errors import RunnerError
from runner.scenario.urdf_check import RobotModel, RobotProblem, spec_model
from runner.sim.world import World

#: How long the robot settles before the forces are read (s), and over how long they are averaged.
_SETTLE = 0.5
_AVERAGE = 0.25
_PHYSICS_HZ = 240
#: Below this share of the weight on the driven wheels, they cannot be relied on to grip.
LOW_WHEEL_SHARE = 0.5


@dataclass(frozen=True)
class Rest:
    """The robot at rest: the share of the ground's normal force on each link touching it (by link
    name, the base's included), and that of the two driven wheels together."""

    shares: dict[str, float]
    wheels: float

    def warning(self) -> str | None:
        """One line if the wheels carry too little of the weight to drive, else None."""
        if self.wheels >= LOW_WHEEL_SHARE:
            return None
        if not self.shares:
            return "at rest no link touches the ground: it fell through the floor or floats above it"
        others = sorted((s, n) for n, s in self.shares.items() if s >= 0.005)[::-1]  # shown as >= 1 %
        carried = ", ".join(f"{name!r} {share:.0%}" for share, name in others[:4])
        return (
            f"at rest the driven wheels carry {self.wheels:.0%} of the weight ({carried}): they will spin "
            "in place; lift the links that reach the ground below or level with the wheels"
        )


def rest_warnings(scenario) -> list[tuple[tuple, str]]:
    """`runner lint`'s check of each robot's stance: (("robots", i, "urdf"), warning) for a robot whose
    driven wheels carry too little of its weight (a check `load_scenarios` takes)."""
    out = []
    for i, spec in enumerate(scenario.robots):
        try:
            model = spec_model(spec, scenario.packages)
        except RobotProblem:
            continue  # the robot check reports it as an error
        if (warning := stance_warning(model)) is not None:
            out.append((("robots", i, "urdf"), warning))
    return out


def stance_warning(model: RobotModel) -> str | None:
    """The one-line warning when `model`'s driven wheels carry too little of its weight, else None
    (also when it cannot be stood up at all: the robot check and the run report that)."""
    try:
        return rest(model).warning()
    except RunnerError:
        return None


@functools.lru_cache(maxsize=32)  # a matrix's variants and a fleet's robots share their models
def rest(model: RobotModel) -> Rest:
    """Settle the robot on flat ground with its wheels held and measure who carries its weight."""
    with World(_PHYSICS_HZ) as world:
        robot = world.add_robot(model, Pose(0.0, 0.0, 0.0))
        robot.set_wheel_speeds(0.0, 0.0)
        world.step(round(_SETTLE * _PHYSICS_HZ))
        totals: dict[int, float] = defaultdict(float)
        for _ in range(round(_AVERAGE * _PHYSICS_HZ)):
            world.step()
            for contact in pybullet.getContactPoints(
                bodyA=world.ground, bodyB=robot.body, physicsClientId=world.client
            ):
                totals[contact[4]] += contact[9]  # link index on the robot, normal force
        names = {-1: pybullet.getBodyInfo(robot.body, physicsClientId=world.client)[0].decode()}
        for joint in range(pybullet.getNumJoints(robot.body, physicsClientId=world.client)):
            names[joint] = pybullet.getJointInfo(robot.body, joint, physicsClientId=world.client)[12].decode()
    whole = sum(totals.values())
    if whole <= 0.0:
        return Rest({}, 0.0)
    shares = {names[link]: force / whole for link, force in totals.items()}
    return Rest(shares, sum(totals.get(j, 0.0) for j in robot.joints) / whole)
