"""Results folders that can be moved: no absolute path of the machine in what they store.

A folder keeps a copy of each robot's URDF in `robots/` and names it relative to itself; a waypoint
path's points are stored inline (they are in the resolved scenario), its `file:` dropped. Readers
resolve those names against the folder they read, wherever it now is.
"""

from __future__ import annotations

import copy
import os
import shutil
from pathlib import Path

ROBOTS = "robots"  # the folder's subfolder holding the copied URDFs


def portable_scenario(scenario: dict, folder: Path) -> dict:
    """The scenario (plain data) as `folder` stores it, copying each robot's URDF into folder/robots/.

    Different URDFs of one file name are told apart as `<stem>-2.urdf`, `<stem>-3.urdf`, ...
    """
    stored = copy.deepcopy(scenario)
    copied: dict[Path, str] = {}  # source -> name relative to the folder
    for robot in stored.get("robots", []):
        source = Path(robot["urdf"])
        if source not in copied:
            copied[source] = _free_name(source, set(copied.values()))
            (folder / ROBOTS).mkdir(exist_ok=True)
            shutil.copyfile(source, folder / copied[source])
        robot["urdf"] = copied[source]
        if robot.get("path", {}).get("type") == "waypoints":
            robot["path"]["file"] = None
    return stored


def _free_name(source: Path, taken: set[str]) -> str:
    name, n = f"{ROBOTS}/{source.name}", 1
    while name in taken:
        n += 1
        name = f"{ROBOTS}/{source.stem}-{n}{source.suffix}"
    return name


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
