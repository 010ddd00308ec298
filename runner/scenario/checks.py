"""Checks across a whole scenario that lint runs, so a run cannot fail (or do nothing) for their reason.

Each returns (key path, message) pairs; `Scenario` raises them together with the field errors.
"""

from __future__ import annotations

import math

from pydantic import Field, PositiveInt

from runner.core.config import Strict, check_whole_physics_steps
from runner.scenario.urdf_check import RobotProblem, spec_model

#: Bytes per recorded value (float64) of the trace, for the memory estimate.
_VALUE_BYTES = 8


class RunLimits(Strict):
    """What one scenario may cost. A scenario that needs more says so here (CI then runs it as is).

    Each limit has a ceiling too: above it a run would not fit in any machine's memory (or the batch's
    list of runs would not), so a larger limit is a typo, not a plan.
    """

    robots: PositiveInt = Field(50, le=10_000, description="robots in one world (at most 10,000)")
    seeds: PositiveInt = Field(100, le=1_000_000, description="seeds per variant (at most 1,000,000)")
    physics_steps: PositiveInt = Field(
        2_000_000, le=10**12, description="duration x physics_hz (at most 10^12)"
    )
    trace_mb: PositiveInt = Field(
        1024, le=10**7, description="estimated memory of the recorded trace, MB (at most 10^7: 10 TB)"
    )
    waypoints: PositiveInt = Field(
        10_000, le=10**7, description="points of one waypoints path (at most 10^7)"
    )


def shown_integer(value: int) -> str:
    """An integer as a message quotes it: exactly, or its first digits and how many when it is huge."""
    text = str(value)
    return text if len(text) <= 30 else f"{text[:6]}...({len(text.lstrip('-'))} digits)"


def physics_steps(scenario) -> int | float:
    """The physics steps the engine takes (`round(duration x physics_hz)`); inf if that overflows."""
    steps = scenario.duration * scenario.physics_hz
    return round(steps) if math.isfinite(steps) else math.inf


def limit_problems(scenario) -> list[tuple[tuple, str]]:
    """The limits of `scenario.limits` it exceeds (`waypoints` is checked by the path, before its spline).

    Each message quotes the count the run would have: robots, seeds, physics steps as the engine
    counts them, and the trace's ticks as it records them."""
    from runner.trace.record import COLUMNS, RENAMED  # numpy only; numpy is loaded by the paths already

    limits, out = scenario.limits, []

    def over(loc, what, name):
        out.append((loc, f"{what} exceeds the limit of {getattr(limits, name)} "
                         f"(raise it with limits: {{{name}: N}} in the scenario)"))  # fmt: skip

    if len(scenario.robots) > limits.robots:
        over(("robots",), f"the number of robots {len(scenario.robots)}", "robots")
    if scenario.seeds > limits.seeds:
        over(("seeds",), f"the number of seeds {shown_integer(scenario.seeds)}", "seeds")
    steps = physics_steps(scenario)
    if steps > limits.physics_steps:
        shown = shown_integer(steps) if isinstance(steps, int) else "more than 10^308"  # float: inf
        over(("duration",), f"duration x physics_hz = {shown} physics steps", "physics_steps")
        return out  # the trace's size follows from the steps: one refusal says it
    ticks = sum(math.ceil(steps / max(1, scenario.steps_per_tick(r))) for r in scenario.robots)
    columns = len(COLUMNS) + len(RENAMED)  # and the plug-ins': the adaptive controller's and the EKF's
    megabytes = ticks * columns * _VALUE_BYTES / 1e6
    if megabytes > limits.trace_mb:
        over(("duration",), f"the trace's estimated memory ({megabytes:g} MB)", "trace_mb")
    return out


class _Context:
    """What check_whole_physics_steps reads from a ValidationInfo."""

    def __init__(self, physics_hz: float):
        self.context = {"physics_hz": physics_hz}


def physical_problems(scenario, max_file_bytes: int) -> list[tuple[tuple, str]]:
    """Durations, URDFs, masses, camera targets and zones that cannot act as written."""
    out: list[tuple[tuple, str]] = []
    step = 1.0 / scenario.physics_hz
    names = [r.name for r in scenario.robots]
    facts = {}
    for i, robot in enumerate(scenario.robots):
        if "Ts" not in robot.controller.model_fields_set:  # a default: its field check did not run
            try:
                what = f"the default control period of robot {robot.name!r} (controller.Ts)"
                check_whole_physics_steps(robot.controller.Ts, _Context(scenario.physics_hz), what)
            except ValueError as exc:
                out.append((("physics_hz",), str(exc)))
        if scenario.duration < robot.controller.Ts:
            out.append((("duration",), f"must last at least one control period of {robot.name!r} "
                                       f"({robot.controller.Ts:g} s)"))  # fmt: skip
        try:
            facts[robot.name] = spec_model(robot, scenario.packages, max_file_bytes)
        except RobotProblem as exc:
            out += [(("robots", i, key), text) for key, text in exc.problems]
    for i, dist in enumerate(scenario.disturbances):
        here = ("disturbances", i)
        duration = getattr(dist, "duration", None)
        if duration is not None and duration < step:
            out.append((here + ("duration",), f"must last at least one physics step ({step:g} s)"))
        targets = [r for r in scenario.robots if getattr(dist, "robot", None) in (None, r.name)]
        if getattr(dist, "zone", None) is not None:
            out += [(here + ("zone",), m) for m in _zone_problems(dist.zone, targets, facts)]
    out += _mass_problems(scenario, facts)
    follow = scenario.video.follow
    if follow is not None and follow not in names:
        out.append((("video", "follow"), f"no robot named {follow!r} (robots: {', '.join(names)})"))
    return out


def robot_warnings(scenario) -> list[tuple[tuple, str]]:
    """What the robot check noticed in each robot's model and took care of (a wheel axis negated,
    links without <inertial>: models load as ROS tools read them, not as PyBullet alone would), and
    wheels that collide as cylinders: PyBullet rolls them long in turns, so the URDF's radius and
    track are not the robot's effective ones (docs/explanation/robot-model.md). Warnings: the robot
    still runs."""
    out = []
    for i, robot in enumerate(scenario.robots):
        try:
            model = spec_model(robot, scenario.packages)
        except RobotProblem:
            continue  # reported as an error
        out += [(("robots", i, "urdf"), text) for text in model.warnings]
        joints = [j for j, shape in zip(model.joints, model.wheel_shapes, strict=True) if shape == "cylinder"]
        if joints:
            out.append((("robots", i, "urdf"), (
                f"wheel joint(s) {', '.join(map(repr, joints))} collide as cylinders, which PyBullet rolls "
                f"long in turns: `runner calibrate {robot.urdf}` measures the effective radii and track"
            )))  # fmt: skip
    return out


def unused_settings(scenario) -> list[tuple[tuple, str]]:
    """Settings that change no command: sensors no estimator of the robot reads, disturbances that start
    when the run is over or in a zone no robot's path comes near.

    Warnings, not errors (`runner lint --strict` refuses them): a sensor model can be studied under
    perfect control (`truth`), its readings are still in the trace; a scenario is often run shortened
    (`--set duration=3`, as the tests do) and its late disturbances are then meant to be cut off.
    """
    reads = {"truth": (), "odometry": ("encoders",)}
    out: list[tuple[tuple, str]] = []
    for i, robot in enumerate(scenario.robots):
        used = reads.get(robot.estimator.type, ("encoders", "gyro", "fix"))
        for name in ("encoders", "gyro", "fix"):
            value = getattr(robot.sensors, name)
            given = value is not None and (
                name != "encoders" or value != type(value)()
            )  # encoders: always there
            if name not in used and given:
                reader = f"estimator {robot.estimator.type!r}"
                out.append(
                    (("robots", i, "sensors", name), f"{reader} does not read it: it changes no command")
                )
    for i, dist in enumerate(scenario.disturbances):
        at = getattr(dist, "at", None)
        if at is not None and at >= scenario.duration:
            message = f"starts at {at:g} s, not before the run ends (duration: {scenario.duration:g} s)"
            out.append((("disturbances", i, "at"), f"{message}: it never acts"))
    return out + _unreached_zones(scenario)


#: Reference samples per robot for the zone check (its cost at lint), and how far a robot may stray
#: from its reference (m) beyond its start's offset before a zone counts as out of its way.
_ZONE_SAMPLES = 500
_ZONE_MARGIN = 0.5


def _unreached_zones(scenario) -> list[tuple[tuple, str]]:
    """Trigger zones and friction patches that no robot they act on comes near: they never act.

    "Near" is judged on the reference path over the run (sampled), with a margin of _ZONE_MARGIN plus
    the start's distance from the reference and a sample's travel: a warning, as pushes or a poor
    controller can still take a robot there.
    """
    zoned = [(i, d) for i, d in enumerate(scenario.disturbances) if getattr(d, "zone", None) is not None]
    if not zoned:
        return []
    nearest: dict[str, tuple[float, list[tuple[float, float]]]] = {}
    out = []
    for i, dist in zoned:
        robots = [r for r in scenario.robots if getattr(dist, "robot", None) in (None, r.name)]
        gaps, margins = [], []
        for robot in robots:
            if robot.name not in nearest:
                nearest[robot.name] = _reach(robot, scenario.duration)
            margin, points = nearest[robot.name]
            gaps.append(min((_zone_gap(dist.zone, x, y) for x, y in points), default=0.0))
            margins.append(margin)
        if robots and all(gap > margin for gap, margin in zip(gaps, margins, strict=True)):
            who = f"robot {robots[0].name!r}" if len(robots) == 1 else "every robot"
            out.append(((("disturbances", i, "zone")), (
                f"the reference path of {who} comes no nearer than {min(gaps):.2g} m to it before the run "
                f"ends: it acts only if the robot strays that far"
            )))  # fmt: skip
    return out


def _reach(robot, duration: float) -> tuple[float, list[tuple[float, float]]]:
    """(margin, reference positions sampled over the run) of `robot` for _unreached_zones."""
    step = duration / _ZONE_SAMPLES
    points = []
    for k in range(_ZONE_SAMPLES + 1):
        try:
            ref = robot.path.reference(k * step, robot.speed_profile)
        except (ArithmeticError, ValueError):
            return math.inf, []  # cannot tell: no warning
        if math.isfinite(ref.x) and math.isfinite(ref.y):
            points.append((ref.x, ref.y))
    if not points:
        return math.inf, []
    start = robot.initial_pose
    offset = math.hypot(start.x - points[0][0], start.y - points[0][1])
    travel = (
        max(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(points, points[1:], strict=False))
        if points[1:]
        else 0.0
    )
    return _ZONE_MARGIN + offset + travel, points


def _zone_gap(zone, x: float, y: float) -> float:
    """Distance (m) from (x, y) to the zone (0 inside)."""
    cx, cy = zone.center
    if zone.radius is not None:
        return max(0.0, math.hypot(x - cx, y - cy) - zone.radius)
    return math.hypot(max(abs(x - cx) - 0.5 * zone.size[0], 0.0), max(abs(y - cy) - 0.5 * zone.size[1], 0.0))


def _zone_problems(zone, robots, facts) -> list[str]:
    """A zone is checked at control ticks: it must be at least as wide as a tick's travel at top speed.

    Then a robot crossing it through its centre is always seen inside at some tick.
    """
    extent = 2.0 * zone.radius if zone.radius is not None else min(zone.size)
    out = []
    for robot in robots:
        known = facts.get(robot.name)
        if known is None:
            continue
        travel = known.top_speed() * robot.controller.Ts
        if extent < travel:
            out.append(f"is {extent:g} m across, less than the {travel:g} m robot {robot.name!r} can travel "
                       f"in one control period at top speed: it could pass between two checks")  # fmt: skip
    return out


def _mass_problems(scenario, facts) -> list[tuple[tuple, str]]:
    """Payloads may not take a robot's base mass to zero or below, whatever subset is active."""
    out = []
    for robot in scenario.robots:
        known = facts.get(robot.name)
        if known is None or known.base_mass is None:
            continue
        removed = [
            (i, d.mass) for i, d in enumerate(scenario.disturbances)
            if d.type == "payload" and d.mass < 0 and d.robot in (None, robot.name)
        ]  # fmt: skip
        if removed and known.base_mass + sum(m for _, m in removed) <= 0.0:
            out.append(((("disturbances", removed[-1][0], "mass")), (
                f"takes robot {robot.name!r}'s base mass of {known.base_mass:g} kg to "
                f"{known.base_mass + sum(m for _, m in removed):g} kg; it must stay above 0")))  # fmt: skip
    return out
