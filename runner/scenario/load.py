"""Loading scenario files: `load_scenarios(path, overrides)` and `load_scenario`.

Reads the YAML (remembering where each value was written), merges what it `extends`, applies `--set`
overrides, expands the `matrix`, rewrites the one-robot short form into the `robots:` list, resolves
file names against the file that wrote them, and validates every variant with pydantic
(runner.scenario.models) into frozen, fully resolved `Scenario`s. Every problem found is reported at
once, one line each: `FILE:LINE:COL: key.path: what is wrong` (runner.scenario.messages).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path

from pydantic import ValidationError

from runner.errors import ScenarioError
from runner.scenario.checks import RunLimits, robot_warnings, unused_settings
from runner.scenario.compose import apply_overrides, expand_matrix, load_document, looks_like_a_scenario
from runner.scenario.messages import data_loc, describe, located
from runner.scenario.models import PHYSICS_HZ, ROBOT_KEYS_AT_TOP, SHORT_FORM_KEYS, Scenario
from runner.scenario.yamlsource import READ_LIMITS, Loc, ReadLimits, YamlSource

#: Keys whose string values are file names, resolved against the file that wrote them.
FILE_KEYS = ("urdf", "file")
#: A check of a valid scenario from outside this package (a simulator's): (key path, warning) pairs.
Check = Callable[[Scenario], list[tuple[tuple, str]]]


def load_scenarios(
    path: str | Path,
    overrides: Sequence[str] = (),
    limits: ReadLimits = READ_LIMITS,
    warnings: list | None = None,
    checks: Sequence[Check] = (),
) -> list[Scenario]:
    """Read, compose, validate and resolve a scenario file: one Scenario per matrix variant.

    Raises ScenarioError listing every problem of every variant, in file order; nothing else escapes
    for any content of the file (bounded by `limits` and the scenario's own `limits:`). Settings that
    are valid but change nothing (checks.unused_settings) are appended to `warnings`, one line each,
    with those of the caller's `checks` (a simulator's, which this package does not load), located
    in the file as the others are.
    """
    found = [] if warnings is None else warnings
    try:
        return _load(Path(path), list(overrides), limits, found, list(checks))
    except RecursionError:
        raise ScenarioError([f"{path}: nested too deeply to check"]) from None


def _load(
    path: Path, overrides: list[str], limits: ReadLimits, warnings: list, checks: list[Check]
) -> list[Scenario]:
    source = load_document(path, limits)
    if not isinstance(source.data, dict):
        raise ScenarioError(source.problems + [f"{source.mark(())}: (top level): must be a mapping of keys"])
    if not looks_like_a_scenario(source.data):
        raise ScenarioError([f"{path}: not a scenario: none of its keys is a scenario key"])
    try:
        apply_overrides(source, list(overrides), _robot_address, limits)
        variants = expand_matrix(source, _robot_address)
    except ScenarioError as exc:
        raise ScenarioError(source.problems + exc.problems) from None
    scenarios: list[Scenario] = []
    problems: list = []
    for variant, variant_source in variants:
        scenario, found, unused = _validate(variant_source, variant, limits, checks)
        if scenario is not None:  # else `found` holds its problems, raised below
            scenarios.append(scenario)
        warnings += [text for _, text in sorted(unused) if text not in warnings]
        problems += [p for p in found if p not in problems]
    if source.problems or problems:
        raise ScenarioError(source.problems + [text for _, text in sorted(problems)])
    return scenarios


def load_scenario(path: str | Path, overrides: Sequence[str] = ()) -> Scenario:
    """Like load_scenarios, for a file without a matrix."""
    scenarios = load_scenarios(path, overrides)
    if len(scenarios) != 1:
        raise ScenarioError([f"{path}: has {len(scenarios)} matrix variants: use load_scenarios"])
    return scenarios[0]


def _validate(
    source: YamlSource, variant: dict, limits: ReadLimits, checks: list[Check]
) -> tuple[Scenario | None, list, list]:
    """Validate one variant: the Scenario (or None), its problems and warnings (its own and `checks`'),
    as ((file, line, col), text) pairs."""
    assert isinstance(source.data, dict)  # _load refuses a file that is not a mapping
    data, to_user = _expand_short_form(source.data)
    data.setdefault("name", source.path.stem)
    data["variant"] = variant
    _resolve_files(data, source, to_user, ())
    for robot in data["robots"] if isinstance(data.get("robots"), list) else ():
        if isinstance(robot, dict):
            robot["scenario_dir"] = str(source.path.absolute().parent)
    try:
        context = {
            "physics_hz": _finite(data.get("physics_hz", PHYSICS_HZ)),
            "robot_names": _robot_names(data),
            "file_bytes": limits.file_bytes,
            "waypoints": _limit(data, "waypoints"),
        }
        scenario = Scenario.model_validate(data, context=context)
        unused = [
            (data_loc(data, loc, keep_last=False), f"warning: {m}")
            for loc, m in unused_settings(scenario)
            + robot_warnings(scenario)
            + [w for check in checks for w in check(scenario)]
        ]
        return scenario.with_colors(), [], located(source, unused, to_user, data)
    except ValidationError as exc:
        problems = [describe(data, err, to_user) for err in exc.errors()]
    return None, located(source, problems, to_user, data), []


def _finite(value):
    """A positive finite float for the validation context, or None (the field's own error reports it)."""
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        return None
    try:
        value = float(value)
    except OverflowError:  # an integer beyond 1.8e308
        return None
    return value if math.isfinite(value) and value > 0 else None


def _limit(data: dict, name: str) -> int:
    """One of the scenario's `limits:` as written if valid, else its default."""
    given = data.get("limits")
    try:
        return getattr(RunLimits.model_validate(given if isinstance(given, dict) else {}), name)
    except ValidationError:
        return getattr(RunLimits(), name)


def _robot_names(data: dict) -> list[str | None] | None:
    """The robot names the data gives (defaults included), for checking names that refer to them."""
    robots = data.get("robots")
    if not isinstance(robots, list):
        return None
    return [r.get("name", "robot") if isinstance(r, dict) else None for r in robots]


def _resolve_files(node, source: YamlSource, to_user, loc: Loc) -> None:
    """Make the file names under FILE_KEYS (and the folders of `packages:`) absolute, relative to the
    file that wrote each of them."""
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, value in list(items):
        here = loc + (key,)
        if (
            (key in FILE_KEYS or loc[-1:] == ("packages",))
            and isinstance(value, str)
            and not ("\x00" in value or len(value) > 4096)
        ):
            origin = Path(source.mark(to_user(here)).origin)
            base = origin.parent if origin.is_file() else Path.cwd()
            node[key] = str((base / value).resolve())
        else:
            _resolve_files(value, source, to_user, here)


def _expand_short_form(data: dict):
    """Rewrite `robot:` and the robot keys written at the top level into a one-robot `robots:` list.

    Returns a copy of the data and a function mapping a key path of it back to the user's. A key
    written both at the top level and in `robot:` stays at the top level, where it is reported.
    """
    if not any(key in data for key in SHORT_FORM_KEYS) or "robots" in data:
        # With `robots` too, validation reports the short-form keys as misplaced next to it.
        return dict(data), lambda loc: loc
    robot = data.get("robot", {})
    robot = dict(robot) if isinstance(robot, dict) else robot
    in_robot = set(robot) if isinstance(robot, dict) else set()
    hoisted = [key for key in ROBOT_KEYS_AT_TOP if key in data and key not in in_robot]
    if isinstance(robot, dict):
        robot.update({key: data[key] for key in hoisted})
    rest = {key: value for key, value in data.items() if key != "robot" and key not in hoisted}

    def to_user(loc: Loc) -> Loc:  # a key given nowhere (a missing `path`) is named in `robot:` if any
        if loc[:2] != ("robots", 0):
            return loc
        key = loc[2] if len(loc) > 2 else None
        at_top = key in hoisted or (key in ROBOT_KEYS_AT_TOP and key not in in_robot and "robot" not in data)
        return loc[2:] if at_top else ("robot",) + loc[2:]

    return {**rest, "robots": [robot]}, to_user


def _robot_address(data: dict, loc: Loc) -> Loc:
    """In a file without `robots:`, `robots[0].X`, `robot.X` and a top-level robot key X all address
    its one robot: the key path is where X is written already (the top level or `robot:`)."""
    if "robots" in data:
        return loc
    if loc[:2] == ("robots", 0):
        inner = loc[2:]
    elif loc[:1] == ("robot",):
        inner = loc[1:]
    elif loc[:1] and loc[0] in ROBOT_KEYS_AT_TOP:
        inner = loc
    else:
        return loc
    robot = data.get("robot")
    if inner[:1] and isinstance(robot, dict) and inner[0] in robot:
        return ("robot",) + inner
    if inner[:1] and inner[0] in ROBOT_KEYS_AT_TOP and (inner[0] in data or loc == inner):
        return inner
    return ("robot",) + inner
