"""TUM-format trajectories from a Trace, for evo and the other trajectory-evaluation tools.

Per robot, three files in one folder: `<robot>.reference.tum` (the reference path), `<robot>.truth.tum`
(the simulator's pose) and `<robot>.estimate.tum` (the pose the controller believed). Each line is
`timestamp x y z qx qy qz qw` (s, m, unit quaternion), space-separated, one per control tick.

The poses are planar, as the metrics are: z = 0 and the heading as a rotation about z, so evo's APE
translation part between two files is our planar position error. Every number is written with
`repr`, which reads back to the same double: the timestamps of the three files are identical.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from runner.trace.record import RobotTrace, Trace

#: File suffix -> the trace columns of (x, y, theta) it holds.
TRAJECTORIES = {
    "reference": ("x_ref", "y_ref", "theta_ref"),
    "truth": ("x", "y", "theta"),
    "estimate": ("x_est", "y_est", "theta_est"),
}


def tum_lines(robot: RobotTrace, kind: str) -> list[str]:
    """The lines of one trajectory (`kind` is a key of TRAJECTORIES), without newlines."""
    x, y, theta = (robot[column] for column in TRAJECTORIES[kind])
    half = 0.5 * theta
    rows = np.column_stack([robot["t"], x, y, np.zeros_like(x), np.zeros_like(x), np.zeros_like(x),
                            np.sin(half), np.cos(half)])  # fmt: skip
    return [" ".join(repr(float(v)) for v in row) for row in rows]


def write_tum(trace: Trace, folder: Path) -> None:
    """Write every robot's three trajectories into `folder` (created)."""
    folder.mkdir(parents=True, exist_ok=True)
    for robot in trace.robots:
        for kind in TRAJECTORIES:
            text = "".join(line + "\n" for line in tum_lines(robot, kind))
            (folder / f"{robot.name}.{kind}.tum").write_text(text, encoding="utf-8")
