"""Where a misplaced key belongs: `duration` written inside a robot, `gyro` beside `sensors`, ...

`misplaced(places, data, mapping, key, short_form)` looks the key up everywhere the scenario's JSON
Schema (the resolved form, indexed once by `key_places`) allows it and says where that is, in the
terms of the user's file: in a one-robot file a robot's keys are written at the top level or under
`robot:`, otherwise under each item of `robots:`.
"""

from __future__ import annotations

from runner.scenario.yamlsource import Loc

_MAX_DEPTH = 4
_MAX_PLACES = 3  # a key allowed in more places than this (`type`, `rate`) is not worth a hint


def misplaced(places: dict, data: dict, mapping: Loc, key: str, short_form: bool) -> str | None:
    """The message for `key`, unknown in the mapping at `mapping` of the expanded data, if it belongs
    elsewhere; None when it belongs nowhere (a typo)."""
    robots = data.get("robots")
    robot = robots[0] if isinstance(robots, list) and robots else None
    if short_form and mapping == () and isinstance(robot, dict) and key in robot:
        return f"given both here and in robot.{key}: write it once"
    if not short_form and mapping == () and key == "robot":
        return "is the one-robot short form, which cannot stand beside robots: (move its keys into an item)"
    here = _generic(mapping)
    elsewhere = [p for p in places.get(key, ()) if p != here]
    if not elsewhere or len(elsewhere) > _MAX_PLACES:
        return None
    named = " or ".join(_describe(place, short_form) for place in elsewhere)
    return f"belongs {named}, not here"


def _generic(mapping: Loc) -> Loc:
    """`mapping` with list indices replaced by "[]" (a place in the schema, not in one file)."""
    return tuple("[]" if isinstance(seg, int) else seg for seg in mapping)


def _describe(place: Loc, short_form: bool) -> str:
    if place == ():
        return "at the top level"
    if place[:2] == ("robots", "[]") and short_form:
        return f"in {_written(place[2:])}" if place[2:] else "in robot: (or at the top level)"
    return "in each item of robots" if place == ("robots", "[]") else f"in {_written(place)}"


def _written(place: Loc) -> str:
    """A generic key path as users write it: `robots[i].path`."""
    return ".".join(place).replace(".[]", "[i]")


def key_places(schema: dict) -> dict[str, tuple[Loc, ...]]:
    """key -> every place (a key path, "[]" for any list item) whose mapping allows it in `schema`."""
    found: dict[str, list[Loc]] = {}

    def walk(node: dict, place: Loc, depth: int) -> None:
        if "$ref" in node:
            node = schema["$defs"][node["$ref"].rsplit("/", 1)[-1]]
        for option in node.get("anyOf", []) + node.get("oneOf", []):
            walk(option, place, depth)
        if isinstance(node.get("items"), dict):
            walk(node["items"], place + ("[]",), depth)
        if depth >= _MAX_DEPTH:
            return
        for name, sub in node.get("properties", {}).items():
            if place not in found.setdefault(name, []):
                found[name].append(place)
            walk(sub, place + (name,), depth + 1)

    walk(schema, (), 0)
    return {name: tuple(places) for name, places in found.items()}
