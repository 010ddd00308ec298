"""The EKF's configuration and noise model: what a scenario's `estimator: {type: ekf}` block says.

Kept apart from the filter itself so that the scenario schema loads without filterpy or scipy.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from pydantic import Field

from runner.core.config import Strict


@dataclass(frozen=True, slots=True)
class EkfNoise:
    """Sensor noise as the sensors' settings give it, in the units the filter uses (all >= 0).

    The filter's wheel model: true rim travel = s (d - e) for a reading d (m) and a scale factor s,
    with e of variance wheel_travel_std^2 + (wheel_slip_std d)^2, white from reading to reading.

    wheel_travel_std: m, std of an encoder reading's own error, whatever the distance. Quantised
        ticks: q / sqrt(6) with q = 2 pi r / ticks_per_rev (`encoder_quantisation_std`; the
        difference of two rounding errors, treated as white, which overstates it since rounding does
        not accumulate). Keep it small against the travel per reading: a noisy reading is a noisy
        regressor for the scale factors, which biases them towards zero (errors in variables).
    wheel_slip_std: dimensionless, std of the ground's travel about s times the wheel's turning, as
        a fraction of it, per reading (slip, scale jitter).
    wheel_scale_std: dimensionless, std of each wheel's scale factor s about 1 at the start, where
        true rim travel = s * reported travel (e.g. the std of true radius / nominal radius).
    wheel_scale_rw: 1/sqrt(s), random-walk density of s: its std grows by wheel_scale_rw sqrt(T) in T s.
    track_width_rel_std: dimensionless, relative error of the track width the odometry assumes; each
        heading increment gets this relative std.
    gyro_std: rad/s, std of the white noise on one gyro reading (> 0). From a noise density N
        (rad/s/sqrt(Hz)) sampled at f Hz with bandwidth f / 2: N sqrt(f / 2).
    gyro_bias_std: rad/s, std of the gyro's constant (turn-on) bias.
    gyro_bias_rw: rad/s/sqrt(s), random-walk density of the bias.
    fix_std: m, std of a fix's error on each of x and y (> 0).
    fix_heading_std: rad, std of a fix's heading, or None if fixes carry no heading.
    """

    wheel_travel_std: float
    wheel_slip_std: float
    wheel_scale_std: float
    wheel_scale_rw: float
    track_width_rel_std: float
    gyro_std: float
    gyro_bias_std: float
    gyro_bias_rw: float
    fix_std: float
    fix_heading_std: float | None = None

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if value is not None and not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"EkfNoise.{f.name} must be finite and >= 0 (got {value!r})")
        if self.gyro_std <= 0.0 or self.fix_std <= 0.0 or self.fix_heading_std == 0.0:
            raise ValueError("EkfNoise.gyro_std, fix_std and fix_heading_std must be > 0")


def encoder_quantisation_std(wheel_radius: float, ticks_per_rev: int) -> float:
    """wheel_travel_std (m) of a quantised encoder: q / sqrt(6), q = 2 pi wheel_radius / ticks_per_rev."""
    return 2.0 * math.pi * wheel_radius / ticks_per_rev / math.sqrt(6.0)


def _override(description: str, strictly_positive: bool = False):
    bound = {"gt": 0.0} if strictly_positive else {"ge": 0.0}
    return Field(None, **bound, description=f"{description}; null: the sensor settings' value")


class EkfConfig(Strict):
    """The EKF's options as a scenario's `estimator:` block gives them."""

    estimate_gyro_bias: bool = Field(False, description="augment the state with the gyro bias, rad/s")
    estimate_wheel_scale: bool = Field(
        False, description="augment the state with each wheel's scale factor (true / reported travel)"
    )
    initial_position_std: float = Field(
        0.01, gt=0.0, description="std of the initial x and y, m (> 0: P0 invertible)"
    )
    initial_heading_std: float = Field(0.01, gt=0.0, description="std of the initial heading, rad (> 0)")
    wheel_travel_std: float | None = _override("per-wheel travel std per encoder reading, m")
    wheel_slip_std: float | None = _override("per-wheel relative travel std per reading (fraction of travel)")
    wheel_scale_std: float | None = _override("initial std of each wheel scale factor (dimensionless)")
    wheel_scale_rw: float | None = _override("random walk of each wheel scale factor, 1/sqrt(s)")
    track_width_rel_std: float | None = _override("relative std of the assumed track width")
    gyro_std: float | None = _override("white-noise std of one gyro reading, rad/s", strictly_positive=True)
    gyro_bias_std: float | None = _override("initial std of the gyro bias, rad/s")
    gyro_bias_rw: float | None = _override("random walk of the gyro bias, rad/s/sqrt(s)")
    fix_std: float | None = _override("std of a fix on each of x and y, m", strictly_positive=True)
    fix_heading_std: float | None = _override("std of a fix's heading, rad", strictly_positive=True)
    yaw_rate_mismatch_std: float = Field(
        0.01,
        ge=0.0,
        description="std of a gyro reading's instantaneous rate about the mean rate of its encoder "
        "reading (wheel acceleration within a control period), rad/s",
    )
    gate_probability: float | None = Field(
        0.997,
        gt=0.0,
        lt=1.0,
        description="a fix whose NIS exceeds this chi-square quantile is rejected (outlier); null: no gate",
    )
    gate_reset_after: int | None = Field(
        5,
        ge=1,
        description="after this many fixes rejected in a row the next one is applied anyway, so a filter "
        "that has drifted out of its own gate can recover; null: never",
    )
    history_duration: float = Field(
        2.0, ge=0.0, description="how far back a delayed fix can reach (must exceed the fix latency), s"
    )


_NOISE_FIELDS = tuple(f.name for f in dataclasses.fields(EkfNoise))


def resolve_noise(config: EkfConfig, noise: EkfNoise) -> EkfNoise:
    """The noise the filter uses: `noise` with every non-null override of `config` written over it."""
    return dataclasses.replace(
        noise, **{name: getattr(config, name) for name in _NOISE_FIELDS if getattr(config, name) is not None}
    )
