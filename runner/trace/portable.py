"""Results folders that can be moved: no absolute path of the machine in what they store.

A folder keeps a copy of each robot's URDF in `robots/` (with the meshes and textures it names
relative to itself, in `robots/<stem>/` then) and names it relative to itself; a waypoint path's
points are stored inline (they are in the resolved scenario), its `file:` dropped. Readers resolve
those names against the folder they read, wherever it now is.
"""

from __future__ import annotations

import copy
import os
import shutil
from pathlib import Path

from runner.scenario.urdf_check import urdf_tree

ROBOTS = "robots"  # the folder's subfolder holding the copied URDFs


def portable_scenario(scenario: dict, folder: Path) -> dict:
    """The scenario (plain data) as `folder` stores it, copying each robot's URDF into folder/robots/.

    A URDF alone is copied as robots/<name>; one with assets as its tree (`urdf_tree`) under
    robots/<stem>/. Different URDFs of one name are told apart as `<stem>-2.urdf` (or `<stem>-2/`), ...
    """
    stored = copy.deepcopy(scenario)
    copied: dict[Path, str] = {}  # source -> name relative to the folder
    for robot in stored.get("robots", []):
        source = Path(robot["urdf"])
        if source not in copied:
            copied[source] = _copy_urdf(source, folder, {name.split("/")[1] for name in copied.values()})
        robot["urdf"] = copied[source]
        if robot.get("path", {}).get("type") == "waypoints":
            robot["path"]["file"] = None
    return stored


def _copy_urdf(source: Path, folder: Path, taken: set[str]) -> str:
    """Copy one URDF (and its tree) into folder/robots/ under a name not in `taken`; its stored name."""
    root, files = urdf_tree(str(source))
    suffix = source.suffix if len(files) == 1 else ""
    name, n = source.stem + suffix, 1
    while name in taken:
        n += 1
        name = f"{source.stem}-{n}{suffix}"
    if len(files) == 1:
        (folder / ROBOTS).mkdir(exist_ok=True)
        shutil.copyfile(source, folder / ROBOTS / name)
        return f"{ROBOTS}/{name}"
    for relative in files:
        (folder / ROBOTS / name / relative).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(root / relative, folder / ROBOTS / name / relative)
    return f"{ROBOTS}/{name}/{files[0].as_posix()}"


def located_scenario(scenario: dict, folder: Path) -> dict:
    """A stored scenario with its relative URDF names resolved against `folder`, the one it was read
    from (absolute names, as folders of trace format 1 hold, are kept)."""
    located = copy.deepcopy(scenario)
    for robot in located.get("robots", []):
        if "urdf" in robot and not os.path.isabs(robot["urdf"]):
            robot["urdf"] = str(folder / robot["urdf"])
    return located


def portable_argv(argv: list[str]) -> list[str]:
    """A command line to record: the program and every absolute path (also after a `=`, as in
    `--out=PATH` or `--set robots[0].urdf=PATH`) reduced to its last component, naming no folder."""

    def short(arg: str) -> str:
        return "=".join(Path(part).name if os.path.isabs(part) else part for part in arg.split("="))

    return [Path(argv[0]).name if argv else "", *map(short, argv[1:])]
