"""The Trace: everything a run recorded, per robot and control tick, and its file formats.

Metrics, plots and videos are computed from a Trace, never inside the loop, so any of them can be
redone from `trace.npz` without simulating again.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from runner.errors import RunnerError
from runner.trace.portable import located_scenario

#: Columns recorded per robot and control tick. Units: m, rad, s, m/s, rad/s; J in m^2 + rad^2.
#: NaN where a value does not exist (no gyro, no fix this tick, an estimator without covariance).
COLUMNS = (
    "t",  # time of the tick, s
    "x_ref", "y_ref", "theta_ref", "v_ref", "w_ref",  # reference pose and feed-forward (eqs 4-6)
    "x", "y", "theta",  # ground truth (axle frame)
    "x_est", "y_est", "theta_est",  # the pose the controller believed
    "P_xx", "P_xy", "P_yy", "P_tt", "P_xt", "P_yt",  # the estimator's covariance of it (m^2, m rad, rad^2)
    "x_odo", "y_odo", "theta_odo",  # dead reckoning of the same encoder readings: odometry alone's belief
    "e1", "e2", "e3", "J", "g",  # eq 7, eq 17 and the gain used for this tick's command
    "dJdt", "g_bound",  # eq 22 as used by eq 23; -1/+1 when eq 23 hit g_min/g_max
    "v_cmd", "w_cmd",  # u1, u2 of eqs 9-10
    "wl_cmd", "wr_cmd",  # wheel speeds sent after the controller's wheel-speed limit, rad/s
    "cmd_dropped",  # 1 when the control link lost this tick's command
    "wl_motor", "wr_motor",  # the targets the motors got (after link, lag, their speed limit), rad/s
    "enc_l", "enc_r",  # latest encoder counts
    "gyro",  # latest gyro reading, rad/s
    "fix_x", "fix_y", "fix_t",  # latest position fix delivered since the previous tick, and when it was taken
    "fix_applied", "fix_rejected",  # fixes the estimator applied (deweighted ones too) / gated out this tick
    "fix_deweighted",  # fixes outside the gate applied with their noise scaled up (gate_action deweight)
    "fix_stale", "fix_nis",  # fixes older than its history this tick; mean NIS of the gated ones (both kinds)
    "gyro_applied", "gyro_nis",  # gyro readings the estimator applied this tick, their mean NIS
    "phi_l", "phi_r",  # true wheel angles, rad
    "z", "qx", "qy", "qz", "qw",  # rest of the true 3-D pose, for replaying in a renderer
)  # fmt: skip

#: Column name -> its index in a RobotTrace's `data`: rows are written and read by name, never by position.
COLUMN = {name: index for index, name in enumerate(COLUMNS)}

#: The trace.npz format this runner writes. 1 (no `version` in the meta): the 50 COLUMNS, with
#: wl_motor, wr_motor recorded before the motors' speed limit. 2: the meta holds `version`; the motor
#: columns hold what the motors got. 3: `fix_stale` added; `fix_nis` is the mean NIS of every gated fix
#: of the tick (applied or rejected), was the last applied one's. 4: `x_odo, y_odo, theta_odo` and
#: `fix_deweighted` added.
#: A reader takes any version up to its own (columns it does not know are dropped, columns the file
#: lacks are NaN) and refuses newer ones.
TRACE_FORMAT = 4

#: The columns of timeseries.csv, in order: the trace's, then the labels of the robot's disturbance
#: events since its previous tick ("; "-separated, empty when none).
CSV_COLUMNS = ("t", "robot") + COLUMNS[1:] + ("events",)


@dataclass(frozen=True)
class RobotTrace:
    """One robot's record: `data[k, COLUMN[name]]` is column `name` at tick k."""

    name: str
    data: np.ndarray  # shape (ticks, len(COLUMNS)), float64

    def __getitem__(self, column: str) -> np.ndarray:
        return self.data[:, COLUMN[column]]


class Recorder:
    """One robot's record as the engine writes it: a row per control tick, each value by column name."""

    def __init__(self, ticks: int):
        self.data = np.full((ticks, len(COLUMNS)), np.nan)
        self.rows = 0

    def add(self, **values: float) -> None:
        """Write the next row; a column not named stays NaN, an unknown name is a KeyError."""
        row = self.data[self.rows]
        for name, value in values.items():
            row[COLUMN[name]] = value
        self.rows += 1

    def trace(self, name: str) -> RobotTrace:
        """The rows written so far, as robot `name`'s record."""
        return RobotTrace(name, self.data[: self.rows])


@dataclass(frozen=True)
class Trace:
    """A whole run: the resolved scenario (as plain data), each robot's record, and the events.

    An event is a dict with at least `t` (s), `robot` (name), `kind` (e.g. "push") and `label`
    (short text for overlays); where it acts in the world it has `x`, `y` (m). `failure` says why
    a run ended early (a divergence guard), None when it ran to the end.
    """

    scenario: dict
    robots: tuple[RobotTrace, ...]
    events: tuple[dict, ...] = ()
    failure: str | None = None

    def robot(self, name: str) -> RobotTrace:
        return next(r for r in self.robots if r.name == name)

    def write_csv(self, path: Path) -> None:
        """timeseries.csv: one row per control tick per robot, ordered by time then robot."""
        rows = []
        for index, robot in enumerate(self.robots):
            for k in range(len(robot.data)):
                rows.append((robot.data[k, 0], index, k))
        rows.sort()
        labels = self._event_labels()
        with open(path, "w", encoding="utf-8", newline="\n") as out:
            out.write(",".join(CSV_COLUMNS) + "\n")
            for _, index, k in rows:
                robot = self.robots[index]
                values = [repr(float(v)) for v in robot.data[k]]
                event = "; ".join(labels.get((robot.name, k), []))
                out.write(
                    ",".join([values[0], robot.name, *values[1:], f'"{event}"' if event else ""]) + "\n"
                )

    def _event_labels(self) -> dict[tuple[str, int], list[str]]:
        """(robot, tick index) -> labels of that robot's events since its previous tick."""
        labels: dict[tuple[str, int], list[str]] = {}
        for event in self.events:
            t = self.robot(event["robot"])["t"]
            k = min(int(np.searchsorted(t, event["t"] - 1e-9)), len(t) - 1)
            labels.setdefault((event["robot"], k), []).append(event["label"])
        return labels

    def save_npz(self, path: Path) -> None:
        """trace.npz: format version, column names, scenario and every robot's array, losslessly.

        The scenario is stored as given; a results folder stores its portable form (write_results)."""
        arrays = {f"robot/{r.name}": r.data for r in self.robots}
        meta = json.dumps(
            {
                "version": TRACE_FORMAT,
                "scenario": self.scenario,
                "columns": COLUMNS,
                "robots": [r.name for r in self.robots],
                "events": list(self.events),
                "failure": self.failure,
            }
        )
        with open(path, "wb") as out:
            np.savez_compressed(out, meta=np.array(meta), **arrays)

    @classmethod
    def load_npz(cls, path: Path) -> Trace:
        """Read a trace.npz of this format version or an older one, its columns matched by name.

        Columns the file lacks are NaN; columns this runner does not know are dropped. A newer
        version is refused (TraceFormatError) rather than misread. URDF names relative to the
        file's folder (a portable results folder) come back resolved against it.
        """
        with np.load(path) as npz:
            meta = json.loads(str(npz["meta"]))
            version = meta.get("version", 1)
            if not isinstance(version, int) or version > TRACE_FORMAT:
                raise TraceFormatError(
                    f"{path}: trace format {version} is newer than this runner reads (up to {TRACE_FORMAT});"
                    " update runner to read it"
                )
            robots = tuple(
                RobotTrace(name, _by_name(npz[f"robot/{name}"], meta["columns"])) for name in meta["robots"]
            )
        scenario = located_scenario(meta["scenario"], Path(path).parent)
        return cls(scenario, robots, tuple(meta["events"]), meta["failure"])


class TraceFormatError(RunnerError, ValueError):
    """A trace.npz this runner cannot read (written by a newer one)."""


def _by_name(stored: np.ndarray, columns: list[str]) -> np.ndarray:
    """`stored` (ticks, len(columns)) laid out as COLUMNS: shared columns copied, missing ones NaN."""
    data = np.full((len(stored), len(COLUMNS)), np.nan)
    for index, name in enumerate(columns):
        if name in COLUMN:
            data[:, COLUMN[name]] = stored[:, index]
    return data
