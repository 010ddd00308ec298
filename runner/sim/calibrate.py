"""UMBmark in PyBullet: a robot drives squares by its own wheel angles, the true poses are recorded.

Each run loads the robot into a fresh `World`, lets it settle, and drives four legs of `side` and
four 90 deg turns on the spot, cw or ccw. The driver knows only the nominal geometry (the URDF's
radius and track) and the wheel angles, as a real robot's odometry does: a leg ends when the mean
wheel angle has rolled `side` / r, a turn when the wheel angle difference counts 90 deg; a
proportional term on the other combination of the two wheel angles keeps legs straight and turns on
the spot in that reckoning. Run k of n starts at heading k 90 deg / n, so the n runs of a direction
differ by the ground's friction directions, the only non-systematic error of the simulation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from runner.core import calibration
from runner.core.geometry import Pose
from runner.errors import SimulationError
from runner.scenario.urdf_check import RobotModel
from runner.sim.world import World

#: Physics rate of the runs, Hz (the scenarios' default).
PHYSICS_HZ = 240
#: Settling before a run (the robot is placed with its wheels on the ground) and after each segment, s.
_SETTLE = 0.5
_DWELL = 0.3
#: Gain of the wheel-angle correction (1/s) and the slowest approach speed (a fraction of the top one).
_GAIN = 5.0
_CREEP = 0.02


@dataclass(frozen=True)
class Drive:
    """How the squares are driven: leg speed (m/s), turn rate (rad/s), accelerations (m/s^2, rad/s^2)."""

    speed: float = 0.3
    turn_rate: float = 1.0
    accel: float = 0.5
    turn_accel: float = 2.0


@dataclass(frozen=True)
class SquareRun:
    """One run: true poses (N, 3) in the square's frame (start at the origin heading +x, theta
    unwrapped), wheel angles (N, 2) from their start, and the first sample of each of the 8 segments
    (leg, turn, leg, ...; a segment runs to the next one's first sample)."""

    clockwise: bool
    poses: np.ndarray
    wheel_angles: np.ndarray
    starts: tuple[int, ...]
    radius: float  # the nominal geometry the driver used, m
    track: float

    def segments(self) -> list[tuple[int, int]]:
        ends = (*self.starts[1:], len(self.poses) - 1)
        return list(zip(self.starts, ends, strict=True))


@dataclass(frozen=True)
class Calibration:
    """The nominal geometry (m), the runs, and both estimates of the effective geometry."""

    nominal_radius: float
    nominal_track: float
    side: float
    runs: tuple[SquareRun, ...]
    umbmark: calibration.Umbmark
    effective: calibration.Effective


def calibrate(model: RobotModel, side: float = 4.0, runs: int = 5, drive: Drive = Drive()) -> Calibration:
    """Drive `runs` squares each way with the checked robot `model` and estimate its effective wheel
    radii and track (see the module's docstring and runner.core.calibration)."""
    done = [
        drive_square(model, side, clockwise, 0.5 * math.pi * k / runs, drive)
        for clockwise in (True, False)
        for k in range(runs)
    ]
    radius, track = done[0].radius, done[0].track
    errors: dict[bool, list[np.ndarray]] = {cw: [] for cw in (True, False)}
    for run in done:
        believed = calibration.odometry(run.wheel_angles, radius, track)[-1]
        errors[run.clockwise].append(run.poses[-1, :2] - believed[:2])  # the return error
    segments = [(run, a, b) for run in done for a, b in run.segments()]
    motion = np.array([calibration.segment_motion(run.poses[a : b + 1]) for run, a, b in segments])
    d_phi = np.array([run.wheel_angles[b] - run.wheel_angles[a] for run, a, b in segments])
    straight = np.array([i % 2 == 0 for i in range(len(segments))])
    return Calibration(
        nominal_radius=radius,
        nominal_track=track,
        side=side,
        runs=tuple(done),
        umbmark=calibration.umbmark(np.array(errors[True]), np.array(errors[False]), side, radius, track),
        effective=calibration.least_squares(d_phi, motion[:, 0], motion[:, 1], straight),
    )


def drive_square(
    model: RobotModel, side: float, clockwise: bool, heading: float, drive: Drive = Drive()
) -> SquareRun:
    """One square of `side` m, starting at `heading` rad, driven by the wheel angles alone."""
    with World(PHYSICS_HZ) as world:
        robot = world.add_robot(model, Pose(0.0, 0.0, heading))
        radius, track = robot.geometry.wheel_radius, robot.geometry.track_width
        world.step(round(_SETTLE * PHYSICS_HZ))
        poses, angles = [], []

        def record() -> np.ndarray:
            pose = robot.pose()
            poses.append((pose.x, pose.y, pose.theta))
            angles.append(robot.wheel_angles())
            return np.array(angles[-1])

        now = record()
        turn = -1.0 if clockwise else 1.0
        # Per segment: (sign of each wheel's motion, wheel angle to count, top wheel speed, wheel accel).
        leg = ((1.0, 1.0), side / radius, drive.speed / radius, drive.accel / radius)
        corner = (
            (-turn, turn),
            0.25 * math.pi * track / radius,
            drive.turn_rate * 0.5 * track / radius,
            drive.turn_accel * 0.5 * track / radius,
        )
        starts = []
        for k in range(4):
            for name, (signs, target, top, accel) in (("leg", leg), ("turn", corner)):
                starts.append(len(poses) - 1)
                try:
                    now = _drive_segment(world, robot, np.array(signs), target, top, accel, now, record)
                except SimulationError as exc:
                    square = f"{name} {k + 1} of the {'cw' if clockwise else 'ccw'} square"
                    raise SimulationError(
                        f"{model.source}: {square} {exc}: do the wheels reach the ground, and can their "
                        "motors turn them?"
                    ) from None
        poses_in_square = _in_start_frame(np.array(poses))
        return SquareRun(
            clockwise, poses_in_square, np.array(angles) - angles[0], tuple(starts), radius, track
        )


def _drive_segment(world, robot, signs, target: float, top: float, accel: float, start, record) -> np.ndarray:
    """Turn the wheels from angles `start` by `signs` x `target` rad on a speed ramp, the other
    combination held at 0, then stand still; the wheel angles at the end. `record()` records a sample
    and returns the wheel angles. Refused when it takes 10 times as long as it should."""
    other = signs * np.array([1.0, -1.0])  # legs: the difference, turns: the sum
    step, speed, now = 1.0 / PHYSICS_HZ, 0.0, start
    allowed = round(10.0 * (target / top + top / accel) * PHYSICS_HZ)
    for _ in range(allowed):
        moved = now - start
        remaining = target - 0.5 * float(signs @ moved)
        if remaining <= 0.0:
            break
        speed = min(top, speed + accel * step, max(math.sqrt(2.0 * accel * remaining), _CREEP * top))
        correction = -_GAIN * 0.5 * float(other @ moved)
        robot.set_wheel_speeds(*(signs * speed + other * correction))
        world.step()
        now = record()
    else:
        raise SimulationError(f"did not end in {allowed / PHYSICS_HZ:g} s")
    robot.set_wheel_speeds(0.0, 0.0)
    for _ in range(round(_DWELL * PHYSICS_HZ)):
        world.step()
        now = record()
    return now


def _in_start_frame(poses: np.ndarray) -> np.ndarray:
    """World poses (N, 3) as seen from the first one, heading unwrapped."""
    x0, y0, theta0 = poses[0]
    c, s = math.cos(theta0), math.sin(theta0)
    dx, dy = poses[:, 0] - x0, poses[:, 1] - y0
    return np.column_stack((c * dx + s * dy, -s * dx + c * dy, np.unwrap(poses[:, 2]) - theta0))


def figures(result: Calibration) -> dict:
    """The figures of a calibration as plain values (what `runner calibrate --json` writes)."""
    u, e = result.umbmark, result.effective
    return {
        "side_m": result.side,
        "runs_per_direction": len(result.runs) // 2,
        "physics_hz": PHYSICS_HZ,
        "nominal": {"radii_m": [result.nominal_radius] * 2, "track_m": result.nominal_track},
        "umbmark": {
            "radii_m": list(u.radii),
            "track_m": u.track,
            "x_cg_cw_m": u.x_cg_cw,
            "y_cg_cw_m": u.y_cg_cw,
            "x_cg_ccw_m": u.x_cg_ccw,
            "y_cg_ccw_m": u.y_cg_ccw,
            "e_max_syst_m": u.e_max_syst,
            "alpha_rad": u.alpha,
            "beta_rad": u.beta,
            "e_d": u.e_d,
            "e_b": u.e_b,
            "c_left": u.c_left,
            "c_right": u.c_right,
        },
        "least_squares": {
            "radii_m": list(e.radii),
            "track_m": e.track,
            "turn_radius_m": turn_radius(result),
            "distance_rms_m": e.distance_rms,
            "heading_rms_rad": e.heading_rms,
        },
        "runs": [
            {
                "direction": "cw" if run.clockwise else "ccw",
                "end_m": [float(v) for v in run.poses[-1, :2]],
                "end_heading_rad": float(run.poses[-1, 2]),
            }
            for run in result.runs
        ],
    }


def turn_radius(result: Calibration) -> float:
    """The wheel radius (m) that, with the URDF's track, gives the turns' true heading change: the mean
    straight-rolling radius scaled by nominal track / effective track."""
    return float(np.mean(result.effective.radii) * result.nominal_track / result.effective.track)


def table(result: Calibration) -> str:
    """The calibration as the lines `runner calibrate` prints."""
    u, e, r, b = result.umbmark, result.effective, result.nominal_radius, result.nominal_track
    turn = turn_radius(result)

    def row(name: str, radii, track: float) -> str:
        cells = (f"{v:.6f} ({_percent(v, n)})" for v, n in zip((*radii, track), (r, r, b), strict=True))
        return f"{name:<15}" + "".join(f"{cell:>24}" for cell in cells)

    return "\n".join([
        f"{'m':<15}{'left radius':>24}{'right radius':>24}{'track':>24}",
        f"{'nominal (URDF)':<15}{r:>24.6f}{r:>24.6f}{b:>24.6f}",
        row("UMBmark", u.radii, u.track),
        row("least squares", e.radii, e.track),
        "",
        "UMBmark (Borenstein & Feng 1996), from the return errors' centres of gravity (m): "
        f"cw ({u.x_cg_cw:+.5f}, {u.y_cg_cw:+.5f}), ccw ({u.x_cg_ccw:+.5f}, {u.y_cg_ccw:+.5f})",
        f"  E_max,syst = {u.e_max_syst:.5f} m",
        f"  alpha = (x_cw + x_ccw) / (-4 L), with its y form = {u.alpha:+.6f} rad",
        f"  beta  = (x_cw - x_ccw) / (-4 L), with its y form = {u.beta:+.6f} rad",
        f"  E_d = (R + b/2) / (R - b/2), R = (L/2) / sin(beta/2) = {u.e_d:.6f}",
        f"  E_b = 90 deg / (90 deg - alpha) = {u.e_b:.6f}",
        "  radii = r 2 / (E_d + 1), r 2 / (1/E_d + 1) (mean kept nominal); track = b E_b",
        "least squares over the recorded wheel angles and the true poses of every segment:",
        "  radii = true forward distance / wheel angle on the legs (their drift tells left from right)",
        "  track = r (dphi_R - dphi_L) / true heading change, fitted over the turns",
        f"  rms residuals {e.distance_rms:.2e} m (legs' distances), {e.heading_rms:.2e} rad (headings)",
        f"  turn radius = r b / track = {turn:.6f} m ({_percent(turn, r)}): the radius the turns show at b",
    ])  # fmt: skip


def _percent(value: float, nominal: float) -> str:
    return f"{100.0 * (value / nominal - 1.0):+.3f} %"
