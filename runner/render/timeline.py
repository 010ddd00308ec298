"""Every robot's recorded columns at one instant, for all robots at once.

A frame needs each robot's pose, reference point, estimate and trail end at its time t. Asked robot
by robot (`runner.trace.derived`), that is a few dozen numpy calls per robot per frame: the cost of a
fleet's frame. A `Timeline` stacks each column it is asked for into one (robots, ticks) array, once,
finds the ticks around t once per frame (once for all robots when they share their tick times) and
interpolates every robot in one operation, the same way: linearly, held at the first and last
recorded values outside the recorded span; orientations by normalised linear interpolation.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from runner.trace.record import RobotTrace


class Timeline:
    """The recorded columns of `robots`, sampled at any instant for all of them at once."""

    def __init__(self, robots: Sequence[RobotTrace]):
        self.robots = list(robots)
        times = [robot["t"] for robot in self.robots]
        self._shared = all(len(t) == len(times[0]) and np.array_equal(t, times[0]) for t in times)
        self._times = stack(times) if times else np.zeros((0, 1))
        self._last = np.array([len(t) - 1 for t in times], dtype=int)
        self._columns: dict[str, np.ndarray] = {}
        self._at: tuple[float, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] | None = None

    def stacked(self, name: str) -> np.ndarray:
        """Column `name` of every robot, (robots, ticks), NaN for a robot without it (kept)."""
        if name not in self._columns:
            self._columns[name] = stack([robot.get(name) for robot in self.robots])
        return self._columns[name]

    def brackets(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(k, k0, k1, s), each (robots,): the last tick at or before t (0 before the first), the
        ticks around t and the fraction 0..1 of the way from k0 to k1, as `derived.bracket` gives them."""
        if self._at is not None and self._at[0] == t:
            return self._at[1]
        rows = range(1 if self._shared else len(self.robots))
        found = np.array(
            [np.searchsorted(self._times[i, : self._last[i] + 1], t, side="right") - 1 for i in rows]
        )
        k = np.broadcast_to(found, self._last.shape).astype(int)
        before, after = k < 0, k >= self._last
        k0 = np.clip(k, 0, self._last)
        k1 = np.where(before | after, k0, k0 + 1)
        index = np.arange(len(self.robots))
        t0, t1 = self._times[index, k0], self._times[index, k1]
        with np.errstate(invalid="ignore", divide="ignore"):
            s = np.where(before | after, 0.0, (t - t0) / (t1 - t0))
        self._at = (t, (np.maximum(k, 0), k0, k1, s))
        return self._at[1]

    def last_ticks(self, t: float) -> np.ndarray:
        """Each robot's last tick at or before t (s); 0 before its first: (robots,)."""
        return self.brackets(t)[0]

    def at(self, t: float, names: tuple[str, ...]) -> np.ndarray:
        """Columns `names` of every robot interpolated linearly at time t (s): (robots, len(names))."""
        _, k0, k1, s = self.brackets(t)
        index = np.arange(len(self.robots))
        columns = []
        for name in names:
            values = self.stacked(name)
            a, b = values[index, k0], values[index, k1]
            columns.append(a + s * (b - a))
        return np.stack(columns, axis=1)

    def poses(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """True 3-D poses of the axle frames at time t (s): positions (robots, 3) m and unit quaternions
        (robots, 4) (x, y, z, w), each interpolated along the short arc."""
        _, k0, k1, s = self.brackets(t)
        index = np.arange(len(self.robots))
        names = ("qx", "qy", "qz", "qw")
        q0 = np.stack([self.stacked(n)[index, k0] for n in names], axis=1)
        q1 = np.stack([self.stacked(n)[index, k1] for n in names], axis=1)
        q1 = np.where(((q0 * q1).sum(axis=1) < 0.0)[:, None], -q1, q1)
        q = (1.0 - s)[:, None] * q0 + s[:, None] * q1
        return self.at(t, ("x", "y", "z")), q / np.linalg.norm(q, axis=1, keepdims=True)


def stack(arrays: list[np.ndarray]) -> np.ndarray:
    """Per-robot arrays (ticks,) as one (robots, most ticks) array, each padded with its last value
    (never read: a robot's tick indices stop at its own last)."""
    longest = max(len(a) for a in arrays)
    return np.stack([np.pad(np.asarray(a, dtype=float), (0, longest - len(a)), mode="edge") for a in arrays])
