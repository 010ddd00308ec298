"""The JSON Schema of the files users write, for editors (`runner schema` prints it).

Built from the pydantic models (the resolved form, `Scenario.model_json_schema()`) plus what only
files have: the one-robot short form (`robot:` and every robot key at the top level), `extends`,
`matrix`, the shorthands the loader accepts (a colour by name, `estimator: odometry`, `size:
640x480`). The controller and the estimator offer every installed plug-in's keys under its `type`.
It holds no absolute path (the bundled URDF is described, not written out).

A file's mappings are merged onto those of the files it extends, so each may be partial: outside
list items nothing is required, and a `type:`-tagged block (a path, an estimator) may leave its
`type` to the base. List items are replaced whole, so they must be complete, and a tagged item
names its `type`. Required keys, clocks and file names are left to `runner lint`.
"""

from __future__ import annotations

import functools

from runner.plugins import installed
from runner.scenario.models import COLORS, ROBOT_KEYS_AT_TOP, Scenario

#: Draft 7, which editors' YAML plugins (yaml-language-server) read; pydantic writes 2020-12's tuples.
DRAFT = "http://json-schema.org/draft-07/schema#"
_KEY_PATH = r"^[A-Za-z_][A-Za-z0-9_]*(\[[0-9]+\])?(\.[A-Za-z_][A-Za-z0-9_]*(\[[0-9]+\])?)*$"
_INTERNAL = ("variant",)  # set by the loader


@functools.cache
def user_schema() -> dict:
    """The schema of a scenario file as written (cached: do not modify it)."""
    top = Scenario.model_json_schema()  # the resolved form
    defs = top.pop("$defs")
    _accept_shorthands(defs)
    _require_tags([top, *defs.values()], defs)
    _draft7_tuples([top, defs])
    robot = defs["RobotSpec"]["properties"]
    for key in _INTERNAL:
        top["properties"].pop(key)
    robot.pop("scenario_dir")  # set by the loader too
    top["properties"]["name"]["description"] += " (default: the file name)"
    top["properties"].update(
        {
            "extends": {
                "description": "base file(s), relative to this file, deep-merged in order under this one",
                "anyOf": [{"type": "string"}, {"type": "array", "items": {"type": "string"}, "minItems": 1}],
            },
            "matrix": {
                "description": "one variant per combination: {key.path: [value, ...]}",
                "type": "object",
                "minProperties": 1,
                "propertyNames": {"pattern": _KEY_PATH},
                "additionalProperties": {"type": "array", "minItems": 1},
            },
            "robot": {"$ref": "#/$defs/RobotSpec", "description": "the robot of a one-robot file"},
            **{key: robot[key] for key in ROBOT_KEYS_AT_TOP},
        }
    )
    short_form = ("robot", *ROBOT_KEYS_AT_TOP)
    top["allOf"] = [{"not": {"required": ["robots", key]}} for key in short_form]
    partial_defs: dict[str, dict] = {}
    top = _partial(top, defs, partial_defs)
    return {
        "$schema": DRAFT,
        "title": "runner scenario file",
        "description": (
            "A scenario for runner: one robot (the short form) or `robots:`; "
            "keys in docs/reference/scenario-keys.md."
        ),
        **top,
        "$defs": {**defs, **partial_defs},
    }


def _accept_shorthands(defs: dict) -> None:
    """What the loader turns into the resolved form before validating, allowed as written."""
    robot = defs["RobotSpec"]["properties"]
    robot["urdf"].pop("default")
    robot["urdf"]["description"] += "; default: the bundled diffbot.urdf"
    robot["color"] = {
        "description": robot["color"]["description"],
        "anyOf": [
            {"enum": list(COLORS)},
            {"type": "array", "items": {"type": "number", "minimum": 0, "maximum": 1}, "minItems": 3,
             "maxItems": 3},
        ],
    }  # fmt: skip
    estimator = defs["EstimatorChoice"]
    shorthand = {"enum": list(installed("estimator")), "description": "the type, with its defaults"}
    estimator["anyOf"] = [shorthand, *estimator["anyOf"]]
    size = defs["VideoConfig"]["properties"]["size"]
    defs["VideoConfig"]["properties"]["size"] = {
        "description": size.pop("description"),
        "default": size.pop("default"),
        "anyOf": [size, {"type": "string", "pattern": r"^[0-9]+[xX][0-9]+$"}],
    }


def _require_tags(node, defs: dict) -> None:
    """A member of a `type:`-tagged union must name its type (pydantic's schema gives it a default)."""
    if isinstance(node, dict):
        for option in node.get("oneOf", []):
            member = defs[option["$ref"].rsplit("/", 1)[-1]] if "$ref" in option else option
            if _tag(member) is not None and "type" not in member.get("required", []):
                member["required"] = ["type", *member.get("required", [])]
        for value in node.values():
            _require_tags(value, defs)
    elif isinstance(node, list):
        for value in node:
            _require_tags(value, defs)


def _draft7_tuples(node) -> None:
    """Rewrite 2020-12 `prefixItems` as draft 7's `items: [...]`, in place."""
    if isinstance(node, dict):
        if "prefixItems" in node:
            node["items"] = node.pop("prefixItems")
        for value in node.values():
            _draft7_tuples(value)
    elif isinstance(node, list):
        for value in node:
            _draft7_tuples(value)


def _tag(member: dict) -> str | None:
    return member.get("properties", {}).get("type", {}).get("const")


def _partial(node: dict, defs: dict, out: dict) -> dict:
    """`node` as a mapping that is merged onto a base may be: nothing required, the tag optional.

    Partial copies of definitions go into `out` as `<Name>Partial`; list items are left complete.
    """
    if "$ref" in node:
        name = node["$ref"].rsplit("/", 1)[-1]
        if f"{name}Partial" not in out:
            out[f"{name}Partial"] = {}  # reserved first: definitions may refer to themselves
            out[f"{name}Partial"] = _partial(defs[name], defs, out)
        return {**{k: v for k, v in node.items() if k != "$ref"}, "$ref": f"#/$defs/{name}Partial"}
    is_member = _tag(node) is not None  # a union member keeps its tag required (a $ref takes no siblings)
    node = {k: v for k, v in node.items() if k not in ("required", "discriminator")}
    if is_member:
        node["required"] = ["type"]
    if isinstance(node.get("properties"), dict):
        node["properties"] = {k: _partial(v, defs, out) for k, v in node["properties"].items()}
    if isinstance(node.get("additionalProperties"), dict):
        node["additionalProperties"] = _partial(node["additionalProperties"], defs, out)
    for key in ("anyOf", "oneOf"):
        if key in node:
            options = [_partial(option, defs, out) for option in node.pop(key)]
            tagged = [m for m in (_member(option, out) for option in options) if _tag(m) is not None]
            if tagged:  # typed: exactly its member; untyped: any key of any member (the base says which)
                keys = {k: v for m in tagged for k, v in m["properties"].items() if k != "type"}
                options.append({"type": "object", "properties": keys, "additionalProperties": False,
                                "not": {"required": ["type"]}})  # fmt: skip
            node["anyOf"] = options
    return node


def _member(option: dict, out: dict) -> dict:
    """The definition an option of a union stands for (following a partial reference)."""
    return out[option["$ref"].rsplit("/", 1)[-1]] if "$ref" in option else option
