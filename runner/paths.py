"""Reference trajectories with analytic derivatives, and the paper's feed-forward (eqs 4-6).

A path kind is one class: its fields are the YAML schema (validated by pydantic) and its `local`
method gives position, velocity and acceleration at time t in the path's own frame. Registering the
class under its `type:` name is all it takes to make it usable from a scenario.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, PositiveFloat, model_validator

from runner.geometry import wrap_angle

_MIN_SPEED_SQ = 1e-12  # (m/s)^2: below this eq 5 is undefined and w_r is taken as 0


@dataclass(frozen=True, slots=True)
class Reference:
    """The reference at one instant: pose, feed-forward speeds and the path velocity.

    x, y (m), theta (rad), v (m/s, negative when reversing), w (rad/s), dx, dy (m/s).
    """

    x: float
    y: float
    theta: float
    v: float
    w: float
    dx: float
    dy: float


def feedforward(x, y, dx, dy, ddx, ddy, reverse: bool = False) -> Reference:
    """Feed-forward speeds and heading from the path derivatives, eqs 4-6 (k = 1 when reversing)."""
    speed_sq = dx * dx + dy * dy
    v = math.sqrt(speed_sq)  # eq 4
    w = (dx * ddy - dy * ddx) / speed_sq if speed_sq > _MIN_SPEED_SQ else 0.0  # eq 5
    theta = math.atan2(dy, dx)  # eq 6, k = 0
    if reverse:
        v, theta = -v, wrap_angle(theta + math.pi)  # eqs 4 and 6, k = 1
    return Reference(x, y, theta, v, w, dx, dy)


PATH_KINDS: dict[str, type[PathBase]] = {}


def register_path(cls: type[PathBase]) -> type[PathBase]:
    """Class decorator: make a path kind available under its `type:` name (refuses duplicates)."""
    name = cls.model_fields["type"].default
    if name in PATH_KINDS:
        raise ValueError(f"path type {name!r} is registered twice")
    PATH_KINDS[name] = cls
    return cls


class PathBase(BaseModel):
    """Common fields: where the path's frame sits in the world, and the driving direction."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    origin: tuple[float, float] = Field((0.0, 0.0), description="frame origin in the world, m")
    heading: float = Field(0.0, description="frame rotation in the world, rad")
    reverse: bool = Field(False, description="drive the path backwards (eqs 4, 6 with k = 1)")

    def local(self, t: float) -> tuple[float, float, float, float, float, float]:
        """(x, y, dx, dy, ddx, ddy) at time t (s) in the path frame: m, m/s, m/s^2."""
        raise NotImplementedError

    def reference(self, t: float) -> Reference:
        """The reference at time t (s) in the world frame."""
        x, y, dx, dy, ddx, ddy = self.local(t)
        c, s = math.cos(self.heading), math.sin(self.heading)
        ox, oy = self.origin
        return feedforward(
            ox + c * x - s * y,
            oy + s * x + c * y,
            c * dx - s * dy,
            s * dx + c * dy,
            c * ddx - s * ddy,
            s * ddx + c * ddy,
            self.reverse,
        )


@register_path
class Circle(PathBase):
    """Circle of `radius` about `origin`, starting at `start_angle`, at constant speed.

    Give `speed` (m/s) or `period` (s, one lap); the other is derived (default 0.3 m/s).
    """

    type: Literal["circle"] = "circle"
    radius: PositiveFloat = Field(1.0, description="m")
    speed: PositiveFloat | None = Field(None, description="rim speed along the circle, m/s")
    period: PositiveFloat | None = Field(None, description="time for one lap, s")
    direction: Literal["ccw", "cw"] = "ccw"
    start_angle: float = Field(0.0, description="polar angle of the start point, rad")

    @model_validator(mode="after")
    def _speed_or_period(self) -> Circle:
        lap = 2.0 * math.pi * self.radius
        if self.speed is not None and self.period is not None:
            if not math.isclose(self.speed * self.period, lap, rel_tol=1e-9):
                raise ValueError("give speed or period, not both")
        elif self.period is not None:
            object.__setattr__(self, "speed", lap / self.period)
        else:
            object.__setattr__(self, "speed", self.speed or 0.3)
        object.__setattr__(self, "period", lap / self.speed)
        return self

    def local(self, t):
        r = self.radius
        rate = self.speed / r * (1.0 if self.direction == "ccw" else -1.0)
        a = self.start_angle + rate * t
        c, s = math.cos(a), math.sin(a)
        return r * c, r * s, -r * rate * s, r * rate * c, -r * rate**2 * c, -r * rate**2 * s


@register_path
class Sinusoid(PathBase):
    """y = amplitude sin(2 pi x / wavelength), travelled at constant forward speed along x."""

    type: Literal["sinusoid"] = "sinusoid"
    amplitude: float = Field(1.0, description="m")
    wavelength: PositiveFloat = Field(6.0, description="m")
    speed: PositiveFloat = Field(0.25, description="forward speed along the x axis, m/s")

    def local(self, t):
        k = 2.0 * math.pi / self.wavelength
        v, a = self.speed, self.amplitude
        phase = k * v * t
        return (
            v * t,
            a * math.sin(phase),
            v,
            a * k * v * math.cos(phase),
            0.0,
            -a * (k * v) ** 2 * math.sin(phase),
        )


@register_path
class Line(PathBase):
    """Straight line from `origin` along `heading` at constant speed."""

    type: Literal["line"] = "line"
    speed: PositiveFloat = Field(0.3, description="m/s")

    def local(self, t):
        return self.speed * t, 0.0, self.speed, 0.0, 0.0, 0.0


@register_path
class FigureEight(PathBase):
    """Lemniscate of Gerono: x = a sin(wt), y = (a/2) sin(2wt); its speed never vanishes."""

    type: Literal["figure_eight"] = "figure_eight"
    size: PositiveFloat = Field(1.5, description="half the width a of the eight, m")
    period: PositiveFloat = Field(40.0, description="time for the whole eight, s")

    def local(self, t):
        a, w = self.size, 2.0 * math.pi / self.period
        s1, c1 = math.sin(w * t), math.cos(w * t)
        s2, c2 = math.sin(2 * w * t), math.cos(2 * w * t)
        return (
            a * s1,
            0.5 * a * s2,
            a * w * c1,
            a * w * c2,
            -a * w * w * s1,
            -2.0 * a * w * w * s2,
        )
