"""The paper's tracking controller (eqs 7, 9-16) and the gradient adaptation of its gain g (17-23).

Pure code: `AdaptiveController.step(reference, pose)` maps the reference and the pose the controller
believes to a command, and advances the controller's only state (g and the previous cost J).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from pydantic import Field, PositiveFloat, ValidationInfo, field_validator, model_validator

from runner.core.config import Strict, check_whole_physics_steps
from runner.core.geometry import Pose, wrap_angle
from runner.core.paths import Reference


class ControllerConfig(Strict):
    """Controller options as a scenario gives them."""

    adaptive: bool = Field(True, description="adapt g by eq 23; false keeps g = g_init")
    g_init: PositiveFloat = Field(30.0, description="initial gain g(0), eq 15-16")
    mu: float = Field(0.3, ge=0.0, description="adaptation rate of eq 23")
    zeta: float = Field(0.7, gt=0.0, lt=1.0, description="damping of eq 15")
    g_min: PositiveFloat = Field(1.0, description="lower bound on g")
    g_max: PositiveFloat = Field(200.0, description="upper bound on g")
    derivative: Literal["difference", "analytic"] = Field(
        "difference",
        description="dJ/dt of eq 22: (J(k) - J(k-1)) / Ts, or eq 22 with the reference's velocity and "
        "the robot's realised over the last period (not the command: see README)",
    )
    Ts: PositiveFloat = Field(0.1, validate_default=True, description="control period, s")

    @field_validator("Ts")
    @classmethod
    def _whole_steps(cls, ts: float, info: ValidationInfo) -> float:
        check_whole_physics_steps(ts, info, "the control period")
        return ts

    @model_validator(mode="after")
    def _bounds_hold_g_init(self) -> ControllerConfig:
        if not self.g_min <= self.g_init <= self.g_max:
            raise ValueError(f"need g_min <= g_init <= g_max (got {self.g_min}, {self.g_init}, {self.g_max})")
        return self


@dataclass(frozen=True, slots=True)
class ControlOutput:
    """One tick of the controller: the errors and gain it used, and the command it produced.

    e1, e2 (m), e3 (rad) of eq 7; J of eq 17; g, the gain used for this command (eqs 15-16);
    dJdt, the cost derivative that moved g to the next tick's value (eq 22); v (m/s) and w (rad/s),
    u1 and u2 of eqs 9-10; g_bound is -1 or +1 when eq 23 was clipped at g_min or g_max, else 0.
    """

    e1: float
    e2: float
    e3: float
    J: float
    g: float
    dJdt: float
    v: float
    w: float
    g_bound: int


def tracking_error(ref: Reference, pose: Pose) -> tuple[float, float, float]:
    """Eq 7: the reference pose expressed in the robot frame, heading error wrapped to [-pi, pi)."""
    dx, dy = ref.x - pose.x, ref.y - pose.y
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    return c * dx + s * dy, -s * dx + c * dy, wrap_angle(ref.theta - pose.theta)


def gains(v_r: float, w_r: float, g: float, zeta: float) -> tuple[float, float, float]:
    """Eqs 15-16: k1 = k3 = 2 zeta w_n, k2 = g |v_r|, with w_n = sqrt(w_r^2 + g v_r^2)."""
    w_n = math.sqrt(w_r * w_r + g * v_r * v_r)
    k13 = 2.0 * zeta * w_n
    return k13, g * abs(v_r), k13


def control_law(ref: Reference, e: tuple[float, float, float], g: float, zeta: float) -> tuple[float, float]:
    """Eqs 9-14: u1 = v_r cos e3 + k1 e1, u2 = w_r + sign(v_r) k2 e2 + k3 e3."""
    e1, e2, e3 = e
    k1, k2, k3 = gains(ref.v, ref.w, g, zeta)
    return ref.v * math.cos(e3) + k1 * e1, ref.w + math.copysign(k2, ref.v) * e2 + k3 * e3


def realised_velocity(before: Pose | None, now: Pose, dt: float) -> tuple[float, float]:
    """The body velocity (m/s, rad/s) the robot realised between two poses dt s apart, eq 1 with the
    heading at the middle of the step: whatever the wheel-speed limit, the command link and the
    motors made of the commands. (0, 0) without a previous pose: the robot starts at rest.
    """
    if before is None:
        return 0.0, 0.0
    dtheta = wrap_angle(now.theta - before.theta)
    mid = before.theta + 0.5 * dtheta
    v = ((now.x - before.x) * math.cos(mid) + (now.y - before.y) * math.sin(mid)) / dt
    return v, dtheta / dt


def cost_rate_analytic(ref: Reference, pose: Pose, e3: float, v: float, w: float) -> float:
    """Eq 22 with the robot moving by eq 1 at (v, w) (m/s, rad/s): dJ/dt in 1/s (m^2/s, rad^2/s)."""
    dx_robot, dy_robot = v * math.cos(pose.theta), v * math.sin(pose.theta)
    return 2.0 * (
        (ref.x - pose.x) * (ref.dx - dx_robot) + (ref.y - pose.y) * (ref.dy - dy_robot) + e3 * (ref.w - w)
    )


class AdaptiveController:
    """The error-dynamics controller with g adapted by gradient descent on J (eq 23).

    State: `g`, the gain the next command will use, and `J_prev`, the previous tick's cost (None
    before the first tick). With `derivative: difference` the first tick has no previous cost and
    takes dJ/dt = 0, so g(k + 1) = g(0) + (mu / Ts) (J(0) - J(k)) while no bound is hit. With
    `derivative: analytic` eq 22 takes the robot velocity it realised since the previous tick
    (`pose_prev`, the pose believed then): the commanded velocity would predict the fall of J the
    command intends, which grows with g and, with a late link, drives g to g_max.
    """

    def __init__(self, config: ControllerConfig):
        self.config = config
        self.g = config.g_init
        self.J_prev: float | None = None
        self.pose_prev: Pose | None = None

    def step(self, ref: Reference, pose: Pose) -> ControlOutput:
        """One control tick: eq 7, eqs 9-16 with the current g, then eq 23 for the next g."""
        cfg = self.config
        e = tracking_error(ref, pose)
        J = e[0] ** 2 + e[1] ** 2 + e[2] ** 2  # eq 17 (= eq 21)
        g = self.g
        v, w = control_law(ref, e, g, cfg.zeta)
        if cfg.derivative == "analytic":
            dJdt = cost_rate_analytic(ref, pose, e[2], *realised_velocity(self.pose_prev, pose, cfg.Ts))
        else:
            dJdt = 0.0 if self.J_prev is None else (J - self.J_prev) / cfg.Ts
        self.J_prev, self.pose_prev = J, pose
        bound = 0
        if cfg.adaptive:
            g_next = g - cfg.mu * dJdt  # eq 23
            bound = -1 if g_next < cfg.g_min else (1 if g_next > cfg.g_max else 0)
            self.g = min(max(g_next, cfg.g_min), cfg.g_max)
        return ControlOutput(e[0], e[1], e[2], J, g, dJdt, v, w, bound)
