"""The scenario's models: the single source of truth for what a YAML file may say.

`Scenario` and the models it is made of (`RobotSpec`, ...) validate one variant, already composed and
in the `robots:` form (runner.scenario.load does that); their validators report problems at key
paths, which runner.scenario.messages turns into `FILE:LINE:COL: key.path: what is wrong` lines.
"""

from __future__ import annotations

import difflib
import functools
import math
from typing import TYPE_CHECKING, Annotated, Any, Literal, TypeAlias, Union

from pydantic import (
    BeforeValidator,
    Field,
    PositiveFloat,
    ValidationError,
    ValidationInfo,
    WithJsonSchema,
    field_validator,
    model_validator,
)
from pydantic_core import ErrorDetails, InitErrorDetails

from runner.analysis.criteria import RECORDED_PATTERN, Criterion, is_recorded
from runner.analysis.registry import CHECKABLE_METRICS, ROBOT_METRICS, Tolerance
from runner.assets import BUNDLED_URDF
from runner.core.config import Strict
from runner.core.paths import PATH_KINDS, PathBase, SpeedProfile
from runner.core.ranges import Coordinate, Duration, Length, Rate
from runner.core.sensors import SensorsConfig
from runner.estimation.ekf_config import EkfConfig
from runner.scenario.checks import RunLimits, limit_problems, physical_problems
from runner.scenario.disturbances import DISTURBANCE_KINDS, FrictionPatch, RobotDisturbance
from runner.scenario.palette import distinct_colors
from runner.scenario.plugin_choice import ControllerChoice, EstimatorChoice
from runner.scenario.video_config import VideoConfig
from runner.scenario.yamlsource import READ_LIMITS, path_problem

#: Names of scenarios, groups and robots: a folder name of its own (no separators, not hidden, no
#: `.` or `..`), at most NAME_LENGTH characters.
NAME_LENGTH = 100
NAME_PATTERN = rf"^[A-Za-z0-9_=-][A-Za-z0-9_.=-]{{0,{NAME_LENGTH - 1}}}$"
PHYSICS_HZ = 240.0


def _criterion_key(metrics: tuple[str, ...]) -> Any:
    """A criterion's key: one of `metrics`, or a recorded column (`controller.<name>`, `estimator.<name>`),
    which lint cannot know a plug-in records before it runs: it is judged at run time."""

    def check(name: object) -> object:
        if isinstance(name, str) and name not in metrics and not is_recorded(name):
            close = difflib.get_close_matches(name, metrics, n=1)
            allowed = f"one of {', '.join(metrics)}, controller.<name> or estimator.<name>"
            raise ValueError(
                f"did you mean {close[0]!r}? (got {name!r})" if close else f"must be {allowed} (got {name!r})"
            )
        return name

    names = {"type": "string", "anyOf": [{"enum": list(metrics)}, {"pattern": RECORDED_PATTERN}]}
    return Annotated[str, BeforeValidator(check), WithJsonSchema(names)]


if TYPE_CHECKING:  # the unions below are built from the registries at run time: mypy sees their bases
    PathSpec: TypeAlias = PathBase
    DisturbanceSpec: TypeAlias = RobotDisturbance | FrictionPatch
    Metric: TypeAlias = str
    RobotCriterionKey: TypeAlias = str
    CriterionKey: TypeAlias = str
else:
    PathSpec = Annotated[Union[tuple(PATH_KINDS.values())], Field(discriminator="type")]  # noqa: UP007
    DisturbanceSpec = Annotated[Union[tuple(DISTURBANCE_KINDS.values())], Field(discriminator="type")]  # noqa: UP007
    Metric = Literal[CHECKABLE_METRICS]
    # the keys `criteria:` takes: a robot's (its metrics) and the scenario's (the scenario's too)
    RobotCriterionKey = _criterion_key(ROBOT_METRICS)
    CriterionKey = _criterion_key(CHECKABLE_METRICS)

#: Named colours a robot may be given; robots without one take them in this order, and from the
#: eleventh on the perceptual palette's next colours (`runner.scenario.palette`).
COLORS = {
    "orange": (0.90, 0.45, 0.10),
    "blue": (0.15, 0.40, 0.85),
    "green": (0.15, 0.65, 0.25),
    "red": (0.85, 0.15, 0.15),
    "purple": (0.55, 0.25, 0.75),
    "cyan": (0.10, 0.70, 0.80),
    "magenta": (0.85, 0.20, 0.60),
    "yellow": (0.90, 0.80, 0.10),
    "gray": (0.50, 0.50, 0.50),
    "black": (0.05, 0.05, 0.05),
}


def _named_color(value: object) -> object:
    if not isinstance(value, str):
        return value
    if value not in COLORS:
        close = difflib.get_close_matches(value, COLORS, n=1)
        hint = f"did you mean {close[0]!r}?" if close else f"give [r, g, b] or one of {', '.join(COLORS)}"
        raise ValueError(f"unknown colour {value!r}; {hint}")
    return COLORS[value]


Color = Annotated[tuple[float, float, float], BeforeValidator(_named_color)]


class InitialPose(Strict):
    """Where a robot starts, at rest: x, y in m, theta in rad."""

    x: Coordinate = 0.0
    y: Coordinate = 0.0
    theta: float = 0.0


class MotorsConfig(Strict):
    """Wheel motor limits for both wheels: they apply where the wheel joints have no <limit>, and
    override the URDF's where given."""

    max_speed: PositiveFloat | None = Field(None, description="wheel speed limit, rad/s")
    max_torque: PositiveFloat | None = Field(None, description="wheel torque limit, N m")


#: package name -> its folder (relative to the scenario file), for package:// names and $(find).
Packages = dict[Annotated[str, Field(pattern=r"^[A-Za-z0-9_.-]+$")], str]


class RobotSpec(Strict):
    """One robot: its model, where it starts, what it follows, its controller, sensors and estimator."""

    name: str = Field("robot", pattern=NAME_PATTERN)
    color: Color | None = Field(None, description=f"RGB in 0..1 or one of {', '.join(COLORS)}")
    urdf: str = Field(str(BUNDLED_URDF), description="URDF or xacro file, relative to the scenario file")
    xacro_args: dict[str, str | int | float | bool] = Field(
        default_factory=dict, description="xacro:arg values, when urdf is a xacro file"
    )
    packages: Packages = Field(default_factory=dict, description="package folders (over the scenario's)")
    motors: MotorsConfig | None = Field(None, description="wheel motor limits (over the URDF's <limit>)")
    left_wheel_joint: str = "left_wheel_joint"
    right_wheel_joint: str = "right_wheel_joint"
    scenario_dir: str | None = Field(
        None,
        description="set by the loader: the scenario file's folder (the URDF's assets may lie in its tree)",
    )
    initial_pose: InitialPose = InitialPose()
    path: PathSpec
    speed_profile: SpeedProfile = SpeedProfile()
    controller: ControllerChoice = Field(default_factory=lambda: ControllerChoice.model_validate({}))
    sensors: SensorsConfig = SensorsConfig()
    estimator: EstimatorChoice = Field(default_factory=lambda: EstimatorChoice.model_validate({}))
    criteria: dict[RobotCriterionKey, Criterion] = Field(
        default_factory=dict, description="pass/fail bounds on this robot's metrics (override the scenario's)"
    )

    @field_validator("urdf")
    @classmethod
    def _urdf_exists(cls, urdf: str) -> str:
        problem = path_problem(urdf)
        if problem:
            raise ValueError(problem)
        return urdf

    @field_validator("color")
    @classmethod
    def _color_in_range(cls, color):
        if color is not None and not all(0.0 <= c <= 1.0 for c in color):
            raise ValueError(f"RGB components must be in 0..1 (got {list(color)})")
        return color

    @model_validator(mode="after")
    def _history_holds_the_fix_latency(self) -> RobotSpec:
        params = self.estimator.params
        history = params.history_duration if isinstance(params, EkfConfig) else None
        fix = self.sensors.fix
        if history is not None and fix is not None and not history > fix.latency + self.controller.Ts:
            raise ValueError(
                f"estimator.history_duration ({history:g} s) must exceed the fix latency ({fix.latency:g} s) "
                f"plus the control period ({self.controller.Ts:g} s), or every fix is stale; null sizes it"
            )
        return self

    @model_validator(mode="after")
    def _gyro_tiles_the_encoder_interval(self) -> RobotSpec:
        """The EKF's yaw_rate is the mean rate over whole encoder readings: a gyro period must be k
        readings' worth, or a reading k gyro periods' (see `runner.estimation.estimators.EkfFusion`)."""
        gyro, encoders = self.sensors.gyro, self.sensors.encoders
        if not isinstance(self.estimator.params, EkfConfig) or gyro is None:  # ekf, iekf
            return self
        control_hz = 1.0 / self.controller.Ts
        gyro_hz, encoder_hz = (control_hz if r is None else r for r in (gyro.rate, encoders.rate))
        ratio = max(gyro_hz, encoder_hz) / min(gyro_hz, encoder_hz)
        if abs(ratio - round(ratio)) > 1e-9 * ratio:
            raise ValueError(
                f"sensors.gyro.rate ({gyro_hz:g} Hz) and the encoder rate ({encoder_hz:g} Hz) must divide "
                "one into the other for the EKF, which fuses the gyro over whole encoder readings"
            )
        return self

    @model_validator(mode="after")
    def _profile_fits_the_path(self) -> RobotSpec:
        try:
            start, speed = self.path.start_for_lint()
        except (OverflowError, ZeroDivisionError, ValueError):
            start, speed = (), math.inf
        if not all(map(math.isfinite, (*start, speed))):
            raise ValueError("path: its values are too large to compute a finite reference")
        problem = self.speed_profile.check(speed)
        if problem:
            raise ValueError(f"speed_profile: {problem}")
        return self


class MetricsConfig(Strict):
    """Thresholds the settling metrics use."""

    settle_tolerance: Length = Field(
        0.02, description="settling_time and recovery times: the true position error stays below this, m"
    )
    g_settle_tolerance: PositiveFloat = Field(
        0.01,
        le=1.0,
        description="g_settling_time: g stays within this fraction of g_final (at most 1: 100 %)",
    )


class GuardsConfig(Strict):
    """Divergence guards: a run that breaks one ends early and fails, with the reason."""

    max_tilt: PositiveFloat = Field(0.8, description="the robot has tipped over beyond this tilt, rad")
    bounds: Length = Field(50.0, description="the robot has left the square |x|, |y| <= bounds, m")


class Scenario(Strict):
    """A whole scenario, resolved: every default written out, file paths absolute."""

    name: str = Field(pattern=NAME_PATTERN, description="names the output folder videos/<name>/")
    seed: int = Field(0, ge=0, description="seeds every random stream of the run")
    duration: Duration = Field(description="simulated time, s")
    physics_hz: Rate = Field(PHYSICS_HZ, description="physics steps per second, Hz")
    robots: list[RobotSpec] = Field(min_length=1)
    packages: Packages = Field(default_factory=dict, description="package folders for every robot's URDF")
    disturbances: list[DisturbanceSpec] = Field(default_factory=list)
    metrics: MetricsConfig = MetricsConfig()
    guards: GuardsConfig = GuardsConfig()
    criteria: dict[CriterionKey, Criterion] = Field(
        default_factory=dict, description="pass/fail bounds on metrics, for every robot (or the scenario)"
    )
    tolerances: dict[Metric, Tolerance] = Field(
        default_factory=dict, description="how far metrics may move from their baseline (runner check)"
    )
    seeds: int = Field(1, ge=1, description="run this many seeds (seed, seed + 1, ...); compare medians")
    video: VideoConfig = VideoConfig()
    figures: bool = Field(True, description="write the paper-style figures (PNG) with the results")
    mcap: bool = Field(False, description="write <name>.mcap with the results, for Foxglove (runner export)")
    group: str | None = Field(
        None,
        pattern=NAME_PATTERN,
        description="variants sharing a group get comparison figures; default: a matrix's variants",
    )
    variant: dict[str, Any] = Field(default_factory=dict, description="set by matrix: this variant's values")
    limits: RunLimits = Field(RunLimits(), description="what this scenario may cost (docs: Errors)")

    @field_validator("robots", mode="wrap")
    @classmethod
    def _unique_robot_names(cls, robots, handler):
        """Duplicate names are found in the raw items, so errors inside the robots do not hide them."""
        try:
            out, errors = handler(robots), []
        except ValidationError as exc:
            out, errors = None, [_raisable(e) for e in exc.errors()]
        if isinstance(robots, list):
            names = [r.get("name", "robot") if isinstance(r, dict) else None for r in robots]
            errors += [
                _value_error((i, "name") if "name" in robots[i] else (i,), f"another robot is named {name!r}")
                for i, name in enumerate(names)
                if name is not None and names.index(name) != i
            ]
        if errors:
            raise ValidationError.from_exception_data("robots", errors)
        return out

    @model_validator(mode="after")
    def _runs_as_written(self, info: ValidationInfo) -> Scenario:
        """Limits, durations, URDFs, masses, zones, camera target and sensors: checked before a run."""
        context = info.context or {}
        problems = limit_problems(self) + physical_problems(
            self, context.get("file_bytes", READ_LIMITS.file_bytes)
        )
        if problems:
            raise ValidationError.from_exception_data(
                "Scenario", [_value_error(loc, m) for loc, m in problems]
            )
        return self

    def steps_per_tick(self, robot: RobotSpec) -> int:
        """Physics steps per control period of `robot` (a whole number, checked at load)."""
        return round(robot.controller.Ts * self.physics_hz)

    def steps_per_sample(self, robot: RobotSpec, rate: float | None) -> int:
        """Physics steps between two readings of a sensor at `rate` Hz (None: the control rate)."""
        return self.steps_per_tick(robot) if rate is None else round(self.physics_hz / rate)

    def with_colors(self) -> Scenario:
        """This scenario with every robot's colour written out: its own, or the palette's in order."""
        palette = distinct_colors(list(COLORS.values()), len(self.robots))
        robots = [
            r if r.color is not None else r.model_copy(update={"color": palette[i]})
            for i, r in enumerate(self.robots)
        ]
        return self.model_copy(update={"robots": robots})


def _value_error(loc: tuple, message: str) -> InitErrorDetails:
    return {"type": "value_error", "loc": loc, "input": None, "ctx": {"error": ValueError(message)}}


def _raisable(error: ErrorDetails) -> InitErrorDetails:
    out: InitErrorDetails = {"type": error["type"], "loc": error["loc"], "input": error.get("input")}
    return {**out, "ctx": error["ctx"]} if error.get("ctx") else out


#: The robot keys a one-robot file may write at the top level: all but those a scenario has itself
#: (`name`, `criteria`, `packages`: at the top level they are the scenario's, which covers its one
#: robot) and the one the loader sets.
INTERNAL_KEYS = ("variant", "scenario_dir")  # set by the loader, not written by users
ROBOT_KEYS_AT_TOP = tuple(
    key for key in RobotSpec.model_fields if key not in Scenario.model_fields and key not in INTERNAL_KEYS
)
SHORT_FORM_KEYS = ("robot", *ROBOT_KEYS_AT_TOP)


@functools.cache
def json_schema() -> dict:
    """The scenario's JSON Schema (as `runner schema` prints it), for editors and for key suggestions."""
    return Scenario.model_json_schema()
