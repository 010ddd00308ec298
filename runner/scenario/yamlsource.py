"""YAML loading that remembers where every key and item came from, for errors that point at it."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import yaml

from runner.errors import ScenarioError

Loc = tuple  # a key path: ("robots", 0, "path", "radius")


class Mark(NamedTuple):
    """Where a value was written: a file with 1-based line and column, or a command-line origin (line 0)."""

    origin: str
    line: int = 0
    column: int = 0

    def __str__(self) -> str:
        return f"{self.origin}:{self.line}:{self.column}" if self.line else self.origin


@dataclass
class YamlSource:
    """Plain data parsed from YAML, and the Mark of each key path in it."""

    path: Path
    data: object
    marks: dict[Loc, Mark] = field(default_factory=dict)

    def mark(self, loc: Loc) -> Mark:
        """The Mark of the deepest known prefix of `loc`."""
        for n in range(len(loc), -1, -1):
            if loc[:n] in self.marks:
                return self.marks[loc[:n]]
        return Mark(str(self.path), 1, 1)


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


def _mark(source: YamlSource, node: yaml.Node) -> Mark:
    return Mark(str(source.path), node.start_mark.line + 1, node.start_mark.column + 1)


def _build(loader: yaml.SafeLoader, node: yaml.Node, loc: Loc, source: YamlSource):
    source.marks.setdefault(loc, _mark(source, node))
    if isinstance(node, yaml.MappingNode):
        loader.flatten_mapping(node)  # resolves `<<: *anchor` merge keys
        out = {}
        for key_node, value_node in node.value:
            key = loader.construct_object(key_node, deep=True)
            if key in out:
                raise ScenarioError([f"{_mark(source, key_node)}: {dotted(loc + (key,))}: duplicate key"])
            source.marks[loc + (key,)] = _mark(source, key_node)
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


def parse_dotted(key: str) -> Loc:
    """ "robots[1].path.radius" -> ("robots", 1, "path", "radius"); raises ValueError if malformed."""
    loc: list = []
    for part in key.split("."):
        name, _, rest = part.partition("[")
        if not name and not loc:
            raise ValueError(f"malformed key {key!r}")
        if name:
            loc.append(name)
        while rest:
            index, _, rest = rest.partition("]")
            if not index.isdigit() or (rest and not rest.startswith("[")):
                raise ValueError(f"malformed key {key!r}")
            loc.append(int(index))
            rest = rest[1:]
    return tuple(loc)
