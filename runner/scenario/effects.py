"""What a disturbance may do to a robot: the narrow, typed interface the simulator implements.

Declared here, beside the disturbance kinds, so the schema needs no simulator import; the sim's
`runner.sim.effects.RobotHandle` implements it. A lasting effect returns an `Undo` that ends just
that effect: overlapping effects of one kind compose (see RobotHandle), they never reset each other.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal, Protocol

Vector3 = tuple[float, float, float]
Wheel = Literal["both", "left", "right"]
Undo = Callable[[], None]


class RobotEffects(Protocol):
    """The effects one robot accepts from a disturbance."""

    def apply_force(self, force: Vector3, point: Vector3) -> None:
        """Push with `force` (N, world frame) at `point` (m, axle frame) during the next physics step."""

    def apply_impulse(self, impulse: Vector3, point: Vector3) -> None:
        """Deliver `impulse` (N s, world frame) at `point` (m, axle frame) within the next physics step."""

    def add_mass(self, mass: float) -> Undo:
        """Add `mass` (kg, negative removes) to the chassis; the base mass must stay above 0."""

    def scale_motor_limits(self, wheel: Wheel, torque_scale: float, speed_scale: float) -> Undo:
        """Degrade the motors of `wheel` to these fractions of the URDF's torque and speed limits."""

    def set_link(self, latency: float, drop_prob: float) -> Undo:
        """Delay commands by `latency` s (rounded to the physics step), lose each with `drop_prob`."""

    def set_lag(self, time_constant: float) -> Undo:
        """Make the motors follow their targets through a first-order lag of `time_constant` s."""
