"""What of a run's disturbances the video shows, and when: pure data read from a Trace.

Zones (friction patches, the zones that trigger a disturbance, payload zones) lie on the floor for
the whole video. Forces and pushes are arrows on their robot while they act (a push, being
instantaneous, for `PUSH_SHOWN` s). Link faults and the other robot-level disturbances are lines
in the HUD while they act. An action acts from its "start" event to its robot's next "end" event of
the same kind, or to the end of the run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from runner.trace.record import Trace

#: How long a push's arrow stays on screen, s of simulated time.
PUSH_SHOWN = 1.5
#: Kinds drawn as arrows; their vector key in the scenario's disturbance and its unit.
ARROWS = {"force": ("force", "N"), "push": ("impulse", "N s")}


@dataclass(frozen=True)
class Zone:
    """A zone on the floor: centre (2,) m, radius m or size (2,) m, what it is, and its label."""

    center: tuple[float, float]
    radius: float | None
    size: tuple[float, float] | None
    kind: str  # "friction_patch" or the kind of disturbance the zone triggers
    label: str


@dataclass(frozen=True)
class Action:
    """A disturbance acting on robot `robot` (index) from t0 to t1 (s)."""

    robot: int
    kind: str
    t0: float
    t1: float
    label: str
    vector: tuple[float, float] | None = None  # planar force (N) or impulse (N s), world frame

    def acts(self, t: float) -> bool:
        return self.t0 <= t < self.t1


def zones(trace: Trace) -> list[Zone]:
    """The zones of the scenario's disturbances."""
    found = []
    for d in trace.scenario.get("disturbances") or []:
        zone = d.get("zone")
        if not zone:
            continue
        size = zone.get("size")
        if d["type"] == "friction_patch":
            label = f"friction patch, mu {d.get('longitudinal_friction')}/{d.get('lateral_friction')}"
        elif d["type"] == "payload":
            label = f"payload zone, +{d.get('mass'):g} kg"
        else:
            label = f"{d['type']} zone"
        found.append(
            Zone(
                tuple(map(float, zone["center"])),
                None if zone.get("radius") is None else float(zone["radius"]),
                None if size is None else tuple(map(float, size)),
                d["type"],
                label,
            )
        )
    return found


def actions(trace: Trace) -> list[Action]:
    """Every disturbance of the run that acts on a robot, with the interval it acts over."""
    names = [robot.name for robot in trace.robots]
    duration = float(trace.scenario["duration"])
    events = sorted(trace.events, key=lambda e: float(e["t"]))
    found = []
    for i, event in enumerate(events):
        if event.get("phase", "start") != "start" or event.get("robot") not in names:
            continue
        kind, t0 = event["kind"], float(event["t"])
        ends = [
            float(e["t"])
            for e in events[i + 1 :]
            if e.get("phase") == "end" and e.get("kind") == kind and e.get("robot") == event["robot"]
        ]
        t1 = t0 + PUSH_SHOWN if kind == "push" else (ends[0] if ends else duration + 1.0)
        found.append(
            Action(
                names.index(event["robot"]),
                kind,
                t0,
                t1,
                str(event.get("label", kind)),
                _vector(trace, kind, t0),
            )
        )
    return found


def _vector(trace: Trace, kind: str, t0: float) -> tuple[float, float] | None:
    """The planar vector of the arrow-drawn disturbance of `kind` that started at t0 (s), else None."""
    if kind not in ARROWS:
        return None
    key = ARROWS[kind][0]
    candidates = [d for d in trace.scenario.get("disturbances") or [] if d.get("type") == kind and key in d]
    if not candidates:
        return None
    timed = [d for d in candidates if d.get("at") is not None]
    best = min(timed, key=lambda d: abs(float(d["at"]) - t0)) if timed else candidates[0]
    if best.get("at") is not None and abs(float(best["at"]) - t0) > 0.5 and len(candidates) > len(timed):
        best = next(d for d in candidates if d.get("at") is None)
    x, y = np.asarray(best[key], dtype=float)[:2]
    return float(x), float(y)
