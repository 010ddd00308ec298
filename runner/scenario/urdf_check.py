"""What lint needs from a URDF, read with xml.etree (not PyBullet): wheel joints, base mass, top speed.

Errors never quote the file: it may not be a URDF at all.
"""

from __future__ import annotations

import functools
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from runner.errors import ScenarioError
from runner.scenario.yamlsource import read_capped

_WHEEL_TYPES = ("continuous", "revolute")


@dataclass(frozen=True)
class UrdfFacts:
    """base_mass (kg) of the root link; per joint: (type, radius m, speed limit rad/s); None: unknown."""

    base_mass: float | None
    joints: dict[str, tuple[str, float | None, float | None]]

    def wheel_problem(self, joint: str) -> str | None:
        if joint not in self.joints:
            return f"the URDF has no joint named {joint!r}"
        if self.joints[joint][0] not in _WHEEL_TYPES:
            return f"joint {joint!r} is {self.joints[joint][0]!r}; a wheel joint is continuous or revolute"
        return None

    def top_speed(self, joint: str) -> float | None:
        """Wheel rim speed at the joint's velocity limit, m/s (None: not stated in the URDF)."""
        _, radius, limit = self.joints.get(joint, (None, None, None))
        return radius * limit if radius is not None and limit is not None else None


def urdf_facts(path: str, max_bytes: int) -> UrdfFacts:
    """Parse `path`; raises ValueError (a message that quotes nothing from the file)."""
    try:
        stat = Path(path).stat()
    except (OSError, ValueError):
        raise ValueError(f"no such file {path!r}") from None
    return _parse(path, stat.st_mtime_ns, stat.st_size, max_bytes)


@functools.lru_cache(maxsize=32)
def _parse(path: str, _mtime: int, _size: int, max_bytes: int) -> UrdfFacts:
    try:
        text = read_capped(Path(path), max_bytes, "URDF")
    except ScenarioError as exc:
        raise ValueError(exc.problems[0].split(": ", 1)[-1]) from None
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        line, column = exc.position
        raise ValueError(f"not a URDF: XML syntax error at line {line}, column {column + 1}") from None
    if root.tag != "robot":
        raise ValueError("not a URDF: its root element is not <robot>")
    links = {link.get("name"): link for link in root.iter("link")}
    children = {j.find("child").get("link") for j in root.iter("joint") if j.find("child") is not None}
    roots = [name for name in links if name not in children]
    base_mass = _number(links[roots[0]].find("inertial/mass"), "value") if len(roots) == 1 else None
    joints = {}
    for joint in root.iter("joint"):
        child = joint.find("child")
        link = links.get(child.get("link")) if child is not None else None
        sphere_or_cylinder = None if link is None else link.find("collision/geometry/*[@radius]")
        radius = _number(sphere_or_cylinder, "radius")
        joints[joint.get("name")] = (joint.get("type"), radius, _number(joint.find("limit"), "velocity"))
    return UrdfFacts(base_mass, joints)


def _number(element, attribute: str) -> float | None:
    if element is None:
        return None
    try:
        value = float(element.get(attribute, ""))
    except ValueError:
        return None
    return value if math.isfinite(value) else None
