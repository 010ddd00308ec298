"""The scenario schema, the single source of truth for what a YAML file may say, and its loader.

`load_scenario(path)` reads the YAML (remembering line numbers), rewrites the one-robot short form
into the `robots:` list, validates everything with pydantic, checks what needs several fields at once
(the two clocks, the URDF files) and returns a frozen, fully resolved `Scenario`. Every problem found
is reported at once, one line each: `FILE:LINE:COL: key.path: what is wrong`.
"""

from __future__ import annotations

import difflib
import functools
from pathlib import Path
from typing import Annotated, Union

from pydantic import BaseModel, ConfigDict, Field, PositiveFloat, ValidationError, model_validator

from runner.assets import BUNDLED_URDF
from runner.control import ControllerConfig
from runner.errors import ScenarioError
from runner.paths import PATH_KINDS
from runner.yamlsource import Loc, dotted, read_yaml

PathSpec = Annotated[Union[tuple(PATH_KINDS.values())], Field(discriminator="type")]  # noqa: UP007


class Strict(BaseModel):
    """Base of every schema model: unknown keys are errors, instances are frozen."""

    model_config = ConfigDict(extra="forbid", frozen=True)


class InitialPose(Strict):
    """Where a robot starts, at rest: x, y in m, theta in rad."""

    x: float = 0.0
    y: float = 0.0
    theta: float = 0.0


class RobotSpec(Strict):
    """One robot: its model, where it starts, the path it follows and its controller."""

    name: str = Field("robot", pattern=r"^[A-Za-z0-9_.-]+$")
    urdf: str = Field(
        str(BUNDLED_URDF),
        description="URDF file, relative to the scenario file; default: the bundled diffbot",
    )
    left_wheel_joint: str = "left_wheel_joint"
    right_wheel_joint: str = "right_wheel_joint"
    initial_pose: InitialPose = InitialPose()
    path: PathSpec
    controller: ControllerConfig = ControllerConfig()


class MetricsConfig(Strict):
    """Thresholds the settling metrics use."""

    settle_tolerance: PositiveFloat = Field(
        0.02, description="settling_time: the true position error stays below this, m"
    )
    g_settle_tolerance: PositiveFloat = Field(
        0.01, description="g_settling_time: g stays within this fraction of g_final"
    )


class Scenario(Strict):
    """A whole scenario, resolved: every default written out, URDF paths absolute."""

    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$", description="names the output folder videos/<name>/")
    seed: int = Field(0, ge=0)
    duration: PositiveFloat = Field(description="simulated time, s")
    physics_hz: PositiveFloat = Field(240.0, description="physics steps per second")
    robots: list[RobotSpec] = Field(min_length=1)
    metrics: MetricsConfig = MetricsConfig()

    @model_validator(mode="after")
    def _unique_robot_names(self) -> Scenario:
        names = [r.name for r in self.robots]
        if len(set(names)) != len(names):
            raise ValueError(f"robot names must be unique (got {names})")
        return self

    def steps_per_tick(self, robot: RobotSpec) -> int:
        """Physics steps per control period of `robot` (a whole number, checked at load)."""
        return round(robot.controller.Ts * self.physics_hz)


_SHORT_FORM = ("robot", "path", "controller")


def load_scenario(path: str | Path) -> Scenario:
    """Read, validate and resolve a scenario file; raises ScenarioError listing every problem."""
    source = read_yaml(Path(path))
    if not isinstance(source.data, dict):
        raise ScenarioError([f"{source.where(())}: (top level): must be a mapping of keys"])
    data, to_user = _expand_short_form(source.data)
    data.setdefault("name", source.path.stem)
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as exc:
        problems = [_describe(data, err, to_user) for err in exc.errors()]
    else:
        problems, scenario = _cross_check(scenario, source.path.parent)
    if problems:
        located = sorted((source.position(to_user(loc)), to_user(loc), msg) for loc, msg in problems)
        raise ScenarioError(
            [f"{source.path}:{line}:{col}: {dotted(loc)}: {msg}" for (line, col), loc, msg in located]
        )
    return scenario


def _expand_short_form(data: dict):
    """Rewrite `robot:`/`path:`/`controller:` at the top level into a one-robot `robots:` list.

    Returns the data and a function mapping a key path of the rewritten data back to the user's.
    """
    if not any(key in data for key in _SHORT_FORM):
        return dict(data), lambda loc: loc
    if "robots" in data:
        # Leave both: validation reports the short-form keys as unknown next to `robots`.
        return dict(data), lambda loc: loc
    robot = data.get("robot", {})
    robot = dict(robot) if isinstance(robot, dict) else robot
    if isinstance(robot, dict):
        robot.update({key: data[key] for key in ("path", "controller") if key in data})
    rest = {key: value for key, value in data.items() if key not in _SHORT_FORM}

    def to_user(loc: Loc) -> Loc:
        if loc[:2] != ("robots", 0):
            return loc
        if loc[2:3] in (("path",), ("controller",)):
            return loc[2:]
        return ("robot",) + loc[2:]

    return {**rest, "robots": [robot]}, to_user


def _cross_check(scenario: Scenario, base_dir: Path):
    """Checks that span fields: the control period against the physics step, and URDF files exist."""
    problems, robots = [], []
    for i, robot in enumerate(scenario.robots):
        ts = robot.controller.Ts
        steps = ts * scenario.physics_hz
        if abs(steps - round(steps)) > 1e-9 * max(1.0, steps) or round(steps) < 1:
            problems.append(
                (
                    ("robots", i, "controller", "Ts"),
                    f"must be a whole number of physics steps of 1/{scenario.physics_hz:g} s "
                    f"(got {ts:g} s = {steps:g} steps)",
                )
            )
        urdf = (base_dir / robot.urdf).resolve()
        if not urdf.is_file():
            problems.append((("robots", i, "urdf"), f"no such file {str(urdf)!r}"))
        robots.append(robot.model_copy(update={"urdf": str(urdf)}))
    return problems, scenario.model_copy(update={"robots": robots})


def _describe(data, err: dict, to_user) -> tuple[Loc, str]:
    """The key path (into `data`) and the message of one pydantic error."""
    loc = _data_loc(data, err["loc"], keep_last=err["type"] == "missing")
    kind, ctx, got = err["type"], err.get("ctx", {}), err.get("input")
    if kind == "extra_forbidden":
        mapping = loc[:-1]
        # Keys the user writes elsewhere (the short form hoists `path:` out of `robot:`) are not offered.
        allowed = [k for k in _allowed_keys(data, mapping) if to_user(mapping + (k,))[:-1] == to_user(mapping)]
        close = difflib.get_close_matches(str(loc[-1]), allowed, n=1)
        what = "unknown key" + (
            f"; did you mean {close[0]!r}?" if close else f" (allowed: {', '.join(allowed)})"
        )
    elif kind == "missing":
        what = "required key is missing"
    elif kind in _BOUNDS:
        what = f"must be {_BOUNDS[kind]} {ctx[_BOUNDS_CTX[kind]]} (got {got!r})"
    elif kind == "literal_error":
        what = f"must be one of {ctx['expected']} (got {got!r})"
    elif kind == "union_tag_invalid":
        what = f"unknown type {ctx['tag']!r}; expected one of {ctx['expected_tags']}"
    elif kind == "union_tag_not_found":
        what = f"needs a 'type:' key, one of {', '.join(PATH_KINDS)}"
    elif kind == "value_error":
        what = str(ctx.get("error", err["msg"]))
    else:
        what = f"{err['msg'][0].lower()}{err['msg'][1:]} (got {got!r})"
    return loc, what


_BOUNDS = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<", "less_than_equal": "<="}
_BOUNDS_CTX = {"greater_than": "gt", "greater_than_equal": "ge", "less_than": "lt", "less_than_equal": "le"}


def _data_loc(data, loc: tuple, keep_last: bool) -> Loc:
    """Drop pydantic's extra segments (union tags, validator names) so `loc` indexes `data`."""
    out, node = [], data
    for i, seg in enumerate(loc):
        if (
            isinstance(node, dict)
            and seg in node
            or isinstance(node, list)
            and isinstance(seg, int)
            and 0 <= seg < len(node)
        ):
            out.append(seg)
            node = node[seg]
        elif keep_last and i == len(loc) - 1:
            out.append(seg)
    return tuple(out)


@functools.cache
def json_schema() -> dict:
    """The scenario's JSON Schema (as `runner schema` prints it), for editors and for key suggestions."""
    return Scenario.model_json_schema()


def _allowed_keys(data, loc: Loc) -> list[str]:
    """The keys the schema allows in the mapping at `loc` of `data`."""
    schema = json_schema()
    node, value = schema, data
    for seg in loc:
        node = _resolve(schema, node, value)
        node = node.get("items", {}) if isinstance(seg, int) else node.get("properties", {}).get(seg, {})
        value = value[seg]
    return sorted(_resolve(schema, node, value).get("properties", {}))


def _resolve(schema: dict, node: dict, value) -> dict:
    """Follow $ref and pick the union member that `value` is meant to be (by its `type:`)."""
    while True:
        if "$ref" in node:
            node = schema["$defs"][node["$ref"].rsplit("/", 1)[-1]]
        elif "oneOf" in node or "anyOf" in node:
            options = [_resolve(schema, o, value) for o in node.get("oneOf", node.get("anyOf"))]
            tag = value.get("type") if isinstance(value, dict) else None
            typed = [o for o in options if o.get("properties", {}).get("type", {}).get("const") == tag]
            node = (typed or [o for o in options if "properties" in o] or [{}])[0]
        else:
            return node
