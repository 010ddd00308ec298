"""YAML loading that remembers where every key and item stands, for error messages that point at it."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import yaml

from runner.errors import ScenarioError

Loc = tuple  # a key path: ("robots", 0, "path", "radius")


@dataclass
class YamlSource:
    """Plain data parsed from one YAML file, and the (line, column) of each key path in it (1-based)."""

    path: Path
    data: object
    marks: dict[Loc, tuple[int, int]] = field(default_factory=dict)

    def position(self, loc: Loc) -> tuple[int, int]:
        """(line, column) of the deepest known prefix of `loc`."""
        for n in range(len(loc), -1, -1):
            if loc[:n] in self.marks:
                return self.marks[loc[:n]]
        return 1, 1

    def where(self, loc: Loc) -> str:
        """`FILE:LINE:COL` of the deepest known prefix of `loc`."""
        line, col = self.position(loc)
        return f"{self.path}:{line}:{col}"


def read_yaml(path: Path) -> YamlSource:
    """Parse `path`, refusing duplicate keys; a syntax error becomes a ScenarioError at its position."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError([f"{path}: cannot read the file ({exc.strerror})"]) from exc
    loader = yaml.SafeLoader(text)
    try:
        root = loader.get_single_node()
        source = YamlSource(path, None)
        source.data = {} if root is None else _build(loader, root, (), source)
        return source
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark else str(path)
        raise ScenarioError([f"{where}: invalid YAML: {exc.problem or exc.context}"]) from exc
    finally:
        loader.dispose()


def _build(loader: yaml.SafeLoader, node: yaml.Node, loc: Loc, source: YamlSource):
    source.marks.setdefault(loc, (node.start_mark.line + 1, node.start_mark.column + 1))
    if isinstance(node, yaml.MappingNode):
        loader.flatten_mapping(node)  # resolves `<<: *anchor` merge keys
        out = {}
        for key_node, value_node in node.value:
            key = loader.construct_object(key_node, deep=True)
            if key in out:
                line, col = key_node.start_mark.line + 1, key_node.start_mark.column + 1
                raise ScenarioError([f"{source.path}:{line}:{col}: {dotted(loc + (key,))}: duplicate key"])
            source.marks[loc + (key,)] = (key_node.start_mark.line + 1, key_node.start_mark.column + 1)
            out[key] = _build(loader, value_node, loc + (key,), source)
        return out
    if isinstance(node, yaml.SequenceNode):
        return [_build(loader, item, loc + (i,), source) for i, item in enumerate(node.value)]
    return loader.construct_object(node, deep=True)


def dotted(loc: Loc) -> str:
    """("robots", 1, "path", "radius") -> "robots[1].path.radius"."""
    out = ""
    for seg in loc:
        out += f"[{seg}]" if isinstance(seg, int) else (f".{seg}" if out else str(seg))
    return out or "(top level)"
